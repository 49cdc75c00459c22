#include "chat_client.h"

#include <openssl/evp.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <thread>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "core/counters.h"
#include "store/sqlite_db.h"
#include "mnemo/config/llm.pb.h"

namespace mnemo::llm {

using nlohmann::json;

namespace {

std::string Sha256Hex(const std::string& data) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_Digest(data.data(), data.size(), digest, &n, EVP_sha256(), nullptr);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < n; ++i) {
    out += hex[digest[i] >> 4];
    out += hex[digest[i] & 15];
  }
  return out;
}

/// Splits "http://host:port/v1" into "http://host:port" and the path of the chat endpoint.
bool SplitUrl(const std::string& url, std::string* scheme_host_port, std::string* path, std::string* error) {
  static const std::regex re(R"(^(https?)://([^/\s:]+)(:[0-9]{1,5})?(/[^\s]*)?$)");
  std::smatch m;
  if (!std::regex_match(url, m, re)) {
    *error = "'" + url + "' is not an http:// or https:// URL";
    return false;
  }
  *scheme_host_port = m[1].str() + "://" + m[2].str() + m[3].str();
  std::string p = m[4].str();
  while (!p.empty() && p.back() == '/') p.pop_back();
  const std::string suffix = "/chat/completions";
  if (p.size() < suffix.size() || p.compare(p.size() - suffix.size(), suffix.size(), suffix) != 0) p += suffix;
  *path = p;
  return true;
}

bool Retryable(int status) { return status == 408 || status == 429 || status >= 500; }

}  // namespace

/// The persistent response cache: one SQLite table, body text by sha256(model + request body), in
/// common/store's wrapper (WAL, checked at open). A process-wide mutex serialises this
/// connection; other processes sharing the file wait on SQLite's lock (busy timeout) rather than
/// fail. A cache that fails its check is moved aside and started anew: it holds nothing that
/// cannot be asked again.
class ResponseCache {
 public:
  static std::unique_ptr<ResponseCache> Open(const std::string& path, std::string* error) {
    store::OpenOptions o;
    o.what = "the response cache";
    o.schema =
        "CREATE TABLE IF NOT EXISTS responses (key TEXT PRIMARY KEY, model TEXT NOT NULL, "
        "body TEXT NOT NULL, created_unix_s REAL NOT NULL)";
    o.quarantine_damaged = true;
    auto db = store::SqliteDb::Open(path, o, error);
    if (!db) return nullptr;
    return std::unique_ptr<ResponseCache>(new ResponseCache(std::move(db)));
  }

  std::optional<std::string> Get(const std::string& key) {
    std::lock_guard<std::mutex> lock(mutex_);
    store::Stmt q(db_->raw(), "SELECT body FROM responses WHERE key = ?");
    if (!q.ok() || q.Text(1, key).Step() != store::kRow) return std::nullopt;
    return q.ColumnText(0);
  }
  /// False when the write failed (a full disk, a read-only file): the reply is still used.
  bool Put(const std::string& key, const std::string& model, const std::string& body) {
    std::lock_guard<std::mutex> lock(mutex_);
    store::Stmt put(db_->raw(), "INSERT OR REPLACE INTO responses VALUES (?, ?, ?, ?)");
    const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    return put.ok() && put.Text(1, key).Text(2, model).Text(3, body).Real(4, now).Step() == store::kDone;
  }

 private:
  explicit ResponseCache(std::unique_ptr<store::SqliteDb> db) : db_(std::move(db)) {}
  std::unique_ptr<store::SqliteDb> db_;
  std::mutex mutex_;
};

bool OptionsFromConfig(const config::LlmEndpoint& c, ClientOptions* out, std::string* error) {
  std::string field, why;
  if (OptionsFromConfig(c, out, &field, &why)) return true;
  *error = field + ": " + why;
  return false;
}

bool OptionsFromConfig(const config::LlmEndpoint& c, ClientOptions* out, std::string* field_out, std::string* why_out) {
  auto fail = [&](const std::string& field, const std::string& why) {
    *field_out = field;
    *why_out = why;
    return false;
  };
  std::string a, b, url_error;
  if (!SplitUrl(c.endpoint(), &a, &b, &url_error)) return fail("endpoint", url_error);
  if (c.model().empty()) return fail("model", "is required with an endpoint");
  if (!(c.timeout_s() > 0 && c.timeout_s() <= 600)) return fail("timeout_s", "must be in (0, 600]");
  if (c.max_retries() < 0 || c.max_retries() > 10) return fail("max_retries", "must be in [0, 10]");
  if (!(c.backoff_s() >= 0 && c.backoff_s() <= 60)) return fail("backoff_s", "must be in [0, 60]");
  if (c.max_concurrency() < 1 || c.max_concurrency() > 64) return fail("max_concurrency", "must be in [1, 64]");
  if (c.max_tokens() < 1 || c.max_tokens() > 32768) return fail("max_tokens", "must be in [1, 32768]");
  if (!(c.temperature() >= 0 && c.temperature() <= 2)) return fail("temperature", "must be in [0, 2]");
  *out = {};
  out->endpoint = c.endpoint();
  out->model = c.model();
  out->api_key = c.api_key();
  if (!c.api_key_env().empty()) {
    if (const char* k = std::getenv(c.api_key_env().c_str()); k && *k) out->api_key = k;
  }
  out->timeout_s = c.timeout_s();
  out->max_retries = c.max_retries();
  out->backoff_s = c.backoff_s();
  out->max_concurrency = c.max_concurrency();
  out->cache_file = c.cache_file();
  out->max_tokens = c.max_tokens();
  out->temperature = c.temperature();
  out->ca_cert_file = c.ca_cert_file();
  return true;
}

std::unique_ptr<ChatClient> ChatClient::Create(const ClientOptions& options, std::string* error) {
  std::unique_ptr<ChatClient> c(new ChatClient(options));
  if (!SplitUrl(options.endpoint, &c->scheme_host_port_, &c->path_, error)) return nullptr;
  if (options.model.empty()) {
    *error = "no model given for " + options.endpoint;
    return nullptr;
  }
  if (!options.ca_cert_file.empty() && !std::ifstream(options.ca_cert_file)) {
    *error = "ca_cert_file: cannot open '" + options.ca_cert_file + "'";
    return nullptr;
  }
  if (options.max_concurrency < 1) {
    *error = "max_concurrency must be >= 1";
    return nullptr;
  }
  if (!options.cache_file.empty()) {
    c->cache_ = ResponseCache::Open(options.cache_file, error);
    if (!c->cache_) return nullptr;
  }
  return c;
}

ChatClient::ChatClient(const ClientOptions& options) : options_(options) {}
ChatClient::~ChatClient() = default;

std::string ChatClient::RequestBody(const Request& request) const {
  json messages = json::array();
  for (const auto& m : request.messages) {
    // A message of one text part is sent in the plain string form every server accepts; images
    // need the content-part form.
    if (m.parts.size() == 1 && m.parts[0].image_jpeg.empty()) {
      messages.push_back({{"role", m.role}, {"content", m.parts[0].text}});
      continue;
    }
    json parts = json::array();
    for (const auto& p : m.parts) {
      if (!p.image_jpeg.empty()) {
        parts.push_back({{"type", "image_url"}, {"image_url", {{"url", "data:image/jpeg;base64," + Base64(p.image_jpeg)}}}});
      } else {
        parts.push_back({{"type", "text"}, {"text", p.text}});
      }
    }
    messages.push_back({{"role", m.role}, {"content", parts}});
  }
  json body = {{"model", options_.model},
               {"messages", messages},
               {"max_tokens", request.max_tokens.value_or(options_.max_tokens)},
               {"temperature", options_.temperature},
               {"stream", false}};
  if (request.top_logprobs > 0) {
    body["logprobs"] = true;
    body["top_logprobs"] = request.top_logprobs;
  }
  return body.dump();  // nlohmann's objects are sorted by key: the same request, the same text
}

std::string ChatClient::Scrub(std::string text) const {
  if (options_.api_key.empty()) return text;
  for (size_t at; (at = text.find(options_.api_key)) != std::string::npos;) text.replace(at, options_.api_key.size(), "<key>");
  return text;
}

namespace {

/// The reply body -> content, usage and logprobs; false with `error` when it is no chat completion.
bool ParseBody(const std::string& body, Reply* r, std::string* error) {
  const json j = json::parse(body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    *error = "the reply is not JSON";
    return false;
  }
  if (!j.contains("choices") || !j["choices"].is_array() || j["choices"].empty() || !j["choices"][0].is_object()) {
    *error = "the reply has no choices";
    return false;
  }
  const json& choice = j["choices"][0];
  if (!choice.contains("message") || !choice["message"].is_object() || !choice["message"].contains("content") ||
      !choice["message"]["content"].is_string()) {
    *error = "the reply's first choice has no message text";
    return false;
  }
  r->content = choice["message"]["content"].get<std::string>();
  if (j.contains("usage") && j["usage"].is_object()) {
    const json& u = j["usage"];
    if (u.contains("prompt_tokens") && u["prompt_tokens"].is_number_integer()) r->prompt_tokens = u["prompt_tokens"].get<int64_t>();
    if (u.contains("completion_tokens") && u["completion_tokens"].is_number_integer()) {
      r->completion_tokens = u["completion_tokens"].get<int64_t>();
    }
  }
  r->first_token_logprobs.clear();
  if (choice.contains("logprobs") && choice["logprobs"].is_object() && choice["logprobs"].contains("content") &&
      choice["logprobs"]["content"].is_array() && !choice["logprobs"]["content"].empty()) {
    const json& first = choice["logprobs"]["content"][0];
    if (first.is_object() && first.contains("top_logprobs") && first["top_logprobs"].is_array()) {
      for (const auto& t : first["top_logprobs"]) {
        if (t.is_object() && t.contains("token") && t["token"].is_string() && t.contains("logprob") && t["logprob"].is_number()) {
          r->first_token_logprobs.push_back({t["token"].get<std::string>(), t["logprob"].get<double>()});
        }
      }
    }
  }
  return true;
}

}  // namespace

Reply ChatClient::Send(const std::string& body, const std::string& key) {
  Reply r;
  httplib::Client http(scheme_host_port_);
  const auto sec = static_cast<time_t>(options_.timeout_s);
  const auto usec = static_cast<time_t>((options_.timeout_s - static_cast<double>(sec)) * 1e6);
  http.set_connection_timeout(sec, usec);
  http.set_read_timeout(sec, usec);
  http.set_write_timeout(sec, usec);
  if (!options_.ca_cert_file.empty()) http.set_ca_cert_path(options_.ca_cert_file);
  http.enable_server_certificate_verification(true);
  httplib::Headers headers;
  if (!options_.api_key.empty()) headers.emplace("Authorization", "Bearer " + options_.api_key);
  std::string last;
  for (int attempt = 0; attempt <= options_.max_retries; ++attempt) {
    double wait_s = std::min(options_.max_backoff_s, options_.backoff_s * std::pow(2.0, attempt));
    ++r.attempts;
    auto res = http.Post(path_, headers, body, "application/json");
    if (!res) {
      last = httplib::to_string(res.error());
    } else if (res->status == 200) {
      std::string why;
      if (ParseBody(res->body, &r, &why)) {
        r.ok = true;
        if (cache_) cache_->Put(key, options_.model, res->body);
        return r;
      }
      // A server that answers 200 with something else will answer the same again: final.
      r.error = Scrub(options_.endpoint + ": " + why + " (" + res->body.substr(0, 120) + ")");
      return r;
    } else {
      last = "HTTP " + std::to_string(res->status) + " " + res->body.substr(0, 160);
      if (!Retryable(res->status)) {
        r.error = Scrub(options_.endpoint + ": " + last);
        return r;
      }
      if (res->has_header("Retry-After")) {
        const std::string v = res->get_header_value("Retry-After");
        char* end = nullptr;
        const double s = std::strtod(v.c_str(), &end);
        if (end != v.c_str() && s >= 0) wait_s = std::min(options_.max_backoff_s, s);
      }
    }
    if (attempt < options_.max_retries) {
      {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++stats_.retries;
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
    }
  }
  r.error = Scrub(options_.endpoint + ": " + last + " (after " + std::to_string(r.attempts) + " attempts)");
  return r;
}

Reply ChatClient::Complete(const Request& request) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string body = RequestBody(request);
  const std::string key = Sha256Hex(options_.model + "\n" + body);
  Reply r;
  if (cache_) {
    if (auto hit = cache_->Get(key)) {
      std::string why;
      if (ParseBody(*hit, &r, &why)) {
        r.ok = r.cached = true;
        r.latency_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        Record(r);
        return r;
      }
      r = {};  // a damaged entry is asked again and overwritten
    }
  }
  {
    std::unique_lock<std::mutex> lock(slots_mutex_);
    slots_cv_.wait(lock, [this] { return in_flight_ < options_.max_concurrency; });
    ++in_flight_;
  }
  r = Send(body, key);
  {
    std::lock_guard<std::mutex> lock(slots_mutex_);
    --in_flight_;
  }
  slots_cv_.notify_one();
  r.latency_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Record(r);
  return r;
}

void ChatClient::Record(const Reply& r) {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  ++stats_.calls;
  stats_.http_requests += r.attempts;
  if (r.cached) ++stats_.cache_hits;
  if (!r.ok) {
    ++stats_.failures;
    return;
  }
  stats_.prompt_tokens += r.prompt_tokens;
  stats_.completion_tokens += r.completion_tokens;
  if (latencies_.size() < kLatencyWindow) {
    latencies_.push_back(r.latency_s);
  } else {
    latencies_[latency_next_] = r.latency_s;
    latency_next_ = (latency_next_ + 1) % kLatencyWindow;
  }
}

Stats ChatClient::stats() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  Stats s = stats_;
  if (!latencies_.empty()) {
    std::vector<double> v = latencies_;
    std::sort(v.begin(), v.end());
    auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))]; };
    s.latency_p50_s = at(0.5);
    s.latency_p99_s = at(0.99);
  }
  return s;
}

void ExportStats(const Stats& s, const std::string& prefix, Counters* c) {
  c->Get(prefix + "calls") = s.calls;
  c->Get(prefix + "cache_hits") = s.cache_hits;
  c->Get(prefix + "failures") = s.failures;
  c->Get(prefix + "retries") = s.retries;
  c->Get(prefix + "prompt_tokens") = s.prompt_tokens;
  c->Get(prefix + "completion_tokens") = s.completion_tokens;
  c->Get(prefix + "latency_p50_us") = static_cast<int64_t>(s.latency_p50_s * 1e6);
  c->Get(prefix + "latency_p99_us") = static_cast<int64_t>(s.latency_p99_s * 1e6);
}

std::string Base64(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8) | uint8_t(bytes[i + 2]);
    out += table[v >> 18];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += table[v & 63];
  }
  if (i + 1 == bytes.size()) {
    const uint32_t v = uint8_t(bytes[i]) << 16;
    out += table[v >> 18];
    out += table[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const uint32_t v = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8);
    out += table[v >> 18];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

std::optional<double> ParseProbability(const std::string& text) {
  static const std::regex number(R"(([0-9]+(\.[0-9]+)?|\.[0-9]+)\s*(%)?)");
  std::smatch m;
  if (!std::regex_search(text, m, number)) return std::nullopt;
  double v = std::strtod(m[1].str().c_str(), nullptr);
  if (m[3].matched || v > 1) v /= 100;
  if (!(v >= 0 && v <= 1)) return std::nullopt;
  return v;
}

}  // namespace mnemo::llm
