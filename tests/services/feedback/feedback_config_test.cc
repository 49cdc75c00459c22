// The feedback service's config: what it validates and the collector options it builds.
#include "feedback_config.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace mnemo::feedback {
namespace {

TEST(FeedbackConfig, TheDefaultsAreValidAndAreTheCollectorsOwn) {
  const config::FeedbackConfig c;
  ConfigLoader loader;
  ConfigError err;
  EXPECT_TRUE(ValidateConfig(c, loader, &err)) << err.ToString();
  const CollectorOptions from = CollectorOptionsFrom(c), core;
  EXPECT_EQ(from.completion_grace_s, core.completion_grace_s);
  EXPECT_EQ(from.stale_after_s, core.stale_after_s);
  EXPECT_EQ(from.max_in_flight, core.max_in_flight);
  EXPECT_EQ(from.max_steps, core.max_steps);
}

TEST(FeedbackConfig, EveryFieldReachesTheOptionOfItsNameAndABadOneIsNamed) {
  config::FeedbackConfig c;
  ConfigLoader loader;
  ConfigError err;
  ASSERT_TRUE(test::LoadConfigText("completion_grace_s: 1\nstale_after_s: 60\n", {"max_in_flight=8", "max_steps=20"}, &c,
                                   &loader, &err))
      << err.ToString();
  ASSERT_TRUE(ValidateConfig(c, loader, &err)) << err.ToString();
  const CollectorOptions o = CollectorOptionsFrom(c);
  EXPECT_EQ(o.completion_grace_s, 1);
  EXPECT_EQ(o.stale_after_s, 60);
  EXPECT_EQ(o.max_in_flight, 8u);
  EXPECT_EQ(o.max_steps, 20u);
  config::FeedbackConfig d;
  ConfigLoader l2;
  ASSERT_TRUE(test::LoadConfigText("database: \"x.db\"\nmax_in_flight: 0\n", {}, &d, &l2, &err));
  EXPECT_FALSE(ValidateConfig(d, l2, &err));
  EXPECT_EQ(err.field, "max_in_flight");
  EXPECT_EQ(err.line, 2);
  config::FeedbackConfig e;
  ConfigLoader l3;
  ASSERT_TRUE(test::LoadConfigText("", {"database="}, &e, &l3, &err));
  EXPECT_FALSE(ValidateConfig(e, l3, &err));
  EXPECT_EQ(err.field, "database");
  config::FeedbackConfig f;
  ConfigLoader l4;
  ASSERT_TRUE(test::LoadConfigText("max_database_mib: -1\n", {}, &f, &l4, &err));
  EXPECT_FALSE(ValidateConfig(f, l4, &err));
  EXPECT_EQ(err.field, "max_database_mib");
}

}  // namespace
}  // namespace mnemo::feedback
