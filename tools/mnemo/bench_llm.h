#pragma once
// The model options `bench memory`, `bench search` and `bench tasks` share: with
// --llm-endpoint URL --llm-model NAME they add the model's rows (quality beside the built-in
// backends, latency p50/p99, tokens per decision); without them they say no endpoint was given
// and run as before.
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "llm/chat_client.h"

namespace mnemo::tools {

struct LlmBenchOptions {
  std::string endpoint, model;
  std::string cache_file;  ///< SQLite response cache: a rerun costs nothing
  std::string key_env = "MNEMO_LLM_API_KEY";
  double timeout_s = 60;
  bool enabled() const { return !endpoint.empty(); }
};

void AddLlmBenchOptions(CLI::App* cmd, LlmBenchOptions* o);

/// What the JSON says when no endpoint was given.
nlohmann::json NoLlmEndpoint();

/// The client; nullptr with `error` on a bad endpoint or cache (the bench then exits 2).
std::shared_ptr<llm::ChatClient> MakeLlmClient(const LlmBenchOptions& o, std::string* error);

/// {"endpoint", "model", "calls", "cache_hits", "failures", "latency_s": {p50, p99},
///  "tokens_per_decision"} for `decisions` decisions (frames asked, search decisions, steps).
nlohmann::json LlmModelJson(const LlmBenchOptions& o, const llm::Stats& s, double decisions);

/// A --set list for the real services: program_planner / likelihood / vlm pointed at the endpoint.
std::vector<std::string> LlmServiceOverrides(const LlmBenchOptions& o, const std::string& service, const std::string& block);

}  // namespace mnemo::tools
