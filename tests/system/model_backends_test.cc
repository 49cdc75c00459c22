// The three model backends switched on from the config alone, through the real processes
// (`mnemo run` starting camera_source, memory and planner), against the fake OpenAI-compatible
// server as a process. These check the wiring, the protocol and the fault handling end to end,
// not a model's quality.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

struct FakeServer {
  std::unique_ptr<Subprocess> process;
  std::string url, requests_path;
  /// Stops the server; the request bodies it received.
  std::vector<json> Requests() {
    process->Stop();
    std::vector<json> out;
    std::ifstream in(requests_path);
    for (std::string line; std::getline(in, line);) out.push_back(json::parse(line));
    return out;
  }
};

FakeServer StartServer(const std::string& dir, const json& script) {
  FakeServer s;
  const std::string script_path = dir + "/script.json";
  std::ofstream(script_path) << script.dump();
  s.requests_path = dir + "/requests.jsonl";
  s.process = test::Start({"fake_llm_server", "--script", script_path, "--requests", s.requests_path});
  EXPECT_TRUE(s.process && s.process->WaitForLine("listening ", 10s));
  for (const auto& l : s.process->Lines()) {
    if (l.rfind("listening ", 0) == 0) s.url = "http://127.0.0.1:" + l.substr(10) + "/v1";
  }
  return s;
}

struct RunOutput {
  int rc = -1;
  json result;
  std::string log;
};

RunOutput MnemoRun(std::vector<std::string> args) {
  std::vector<std::string> argv = {"mnemo", "run", "--seeds", "1-1", "--domain", std::to_string(test::TestDomain()), "--db", "",
                                   "--report", ""};
  argv.insert(argv.end(), args.begin(), args.end());
  auto p = test::Start(argv);
  RunOutput out;
  if (!p) return out;
  out.rc = p->Wait(240s).value_or(-1);
  std::string json_text;
  bool in = false;
  for (const auto& l : p->Lines()) {
    if (l == "{") in = true;
    (in ? json_text : out.log) += l + "\n";
    if (l == "}") in = false;
  }
  if (!json_text.empty()) out.result = json::parse(json_text);
  return out;
}

std::string Text(const json& request) {
  std::string out;
  for (const auto& m : request["messages"]) {
    if (m["content"].is_string()) out += m["content"].get<std::string>() + "\n";
    else
      for (const auto& p : m["content"])
        if (p["type"] == "text") out += p["text"].get<std::string>() + "\n";
  }
  return out;
}

bool HasImage(const json& request) {
  for (const auto& m : request["messages"]) {
    if (!m["content"].is_array()) continue;
    for (const auto& p : m["content"])
      if (p["type"] == "image_url" && p["image_url"]["url"].get<std::string>().rfind("data:image/jpeg;base64,", 0) == 0) return true;
  }
  return false;
}

TEST(ModelBackends, TheVlmProposerAndTheLlmPlannerRunFromConfigFilesThroughTheRealServices) {
  const std::string dir = test::TempDir("model_backends_vlm_planner");
  // The memory's first reply is malformed (it must change nothing and be counted), later ones say
  // nothing changed. The planner waits once, then (seeing the wait succeeded) declares it done.
  auto server = StartServer(dir, json::parse(R"js([
    {"contains": "Operations:", "replies": [{"content": "Add the mug over there"}, {"content": "No updates"}]},
    {"contains": "0. wait() -> ok", "replies": [{"content": "done()"}]},
    {"contains": "Next step:", "replies": [{"content": "I will wait first."}, {"content": "wait()"}]}])js"));
  ASSERT_FALSE(server.url.empty());
  std::ofstream(dir + "/memory.pbtxt") << "proposer: \"vlm\"\nvlm { endpoint: \"" << server.url << "\" model: \"fake-vlm\" }\n";
  std::ofstream(dir + "/planner.pbtxt") << "program_planner: \"llm\"\nllm { endpoint: \"" << server.url
                                        << "\" model: \"fake-llm\" backoff_s: 0.01 }\n";
  const RunOutput r = MnemoRun({"--config", "memory=" + dir + "/memory.pbtxt", "--config", "planner=" + dir + "/planner.pbtxt"});
  ASSERT_EQ(r.rc, 0) << r.log;
  ASSERT_EQ(r.result["episodes"].size(), 1u) << r.log;
  const json& ep = r.result["episodes"][0];
  EXPECT_EQ(ep["planner_status"], "gave up: the model declared the task done") << r.log;
  EXPECT_NE(r.log.find("wait()"), std::string::npos) << r.log;  // the model's step ran on the robot
  EXPECT_NE(r.log.find("vlm reply for frame"), std::string::npos) << "the malformed reply was not reported:\n" << r.log;
  const auto requests = server.Requests();
  int vlm = 0, planner = 0, reprompts = 0, saw_result = 0;
  for (const auto& q : requests) {
    const std::string text = Text(q);
    if (q["model"] == "fake-vlm") {
      ++vlm;
      EXPECT_TRUE(HasImage(q)) << "a vlm request without the frame";
      EXPECT_NE(text.find("Camera pose: position"), std::string::npos);
      EXPECT_NE(text.find("Memory:\n1: "), std::string::npos) << text;  // M^0: the static map's furniture
    } else {
      ++planner;
      EXPECT_NE(text.find("House:\n- "), std::string::npos) << text;
      EXPECT_NE(text.find("Task: " + ep["instruction"].get<std::string>()), std::string::npos) << text;
      if (text.find("cannot be executed") != std::string::npos) ++reprompts;
      if (text.find("0. wait() -> ok") != std::string::npos) ++saw_result;
    }
  }
  EXPECT_GE(vlm, 2);
  EXPECT_GE(planner, 3);
  EXPECT_EQ(reprompts, 1);   // the first planner reply was no program: sent back once
  EXPECT_GE(saw_result, 1);  // the executed step's result reached the next prompt
}

TEST(ModelBackends, TheLlmLikelihoodRunsFromOverridesAndARerunIsServedByTheCache) {
  const std::string dir = test::TempDir("model_backends_likelihood");
  auto server = StartServer(dir, json::parse(R"js([{"contains": "What is the likelihood", "replies": [{"content": "35%"}]}])js"));
  ASSERT_FALSE(server.url.empty());
  const std::vector<std::string> sets = {"--set", "planner.likelihood=llm", "--set", "planner.llm.endpoint=" + server.url,
                                         "--set", "planner.llm.model=fake", "--set", "planner.llm.cache_file=" + dir + "/cache.sqlite"};
  const RunOutput first = MnemoRun(sets);
  ASSERT_EQ(first.rc, 0) << first.log;
  ASSERT_EQ(first.result["episodes"].size(), 1u);
  const RunOutput second = MnemoRun(sets);
  ASSERT_EQ(second.rc, 0) << second.log;
  const auto requests = server.Requests();
  ASSERT_FALSE(requests.empty()) << "the planner never asked the model";
  for (const auto& q : requests) EXPECT_NE(Text(q).find("in the "), std::string::npos);
  // The same homes, the same questions: the rerun asked nothing new and planned the same steps.
  std::set<std::string> distinct;
  for (const auto& q : requests) distinct.insert(Text(q));
  EXPECT_EQ(distinct.size(), requests.size()) << "a question was asked twice despite the cache";
  // On a mismatch, both runs' waits and the planner's words say which run planned on what.
  const std::string why = "first: " + first.result["pipeline"].dump() + " " + first.result["episodes"][0].dump() +
                          "\nsecond: " + second.result["pipeline"].dump() + " " + second.result["episodes"][0].dump();
  EXPECT_EQ(first.result["episodes"][0]["planning_cycles"], second.result["episodes"][0]["planning_cycles"]) << why;
  EXPECT_EQ(first.result["episodes"][0]["success"], second.result["episodes"][0]["success"]) << why;
}

json BenchJson(std::vector<std::string> args) {
  args.insert(args.begin(), {"mnemo", "bench"});
  auto p = test::Start(args);
  if (!p || p->Wait(240s).value_or(-1) != 0) return nullptr;
  std::string text;
  bool in = false;
  for (const auto& l : p->Lines()) {
    if (l == "{") in = true;
    if (in) text += l + "\n";
    if (l == "}") in = false;
  }
  return text.empty() ? json() : json::parse(text);
}

TEST(ModelBackends, BenchmarksAddTheModelsRowsOnlyWhenGivenAnEndpoint) {
  const std::string dir = test::TempDir("model_backends_bench");
  auto server = StartServer(dir, json::parse(R"js([{"contains": "What is the likelihood", "replies": [{"content": "30%"}]},
                                                   {"contains": "Operations:", "replies": [{"content": "No updates"}]}])js"));
  ASSERT_FALSE(server.url.empty());
  const std::vector<std::string> search = {"search", "--seeds", "0-4", "--train-seeds", "10000-10009"};
  std::vector<std::string> with = search;
  with.insert(with.end(), {"--llm-endpoint", server.url, "--llm-model", "fake"});
  const json a = BenchJson(with);
  ASSERT_TRUE(a.is_object());
  ASSERT_TRUE(a["strategies"].contains("lsp-llm"));
  EXPECT_GT(a["llm"]["calls"].get<int>(), 0);
  EXPECT_EQ(a["llm"]["failures"], 0);
  EXPECT_GT(a["llm"]["latency_s"]["p50"].get<double>(), 0);
  EXPECT_GT(a["llm"]["latency_s"]["p99"].get<double>(), 0);
  EXPECT_GT(a["llm"]["tokens_per_decision"].get<double>(), 0);
  const json b = BenchJson(search);
  ASSERT_TRUE(b.is_object());
  EXPECT_FALSE(b["strategies"].contains("lsp-llm"));
  EXPECT_NE(b["llm"].get<std::string>().find("no endpoint given"), std::string::npos);
  EXPECT_EQ(a["strategies"]["lsp"]["mean_cost_m"], b["strategies"]["lsp"]["mean_cost_m"]);  // nothing else changed
  const json m = BenchJson({"memory", "--seeds", "0-0", "--synthetic-trials", "5", "--llm-endpoint", server.url, "--llm-model", "fake-vlm"});
  ASSERT_TRUE(m.is_object());
  const json& row = m["vlm_faulty_detector"];
  ASSERT_TRUE(row.is_object()) << row.dump();
  EXPECT_GT(row["replies"]["asked"].get<int>(), 0);
  EXPECT_EQ(row["replies"]["rejected"], 0);
  EXPECT_GT(row["model"]["tokens_per_decision"].get<double>(), 0);
  EXPECT_TRUE(row["node"].contains("f1"));
  int vlm_requests = 0;
  for (const auto& q : server.Requests()) vlm_requests += q["model"] == "fake-vlm" && HasImage(q);
  EXPECT_EQ(vlm_requests, row["replies"]["asked"].get<int>());
}

TEST(ModelBackends, TheShippedExampleConfigsLoadAndTheServicesStart) {
  // No server needs to listen for a service to start: the first request is made on the first frame or task.
  const std::string dir = test::TempDir("model_backends_configs");
  for (const std::string service : {"memory", "planner"}) {
    // The response cache goes to the test's folder, not the working directory.
    const std::string cache = std::string(service == "memory" ? "vlm" : "llm") + ".cache_file=" + dir + "/cache.sqlite";
    auto p = test::StartReady({service, "--config", test::SourcePath("deploy/config/llm/" + service + ".pbtxt"), "--domain",
                               std::to_string(test::TestDomain()), "--set", cache});
    ASSERT_TRUE(p) << service;
    EXPECT_EQ(p->Stop(), 0) << service;
  }
}

TEST(ModelBackends, ABackendWithoutAnEndpointIsAConfigErrorNamingTheField) {
  const RunOutput r = MnemoRun({"--set", "planner.likelihood=llm"});
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.log.find("likelihood"), std::string::npos) << r.log;
  EXPECT_NE(r.log.find("llm needs llm { endpoint"), std::string::npos) << r.log;
}

}  // namespace
}  // namespace mnemo
