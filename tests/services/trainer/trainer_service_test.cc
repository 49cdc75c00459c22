// The trainer's state machine without DDS: a policy version per round of records, each record
// learned once, and episodes handed out to the workers it hears, the next as soon as a record
// ends the last.
#include "trainer_service.h"

#include <gtest/gtest.h>

#include "mnemo/records/episode.pb.h"

namespace mnemo::trainer {
namespace {

class FakePort : public TrainerPort {
 public:
  void PublishPolicy(const msg::PolicyUpdate& u) override { policies.push_back(u); }
  void PublishAssignment(const msg::EpisodeAssignment& a) override { assignments.push_back(a); }
  void PublishTask(const msg::Task& t) override { tasks.push_back(t); }
  void DisposeTask(const msg::Task& t) override { disposed.push_back(t.episode_id()); }
  size_t AssignmentReaders() const override { return readers; }
  size_t RecordWriters() const override { return 1; }
  uint64_t RecordWriterMatchesTotal() const override { return 1; }
  double Now() const override { return now; }
  std::vector<msg::PolicyUpdate> policies;
  std::vector<msg::EpisodeAssignment> assignments;
  std::vector<msg::Task> tasks;
  std::vector<std::string> disposed;
  size_t readers = 1;
  double now = 1000;
};

msg::EpisodeRecord Record(const std::string& episode, bool success = true) {
  records::EpisodeRecord r;
  r.set_episode_id(episode);
  r.set_robot_id("robot_0");
  r.set_complete(true);
  r.mutable_outcome()->set_success(success);
  const std::string bytes = r.SerializeAsString();
  msg::EpisodeRecord m;
  m.episode_id(episode);
  m.record(std::vector<uint8_t>(bytes.begin(), bytes.end()));
  return m;
}

msg::Health Worker(const std::string& robot) {
  msg::Health h;
  h.service("camera_source");
  h.instance("camera_source@host:1");
  h.state(msg::SERVICE_RUNNING);
  h.robot_id(robot);
  return h;
}

std::unique_ptr<TrainerService> Make(const config::TrainerConfig& c, ServiceContext& ctx, FakePort& port) {
  std::string error;
  auto s = TrainerService::Create(c, ctx, port, &error);
  EXPECT_TRUE(s) << error;
  return s;
}

TEST(TrainerService, EveryRoundOfRecordsIsTheNextPolicyVersionAndARecordCountsOnce) {
  config::TrainerConfig c;
  c.set_round_episodes(2);
  ServiceContext ctx;
  FakePort port;
  auto s = Make(c, ctx, port);
  ASSERT_TRUE(s);
  EXPECT_FALSE(s->hands_out());
  s->OnRecord(Record("ep_1"));
  EXPECT_TRUE(port.policies.empty());
  s->OnRecord(Record("ep_1"));  // again (a collector's replay): not learned twice
  EXPECT_EQ(ctx.counters().Get("duplicate_records").load(), 1);
  EXPECT_TRUE(port.policies.empty());
  s->OnRecord(Record("ep_2"));
  ASSERT_EQ(port.policies.size(), 1u);
  EXPECT_EQ(port.policies[0].version(), 1u);
  EXPECT_EQ(port.policies[0].format(), "mnemo.records.LikelihoodModel");
  msg::EpisodeRecord bad = Record("ep_3");
  bad.record({1, 2, 3});
  s->OnRecord(bad);
  EXPECT_EQ(ctx.counters().Get("records_rejected").load(), 1);
  EXPECT_EQ(ctx.counters().Get("records").load(), 2);
}

TEST(TrainerService, AWorkerHeardGetsAnEpisodeAndItsNextOneWhenItsRecordComes) {
  config::TrainerConfig c;
  c.mutable_episodes()->set_first_seed(0);
  c.mutable_episodes()->set_last_seed(9);
  c.mutable_episodes()->set_run_id("run");
  c.mutable_episodes()->set_wait_for_readers(1);
  ServiceContext ctx;
  FakePort port;
  port.readers = 0;
  auto s = Make(c, ctx, port);
  ASSERT_TRUE(s);
  ASSERT_TRUE(s->hands_out());
  s->OnHealth(Worker("robot_0"));
  s->Tick();
  EXPECT_TRUE(port.assignments.empty());  // wait_for_readers: no worker can hear it yet
  port.readers = 1;
  s->Tick();
  ASSERT_EQ(port.assignments.size(), 1u);
  ASSERT_EQ(port.tasks.size(), 1u);
  const std::string episode = port.assignments[0].episode_id();
  EXPECT_EQ(port.assignments[0].robot_id(), "robot_0");
  EXPECT_EQ(port.tasks[0].episode_id(), episode);
  EXPECT_EQ(port.tasks[0].task_id(), episode);
  EXPECT_FALSE(port.tasks[0].goals().empty());
  // Its static map says it started; its record ends it: the task is disposed, the next goes out.
  msg::StaticMap m;
  m.robot_id("robot_0");
  m.episode_id(episode);
  s->OnStaticMap(m);
  s->OnRecord(Record(episode));
  ASSERT_EQ(port.disposed.size(), 1u);
  EXPECT_EQ(port.disposed[0], episode);
  ASSERT_EQ(port.assignments.size(), 2u);
  EXPECT_NE(port.assignments[1].episode_id(), episode);
  // Another service's health is no worker.
  msg::Health memory = Worker("robot_1");
  memory.service("memory");
  s->OnHealth(memory);
  s->Tick();
  EXPECT_EQ(port.assignments.size(), 2u);
}

}  // namespace
}  // namespace mnemo::trainer
