// The trainer's config: what the service validates and the options it builds from it.
#include "trainer_config.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace mnemo::trainer {
namespace {

TEST(TrainerConfig, TheDefaultsAreValidAndAreTheAssignersOwn) {
  config::TrainerConfig c;
  ConfigLoader loader;
  ConfigError err;
  EXPECT_TRUE(ValidateConfig(c, loader, &err)) << err.ToString();
  c.mutable_episodes()->set_first_seed(0);
  c.mutable_episodes()->set_last_seed(9);
  EXPECT_TRUE(ValidateConfig(c, loader, &err)) << err.ToString();
  const AssignerOptions from = AssignerOptionsFrom(c.episodes(), "r"), core;
  EXPECT_EQ(from.sequential, core.sequential);
  EXPECT_EQ(from.max_rollouts, core.max_rollouts);
  EXPECT_EQ(from.worker_lost_s, core.worker_lost_s);
  EXPECT_EQ(from.start_timeout_s, core.start_timeout_s);
  EXPECT_EQ(from.episode_timeout_s, core.episode_timeout_s);
  EXPECT_EQ(from.max_retries, core.max_retries);
  EXPECT_EQ(SamplerOptionsFrom(c.episodes()).sampling, SamplerOptions().sampling);
  EXPECT_EQ(SamplerOptionsFrom(c.episodes()).temperature, SamplerOptions().temperature);
  EXPECT_EQ(LikelihoodOptionsFrom(c).backoff_strength, planning::LearnedLikelihood::Options().backoff_strength);
}

TEST(TrainerConfig, EveryFieldReachesTheOptionOfItsName) {
  config::TrainerConfig c;
  ConfigLoader loader;
  ConfigError err;
  ASSERT_TRUE(test::LoadConfigText("backoff_strength: 5\nepisodes { first_seed: 3 last_seed: 8 sampling: \"uniform\" }\n",
                                   {"episodes.temperature=2", "episodes.max_rollouts=40", "episodes.worker_lost_s=7",
                                    "episodes.start_timeout_s=11", "episodes.episode_timeout_s=90", "episodes.max_retries=1"},
                                   &c, &loader, &err))
      << err.ToString();
  ASSERT_TRUE(ValidateConfig(c, loader, &err)) << err.ToString();
  EXPECT_EQ(LikelihoodOptionsFrom(c).backoff_strength, 5);
  const SamplerOptions s = SamplerOptionsFrom(c.episodes());
  EXPECT_EQ(s.sampling, Sampling::kUniform);
  EXPECT_EQ(s.temperature, 2);
  const AssignerOptions a = AssignerOptionsFrom(c.episodes(), "run-7");
  EXPECT_EQ(a.run_id, "run-7");
  EXPECT_FALSE(a.sequential);
  EXPECT_EQ(a.max_rollouts, 40u);
  EXPECT_EQ(a.worker_lost_s, 7);
  EXPECT_EQ(a.start_timeout_s, 11);
  EXPECT_EQ(a.episode_timeout_s, 90);
  EXPECT_EQ(a.max_retries, 1u);
  EXPECT_GT(a.stall_s, 0);  // the service's own stalls are not its workers' silence
  c.mutable_episodes()->set_sampling("sequential");
  EXPECT_TRUE(AssignerOptionsFrom(c.episodes(), "r").sequential);
}

TEST(TrainerConfig, ABadFieldIsNamedWithTheLineThatSetIt) {
  config::TrainerConfig c;
  ConfigLoader loader;
  ConfigError err;
  ASSERT_TRUE(test::LoadConfigText("episodes {\n  first_seed: 9\n  last_seed: 3\n}\n", {}, &c, &loader, &err)) << err.ToString();
  EXPECT_FALSE(ValidateConfig(c, loader, &err));
  EXPECT_EQ(err.field, "episodes.last_seed");
  EXPECT_EQ(err.line, 3);
  EXPECT_NE(err.message.find(">= first_seed"), std::string::npos) << err.message;
  config::TrainerConfig d;
  ConfigLoader l2;
  ASSERT_TRUE(test::LoadConfigText("episodes { first_seed: 1 last_seed: 2 }\n", {"episodes.sampling=greedy"}, &d, &l2, &err));
  EXPECT_FALSE(ValidateConfig(d, l2, &err));
  EXPECT_EQ(err.field, "episodes.sampling");
  EXPECT_EQ(err.file, "--set");
  EXPECT_NE(err.message.find("\"greedy\""), std::string::npos) << err.message;
}

}  // namespace
}  // namespace mnemo::trainer
