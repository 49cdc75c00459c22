// The collector's service without DDS: an episode's events journalled, the finished episode
// stored and published once, a replay of its events dropped, the memory's per-frame states
// attached once per step.
#include "feedback_service.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace mnemo::feedback {
namespace {

class FakePort : public FeedbackPort {
 public:
  void PublishRecord(const msg::EpisodeRecord& r) override { records.push_back(r.episode_id()); }
  void SetDegraded(bool d) override { degraded.push_back(d); }
  std::vector<std::string> records;
  std::vector<bool> degraded;
};

void Episode(FeedbackService& s, const std::string& ep) {
  auto ok = [](bool b, const std::string& why) { EXPECT_TRUE(b) << why; return b; };
  s.On("task", "robot_0", ep, [&](Collector& c, double now, std::string* why) {
    return ok(c.OnTask(now, "robot_0", ep, ep, "Find a cup.", {}, why), *why);
  });
  records::StepRecord step;
  step.set_action_id(ep + "/0");
  step.set_program("navigate(\"counter_top_1\")");
  s.On("action", "robot_0", ep, [&](Collector& c, double now, std::string* why) {
    return ok(c.OnAction(now, "robot_0", ep, 0, step, why), *why);
  });
  s.On("result", "robot_0", ep, [&](Collector& c, double now, std::string* why) {
    return ok(c.OnResult(now, "robot_0", ep, ep + "/0", true, 1, "", 2.0, 3, FailureCause::kNone, "", why), *why);
  });
  s.On("step feedback", "robot_0", ep, [&](Collector& c, double now, std::string* why) {
    return ok(c.OnStepFeedback(now, "robot_0", ep, ep + "/0", true, "", why), *why);
  });
  records::OutcomeRecord o;
  o.set_success(true);
  o.set_percent_complete(1.0);
  s.On("task feedback", "robot_0", ep, [&](Collector& c, double now, std::string* why) {
    return ok(c.OnTaskFeedback(now, "robot_0", ep, o, why), *why);
  });
}

TEST(FeedbackService, AFinishedEpisodeIsStoredAndPublishedOnceAndItsReplayDropped) {
  config::FeedbackConfig c;
  c.set_database(test::TempDir("feedback_service_once") + "/feedback.db");
  c.set_completion_grace_s(0);
  ServiceContext ctx;
  FakePort port;
  std::string error;
  auto s = FeedbackService::Create(c, ctx, port, &error);
  ASSERT_TRUE(s) << error;
  Episode(*s, "ep_1");
  s->Tick();
  ASSERT_EQ(port.records.size(), 1u);
  EXPECT_EQ(port.records[0], "ep_1");
  EXPECT_EQ(ctx.counters().Get("episodes_stored").load(), 1);
  Episode(*s, "ep_1");  // a collector's journal topics replay what it stored already
  s->Tick();
  EXPECT_EQ(port.records.size(), 1u);
  EXPECT_EQ(ctx.counters().Get("events_of_stored_episodes").load(), 5);
  EXPECT_TRUE(port.degraded.empty());
  EXPECT_EQ(s->unstored(), 0u);
}

TEST(FeedbackService, ARefusedEventIsCountedAndNamed) {
  config::FeedbackConfig c;
  c.set_database(test::TempDir("feedback_service_refused") + "/feedback.db");
  ServiceContext ctx;
  FakePort port;
  std::string error;
  auto s = FeedbackService::Create(c, ctx, port, &error);
  ASSERT_TRUE(s) << error;
  s->On("task", "robot_0", "ep_1", [](Collector&, double, std::string* why) {
    *why = "too many episodes";
    return false;
  });
  EXPECT_EQ(ctx.counters().Get("events_refused").load(), 1);
  EXPECT_NE(ctx.last_error().find("task of episode ep_1 (robot_0): too many episodes"), std::string::npos) << ctx.last_error();
}

TEST(FeedbackService, OnlyTheFirstMemoryStateAfterAStepIsItsMemoryAfter) {
  config::FeedbackConfig c;
  c.set_database(test::TempDir("feedback_service_memory") + "/feedback.db");
  ServiceContext ctx;
  FakePort port;
  std::string error;
  auto s = FeedbackService::Create(c, ctx, port, &error);
  ASSERT_TRUE(s) << error;
  EXPECT_FALSE(s->FirstMemoryAfter("robot_0", ""));  // no step applied yet
  EXPECT_TRUE(s->FirstMemoryAfter("robot_0", "t/0"));
  EXPECT_FALSE(s->FirstMemoryAfter("robot_0", "t/0"));  // the next frames' states
  EXPECT_TRUE(s->FirstMemoryAfter("robot_1", "t/0"));
  EXPECT_TRUE(s->FirstMemoryAfter("robot_0", "t/1"));
}

TEST(FeedbackService, ADatabaseThatCannotBeOpenedIsNamed) {
  config::FeedbackConfig c;
  c.set_database("/proc/no/such/dir/feedback.db");
  ServiceContext ctx;
  FakePort port;
  std::string error;
  EXPECT_FALSE(FeedbackService::Create(c, ctx, port, &error));
  EXPECT_NE(error.find("/proc/no/such/dir/feedback.db"), std::string::npos) << error;
}

}  // namespace
}  // namespace mnemo::feedback
