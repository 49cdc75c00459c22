#pragma once
// One client for the OpenAI-compatible chat-completions API (POST <endpoint>/chat/completions),
// the interface vLLM, llama.cpp's server, Ollama and hosted services all speak. What the model
// backends (vlm op proposer, llm likelihood, llm program planner) share: text and image parts
// (images as base64 JPEG data URLs), timeouts, bounded retries with back-off, a limit on requests
// in flight, a persistent SQLite response cache keyed by the model and the full request, and
// per-call latency and token counts. No DDS.
//
// Thread-safe: any number of threads may call Complete(); at most max_concurrency requests are
// on the wire at once, the others wait. The API key is sent in the Authorization header and is
// scrubbed from every error text this client produces.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mnemo {
class Counters;
}
namespace mnemo::config {
class LlmEndpoint;
}

namespace mnemo::llm {

struct ClientOptions {
  std::string endpoint;  ///< "http://host:port/v1"
  std::string model;
  std::string api_key;   ///< empty: no Authorization header
  double timeout_s = 30;
  int max_retries = 2;
  double backoff_s = 0.5;
  double max_backoff_s = 8;
  int max_concurrency = 2;
  std::string cache_file;  ///< empty: no cache
  int max_tokens = 256;
  double temperature = 0;
  std::string ca_cert_file;  ///< https with a private CA; empty: the system's store
};

/// From the config; the key from the environment variable it names. False with `field` (the
/// LlmEndpoint field at fault: an endpoint that is no http(s) URL, no model, bad numbers) and
/// `why`.
bool OptionsFromConfig(const config::LlmEndpoint& c, ClientOptions* out, std::string* field, std::string* why);
/// The same, with `error` = "field: why".
bool OptionsFromConfig(const config::LlmEndpoint& c, ClientOptions* out, std::string* error);

struct Part {
  std::string text;        ///< a text part, or
  std::string image_jpeg;  ///< JPEG bytes of an image part (sent as a base64 data URL)
};

struct Message {
  std::string role;  ///< "system" | "user" | "assistant"
  std::vector<Part> parts;
  static Message Text(std::string role, std::string text) { return {std::move(role), {{std::move(text), {}}}}; }
};

struct Request {
  std::vector<Message> messages;
  std::optional<int> max_tokens;      ///< default: the client's
  int top_logprobs = 0;               ///< > 0: ask for the first token's top alternatives
};

struct TokenLogprob {
  std::string token;
  double logprob = 0;
};

struct Reply {
  bool ok = false;
  std::string content;         ///< the first choice's message text
  std::string error;           ///< when !ok: what failed, with the endpoint (never the key)
  bool cached = false;         ///< served from the response cache, no request made
  int attempts = 0;            ///< HTTP requests made (0 when cached)
  double latency_s = 0;        ///< wall time of the call, retries and back-off included
  int64_t prompt_tokens = 0, completion_tokens = 0;  ///< the server's usage (also for cached replies)
  std::vector<TokenLogprob> first_token_logprobs;    ///< when asked for and returned
};

/// What the client did so far, for health counters and benchmarks.
struct Stats {
  int64_t calls = 0, cache_hits = 0, failures = 0, retries = 0, http_requests = 0;
  int64_t prompt_tokens = 0, completion_tokens = 0;
  double latency_p50_s = 0, latency_p99_s = 0;  ///< of answered calls (cached ones included)
};

class ResponseCache;

class ChatClient {
 public:
  /// nullptr with `error` on a bad endpoint URL or a cache file that cannot be opened.
  static std::unique_ptr<ChatClient> Create(const ClientOptions& options, std::string* error);
  ~ChatClient();

  Reply Complete(const Request& request);
  Stats stats() const;
  const ClientOptions& options() const { return options_; }
  /// The request body as sent (without the key): what the cache is keyed by, with the model.
  std::string RequestBody(const Request& request) const;

 private:
  explicit ChatClient(const ClientOptions& options);
  /// The HTTP exchange with its retries; `key` is the body's cache key (stored under it on success).
  Reply Send(const std::string& body, const std::string& key);
  std::string Scrub(std::string text) const;
  void Record(const Reply& r);

  ClientOptions options_;
  std::string scheme_host_port_, path_;
  std::unique_ptr<ResponseCache> cache_;

  std::mutex slots_mutex_;
  std::condition_variable slots_cv_;
  int in_flight_ = 0;

  mutable std::mutex stats_mutex_;
  Stats stats_;
  std::vector<double> latencies_;  // a ring of the newest kLatencyWindow answered calls, seconds
  size_t latency_next_ = 0;
  static constexpr size_t kLatencyWindow = 1024;
};

/// Sets `<prefix>calls`, `cache_hits`, `failures`, `retries`, `prompt_tokens`,
/// `completion_tokens`, `latency_p50_us` and `latency_p99_us` in a service's health counters.
void ExportStats(const Stats& s, const std::string& prefix, Counters* counters);

/// Standard base64 (RFC 4648, with padding).
std::string Base64(const std::string& bytes);

/// The first decimal number in `text` as a probability: "25%" -> 0.25, "0.3" -> 0.3, "30" -> 0.3
/// (a bare number above 1 is read as a percentage). nullopt when there is none or it is outside
/// [0, 100].
std::optional<double> ParseProbability(const std::string& text);

}  // namespace mnemo::llm
