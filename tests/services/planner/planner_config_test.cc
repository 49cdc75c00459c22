// The planner's config: what the service validates, the options it builds, the policy it starts on.
#include "planner_config.h"

#include <fstream>

#include <gtest/gtest.h>

#include "test_support.h"

namespace mnemo::planner {
namespace {

TEST(PlannerConfig, TheDefaultsAreValidAndAreTheTaskPlannersOwn) {
  const config::PlannerConfig c;
  ConfigLoader loader;
  ConfigError err;
  EXPECT_TRUE(ValidateConfig(c, loader, &err)) << err.ToString();
  const PlannerOptions from = PlannerOptionsFrom(c), core;
  EXPECT_EQ(from.strategy, core.strategy);
  EXPECT_EQ(from.search_cost_m, core.search_cost_m);
  EXPECT_EQ(from.max_steps, core.max_steps);
  EXPECT_EQ(from.all_stop, core.all_stop);
  EXPECT_EQ(from.all_instance_value_m, core.all_instance_value_m);
  EXPECT_EQ(from.all_second_look_share, core.all_second_look_share);
  EXPECT_EQ(from.step_failure_cost_m, core.step_failure_cost_m);
  EXPECT_EQ(from.step_retry_below, core.step_retry_below);
  EXPECT_EQ(from.step_verify_below, core.step_verify_below);
  EXPECT_EQ(from.step_verify_gain, core.step_verify_gain);
}

TEST(PlannerConfig, EveryFieldReachesTheOptionOfItsNameAndADemonstratorSearchesByTheOracle) {
  config::PlannerConfig c;
  ConfigLoader loader;
  ConfigError err;
  ASSERT_TRUE(test::LoadConfigText("strategy: \"myopic-learned\"\nsearch_cost_m: 1.5\n",
                                   {"max_steps=12", "all_search_stop=exhaustive", "all_instance_value_m=300",
                                    "all_second_look_share=0.05", "step_failure_cost_m=7", "step_retry_below=0.4",
                                    "step_verify_below=0.7", "step_verify_gain=0.2"},
                                   &c, &loader, &err))
      << err.ToString();
  ASSERT_TRUE(ValidateConfig(c, loader, &err)) << err.ToString();
  PlannerOptions o = PlannerOptionsFrom(c);
  EXPECT_EQ(o.strategy, planning::SearchStrategy::kMyopicLearned);
  EXPECT_EQ(o.search_cost_m, 1.5);
  EXPECT_EQ(o.max_steps, 12);
  EXPECT_EQ(o.all_stop, AllStop::kExhaustive);
  EXPECT_EQ(o.all_instance_value_m, 300);
  EXPECT_EQ(o.all_second_look_share, 0.05);
  EXPECT_EQ(o.step_failure_cost_m, 7);
  EXPECT_EQ(o.step_retry_below, 0.4);
  EXPECT_EQ(o.step_verify_below, 0.7);
  EXPECT_EQ(o.step_verify_gain, 0.2);
  c.set_demonstrator(true);
  EXPECT_EQ(PlannerOptionsFrom(c).strategy, planning::SearchStrategy::kOracle);
}

TEST(PlannerConfig, ABadFieldIsNamedWithTheLineThatSetIt) {
  struct Case {
    std::string text, field;
    int line;  // 0: the field was not set in the file (the check is about a field left unset)
    std::string says;
  };
  for (const Case& k : std::vector<Case>{{"strategy: \"oracle\"\n", "strategy", 1, "lsp, myopic-optimistic or myopic-learned"},
                                         {"max_steps: 3\nlikelihood: \"table\"\n", "likelihood_file", 0, "required for table"},
                                         {"likelihood_file: \"/no/such/model.pbtxt\"\n", "likelihood_file", 1, "cannot open"},
                                         {"\nall_second_look_share: 2\n", "all_second_look_share", 2, "[0, 1]"},
                                         {"max_steps: 3\nprogram_planner: \"llm\"\n", "program_planner", 2, "llm needs llm { endpoint"}}) {
    config::PlannerConfig c;
    ConfigLoader loader;
    ConfigError err;
    ASSERT_TRUE(test::LoadConfigText(k.text, {}, &c, &loader, &err)) << err.ToString();
    EXPECT_FALSE(ValidateConfig(c, loader, &err)) << k.text;
    EXPECT_EQ(err.field, k.field) << k.text;
    EXPECT_EQ(err.line, k.line) << k.text;
    EXPECT_NE(err.message.find(k.says), std::string::npos) << err.message;
  }
}

TEST(PlannerConfig, ThePolicyItStartsOnComesFromItsFileOrIsUniform) {
  config::PlannerConfig c;
  StartingPolicy start;
  std::string error;
  ASSERT_TRUE(StartingPolicyFrom(c, &start, &error)) << error;
  ASSERT_TRUE(start.likelihood);
  EXPECT_FALSE(start.model);
  EXPECT_DOUBLE_EQ(start.likelihood->P("kitchen", "CounterTop", "Apple"), c.uniform_p());
  // A learned model, in text format, with a count that makes apples likely on counter tops.
  const std::string path = test::TempDir("planner-config") + "/model.pbtxt";
  std::ofstream(path) << "format_version: 1\nversion: 4\ncounts { room_type: \"kitchen\" receptacle_type: \"CounterTop\" "
                         "object_type: \"Apple\" found: 40 searched: 40 }\n";
  c.set_likelihood("learned");
  c.set_likelihood_file(path);
  ASSERT_TRUE(StartingPolicyFrom(c, &start, &error)) << error;
  ASSERT_TRUE(start.model);
  EXPECT_EQ(start.model->version(), 4u);
  EXPECT_GT(start.likelihood->P("kitchen", "CounterTop", "Apple"), 0.8);
  // A file that is no model: the error names it.
  std::ofstream(path) << "no_such_field: 1\n";
  EXPECT_FALSE(StartingPolicyFrom(c, &start, &error));
  EXPECT_NE(error.find(path + ": not a LikelihoodModel"), std::string::npos) << error;
}

}  // namespace
}  // namespace mnemo::planner
