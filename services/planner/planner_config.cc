#include "planner_config.h"

#include <fstream>

#include "core/robot_set.h"
#include "llm/chat_client.h"

namespace mnemo::planner {

bool ValidateConfig(const config::PlannerConfig& c, const ConfigLoader& loader, ConfigError* error) {
  auto fail = [&](const std::string& f, const std::string& why) {
    *error = loader.ErrorAt(c, f, why);
    return false;
  };
  planning::SearchStrategy s;
  if (!planning::ParseStrategy(c.strategy(), &s) || s == planning::SearchStrategy::kOracle) {
    return fail("strategy", "must be lsp, myopic-optimistic or myopic-learned");
  }
  if (c.likelihood() != "learned" && c.likelihood() != "table" && c.likelihood() != "uniform" && c.likelihood() != "llm") {
    return fail("likelihood", "must be learned, table, uniform or llm");
  }
  if (c.program_planner() != "model" && c.program_planner() != "llm") return fail("program_planner", "must be model or llm");
  if (c.likelihood() == "llm" || c.program_planner() == "llm") {
    if (!c.has_llm() || c.llm().endpoint().empty()) {
      return fail(c.likelihood() == "llm" ? "likelihood" : "program_planner", "llm needs llm { endpoint: ... model: ... }");
    }
    llm::ClientOptions o;
    std::string field, why;
    if (!llm::OptionsFromConfig(c.llm(), &o, &field, &why)) return fail("llm." + field, why);
  }
  if (c.likelihood() == "table" && c.likelihood_file().empty()) return fail("likelihood_file", "is required for table");
  if (!c.likelihood_file().empty() && !std::ifstream(c.likelihood_file())) {
    return fail("likelihood_file", "cannot open '" + c.likelihood_file() + "'");
  }
  if (!(c.uniform_p() > 0 && c.uniform_p() <= 1)) return fail("uniform_p", "must be in (0, 1]");
  if (!(c.search_cost_m() >= 0)) return fail("search_cost_m", "must be >= 0");
  if (c.max_steps() < 1) return fail("max_steps", "must be >= 1");
  if (c.all_search_stop() != "expected_value" && c.all_search_stop() != "exhaustive") {
    return fail("all_search_stop", "must be expected_value or exhaustive");
  }
  if (!(c.all_instance_value_m() > 0)) return fail("all_instance_value_m", "must be > 0");
  if (!(c.all_second_look_share() >= 0 && c.all_second_look_share() <= 1)) {
    return fail("all_second_look_share", "must be in [0, 1]");
  }
  if (!(c.memory_wait_s() > 0)) return fail("memory_wait_s", "must be > 0");
  if (!(c.policy_wait_s() >= 0 && c.policy_wait_s() <= 600)) return fail("policy_wait_s", "must be in [0, 600] seconds");
  if (c.max_robots() < 1 || c.max_robots() > 10000) return fail("max_robots", "must be in [1, 10000]");
  {
    RobotSet robots;
    std::string bad;
    if (!robots.Parse(c.robots(), &bad)) return fail("robots", bad);
  }
  return true;
}

PlannerOptions PlannerOptionsFrom(const config::PlannerConfig& c) {
  PlannerOptions o;
  planning::ParseStrategy(c.strategy(), &o.strategy);  // validated
  if (c.demonstrator()) o.strategy = planning::SearchStrategy::kOracle;
  o.search_cost_m = c.search_cost_m();
  o.max_steps = c.max_steps();
  o.all_stop = c.all_search_stop() == "exhaustive" ? AllStop::kExhaustive : AllStop::kExpectedValue;
  o.all_instance_value_m = c.all_instance_value_m();
  o.all_second_look_share = c.all_second_look_share();
  o.step_failure_cost_m = c.step_failure_cost_m();
  o.step_retry_below = c.step_retry_below();
  o.step_verify_below = c.step_verify_below();
  o.step_verify_gain = c.step_verify_gain();
  return o;
}

bool StartingPolicyFrom(const config::PlannerConfig& c, StartingPolicy* out, std::string* error) {
  *out = {};
  if (c.likelihood() == "table") {
    // 0.02: P for a (receptacle, object) pair the table does not list.
    auto t = planning::TableLikelihood::Load(c.likelihood_file(), 0.02, error);
    if (!t) return false;
    out->likelihood = std::move(t);
    return true;
  }
  if ((c.likelihood() == "learned" || c.likelihood() == "llm") && !c.likelihood_file().empty()) {
    records::LikelihoodModel model;
    auto learned = std::make_shared<planning::LearnedLikelihood>();
    if (!planning::LoadPolicyText(c.likelihood_file(), &model, learned.get(), error)) return false;
    out->likelihood = learned;
    out->model = std::move(model);
    return true;
  }
  out->likelihood = std::make_shared<planning::UniformLikelihood>(c.uniform_p());
  return true;
}

}  // namespace mnemo::planner
