#include "bench_llm.h"

#include <cstdlib>

namespace mnemo::tools {

void AddLlmBenchOptions(CLI::App* cmd, LlmBenchOptions* o) {
  cmd->add_option("--llm-endpoint", o->endpoint, "an OpenAI-compatible API, http(s)://host:port/v1: adds the model's rows");
  cmd->add_option("--llm-model", o->model, "the model name the endpoint serves");
  cmd->add_option("--llm-cache", o->cache_file, "SQLite response cache (reruns are free and identical)");
  cmd->add_option("--llm-key-env", o->key_env, "environment variable holding the API key")->capture_default_str();
  cmd->add_option("--llm-timeout", o->timeout_s, "seconds per request")->capture_default_str();
}

nlohmann::json NoLlmEndpoint() {
  return "no endpoint given (--llm-endpoint URL --llm-model NAME add the model's rows); ran the built-in backends only";
}

std::shared_ptr<llm::ChatClient> MakeLlmClient(const LlmBenchOptions& o, std::string* error) {
  llm::ClientOptions c;
  c.endpoint = o.endpoint;
  c.model = o.model;
  c.cache_file = o.cache_file;
  c.timeout_s = o.timeout_s;
  c.backoff_s = 0.2;
  if (const char* k = std::getenv(o.key_env.c_str())) c.api_key = k;
  if (o.model.empty()) {
    *error = "--llm-endpoint needs --llm-model";
    return nullptr;
  }
  return llm::ChatClient::Create(c, error);
}

nlohmann::json LlmModelJson(const LlmBenchOptions& o, const llm::Stats& s, double decisions) {
  return {{"endpoint", o.endpoint},
          {"model", o.model},
          {"calls", s.calls},
          {"cache_hits", s.cache_hits},
          {"failures", s.failures},
          {"retries", s.retries},
          {"latency_s", {{"p50", s.latency_p50_s}, {"p99", s.latency_p99_s}}},
          {"decisions", decisions},
          {"tokens_per_decision", decisions > 0 ? static_cast<double>(s.prompt_tokens + s.completion_tokens) / decisions : 0.0}};
}

std::vector<std::string> LlmServiceOverrides(const LlmBenchOptions& o, const std::string& service, const std::string& block) {
  std::vector<std::string> out = {service + "." + block + ".endpoint=" + o.endpoint, service + "." + block + ".model=" + o.model,
                                  service + "." + block + ".api_key_env=" + o.key_env,
                                  service + "." + block + ".timeout_s=" + std::to_string(o.timeout_s)};
  if (!o.cache_file.empty()) out.push_back(service + "." + block + ".cache_file=" + o.cache_file);
  return out;
}

}  // namespace mnemo::tools
