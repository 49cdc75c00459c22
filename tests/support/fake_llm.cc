#include "fake_llm.h"

#include <chrono>
#include <fstream>
#include <sstream>

#include <httplib.h>

namespace mnemo::test {

using nlohmann::json;

std::string RequestText(const json& body) {
  std::string out;
  if (!body.contains("messages") || !body["messages"].is_array()) return out;
  for (const auto& m : body["messages"]) {
    if (!m.is_object() || !m.contains("content")) continue;
    const json& c = m["content"];
    if (c.is_string()) out += c.get<std::string>() + "\n";
    if (c.is_array()) {
      for (const auto& p : c) {
        if (p.is_object() && p.value("type", "") == "text" && p.contains("text") && p["text"].is_string()) {
          out += p["text"].get<std::string>() + "\n";
        }
      }
    }
  }
  return out;
}

FakeLlmServer::FakeLlmServer() = default;
FakeLlmServer::~FakeLlmServer() { Stop(); }

bool FakeLlmServer::LoadScript(const std::string& path, json* script, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path + ": cannot open";
    return false;
  }
  std::stringstream buf;
  buf << in.rdbuf();
  *script = json::parse(buf.str(), nullptr, false);
  if (script->is_discarded()) {
    *error = path + ": not JSON";
    return false;
  }
  return true;
}

bool FakeLlmServer::Start(const json& script, int port, std::string* error, const std::string& tls_cert, const std::string& tls_key) {
  if (!script.is_array()) {
    *error = "the script must be a JSON list of rules";
    return false;
  }
  for (const auto& r : script) {
    if (!r.is_object() || !r.contains("replies") || !r["replies"].is_array() || r["replies"].empty()) {
      *error = "every rule needs a non-empty \"replies\" list";
      return false;
    }
    rules_.push_back({r.value("contains", ""), r["replies"].get<std::vector<json>>(), 0});
  }
  if (!tls_cert.empty()) {
    auto ssl = std::make_unique<httplib::SSLServer>(tls_cert.c_str(), tls_key.c_str());
    if (!ssl->is_valid()) {
      *error = "cannot load the certificate " + tls_cert + " or key " + tls_key;
      return false;
    }
    server_ = std::move(ssl);
    tls_ = true;
  } else {
    server_ = std::make_unique<httplib::Server>();
  }
  server_->Post(R"(.*/chat/completions)", [this](const httplib::Request& req, httplib::Response& res) {
    const json body = json::parse(req.body, nullptr, false);
    json reply;
    bool found = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      requests_.push_back(body);
      authorizations_.push_back(req.get_header_value("Authorization"));
      const std::string text = body.is_discarded() ? "" : RequestText(body);
      for (auto& rule : rules_) {
        if (text.find(rule.contains) == std::string::npos) continue;
        reply = rule.replies[std::min(rule.next, rule.replies.size() - 1)];
        ++rule.next;
        found = true;
        break;
      }
    }
    if (!found) {
      res.status = 404;
      res.set_content(R"({"error": {"message": "no recorded reply for this request"}})", "application/json");
      return;
    }
    if (reply.contains("delay_s")) std::this_thread::sleep_for(std::chrono::duration<double>(reply["delay_s"].get<double>()));
    const int status = reply.value("status", 200);
    if (status != 200) {
      res.status = status;
      if (reply.contains("retry_after")) res.set_header("Retry-After", std::to_string(reply["retry_after"].get<int>()));
      std::string message = "recorded fault";
      if (reply.value("echo_authorization", false)) message += ": bad key '" + req.get_header_value("Authorization") + "'";
      res.set_content(json{{"error", {{"message", message}}}}.dump(), "application/json");
      return;
    }
    if (reply.contains("raw")) {
      res.set_content(reply["raw"].get<std::string>(), "application/json");
      return;
    }
    const std::string content = reply.value("content", "");
    json choice = {{"index", 0}, {"message", {{"role", "assistant"}, {"content", content}}}, {"finish_reason", "stop"}};
    if (reply.contains("logprobs")) choice["logprobs"] = {{"content", json::array({{{"token", "x"}, {"logprob", 0.0}, {"top_logprobs", reply["logprobs"]}}})}};
    // Token counts as a tokenizer-free stand-in: a token per 4 characters.
    const auto prompt_tokens = static_cast<int64_t>(req.body.size() / 4);
    const auto completion_tokens = static_cast<int64_t>(content.size() / 4 + 1);
    res.set_content(json{{"id", "fake"},
                         {"object", "chat.completion"},
                         {"model", body.is_discarded() ? "" : body.value("model", "")},
                         {"choices", json::array({choice})},
                         {"usage", {{"prompt_tokens", prompt_tokens}, {"completion_tokens", completion_tokens},
                                    {"total_tokens", prompt_tokens + completion_tokens}}}}
                        .dump(),
                    "application/json");
  });
  if (port == 0) {
    port_ = server_->bind_to_any_port("127.0.0.1");
  } else {
    port_ = server_->bind_to_port("127.0.0.1", port) ? port : -1;
  }
  if (port_ <= 0) {
    *error = "cannot listen on 127.0.0.1:" + std::to_string(port);
    return false;
  }
  thread_ = std::thread([this] { server_->listen_after_bind(); });
  // Until the loop runs, stop() would be lost (and the join hang): wait for it. A request made
  // meanwhile waits in the listen backlog.
  for (int i = 0; i < 500 && !server_->is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return true;
}

void FakeLlmServer::Stop() {
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

std::vector<json> FakeLlmServer::requests() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return requests_;
}

std::vector<std::string> FakeLlmServer::authorizations() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return authorizations_;
}

}  // namespace mnemo::test
