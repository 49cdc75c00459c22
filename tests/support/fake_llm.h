#pragma once
// A test-only OpenAI-compatible chat-completions server: serves recorded replies and faults
// (delays past a client's timeout, HTTP 429 with Retry-After, 500, malformed JSON, a reply
// without choices, any text a model might write). It checks the protocol and mnemo's fault
// handling, never a model's quality.
//
// A script is a JSON list of rules, tried in order against the request (the text of every
// message, concatenated); the first rule whose "contains" occurs in it answers, with its replies
// in turn (the last one repeats):
//   [{"contains": "likelihood", "replies": [{"status": 429, "retry_after": 0}, {"content": "25%"}]}]
// A reply: "content" (the assistant text), or "status" (an error), "raw" (a body sent verbatim
// with 200), "delay_s" (before answering), "logprobs" ([{"token": "Yes", "logprob": -0.1}, ...]:
// the first token's top alternatives), "echo_authorization" (the request's Authorization header
// in an error body: a client must not log it). Unmatched requests get HTTP 404.
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace httplib {
class Server;
}

namespace mnemo::test {

class FakeLlmServer {
 public:
  FakeLlmServer();
  ~FakeLlmServer();
  /// Listens on 127.0.0.1 (port 0: any free one); https when `tls_cert` and `tls_key` (PEM files)
  /// are given. False with `error` on a bad script or certificate.
  bool Start(const nlohmann::json& script, int port, std::string* error, const std::string& tls_cert = "",
             const std::string& tls_key = "");
  static bool LoadScript(const std::string& path, nlohmann::json* script, std::string* error);
  int port() const { return port_; }
  std::string url() const { return (tls_ ? "https" : "http") + std::string("://127.0.0.1:") + std::to_string(port_) + "/v1"; }
  void Stop();
  /// Request bodies received so far, in order.
  std::vector<nlohmann::json> requests() const;
  std::vector<std::string> authorizations() const;

 private:
  struct Rule {
    std::string contains;
    std::vector<nlohmann::json> replies;
    size_t next = 0;
  };
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  int port_ = 0;
  bool tls_ = false;
  mutable std::mutex mutex_;
  std::vector<Rule> rules_;
  std::vector<nlohmann::json> requests_;
  std::vector<std::string> authorizations_;
};

/// The concatenated text of a chat-completions request's messages (what rules match against).
std::string RequestText(const nlohmann::json& body);

}  // namespace mnemo::test
