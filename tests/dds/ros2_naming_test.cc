// ROS 2 naming (dds::ParticipantOptions::ros2): what a ROS 2 node sees of mnemo's endpoints on the
// wire, read back by a plain observer's discovery, and that nothing keyed is lost without keys.
#include <condition_variable>
#include <map>
#include <mutex>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <gtest/gtest.h>

#include "core/inbox.h"
#include "dds/endpoint.h"
#include "dds/raw_type.h"
#include "dds_test_support.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "ros2/names.h"
#include "test_support.h"

namespace mnemo::dds {
namespace {

using namespace std::chrono_literals;
using eprosima::fastrtps::rtps::WriterDiscoveryInfo;
using eprosima::fastrtps::rtps::ReaderDiscoveryInfo;

// What discovery says of each remote endpoint: topic -> (type, USER_DATA, keyed).
struct SeenEndpoint {
  std::string type, user_data;
  bool keyed = false;
};
class Observer : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*, WriterDiscoveryInfo&& info) override {
    if (info.status != WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    const auto& d = info.info;
    Add("writer " + d.topicName().to_string(), d.typeName().to_string(), d.m_qos.m_userData.data_vec(),
        d.topicKind() == eprosima::fastrtps::rtps::WITH_KEY);
  }
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*, ReaderDiscoveryInfo&& info) override {
    if (info.status != ReaderDiscoveryInfo::DISCOVERED_READER) return;
    const auto& d = info.info;
    Add("reader " + d.topicName().to_string(), d.typeName().to_string(), d.m_qos.m_userData.data_vec(),
        d.topicKind() == eprosima::fastrtps::rtps::WITH_KEY);
  }
  bool WaitFor(const std::string& key, SeenEndpoint* out) {
    std::unique_lock<std::mutex> lock(m_);
    if (!cv_.wait_for(lock, 10s, [&] { return seen_.count(key) > 0; })) return false;
    *out = seen_[key];
    return true;
  }

 private:
  void Add(const std::string& key, const std::string& type, const std::vector<uint8_t>& ud, bool keyed) {
    {
      std::lock_guard<std::mutex> lock(m_);
      seen_[key] = {type, std::string(ud.begin(), ud.end()), keyed};
    }
    cv_.notify_all();
  }
  std::mutex m_;
  std::condition_variable cv_;
  std::map<std::string, SeenEndpoint> seen_;
};

std::unique_ptr<Participant> ObserverParticipant(Observer* o) {
  ParticipantOptions po;
  po.domain_id = test::TestDomain();
  po.name = "observer";
  po.listener = o;
  po.ros2_from_env = false;
  std::string error;
  auto p = Participant::Create(po, &error);
  EXPECT_TRUE(p) << error;
  return p;
}

TEST(Ros2Naming, EndpointsAreRos2TopicsWithTypeHashesAndNoKeys) {
  Observer seen;
  auto observer = ObserverParticipant(&seen);
  auto p = test::TestParticipant("ros2", /*ros2=*/true);
  ASSERT_TRUE(observer && p);
  std::string error;
  auto health = Writer<msg::HealthPubSubType>::Create(*p, topics::kHealth, &error);
  auto tasks = Reader<msg::TaskPubSubType>::Create(*p, topics::kTasks, [](const msg::Task&) {}, &error);
  auto frames = Writer<msg::FramePubSubType>::Create(*p, topics::kFrames, &error);
  ASSERT_TRUE(health && tasks && frames) << error;

  SeenEndpoint e;
  ASSERT_TRUE(seen.WaitFor("writer rt/mnemo/health", &e));
  EXPECT_EQ(e.type, "mnemo_msgs::msg::dds_::Health_");
  EXPECT_FALSE(e.keyed);  // a ROS 2 reader is unkeyed, and DDS matches no keyed writer with it
  const std::string hash = ros2::TypeHashOf("mnemo_msgs::msg::dds_::Health_");
  ASSERT_EQ(hash.size(), 7u + 64u);
  EXPECT_EQ(e.user_data, "typehash=" + hash + ";");
  ASSERT_TRUE(seen.WaitFor("reader rt/mnemo/planner/tasks", &e));
  EXPECT_EQ(e.type, "mnemo_msgs::msg::dds_::Task_");
  EXPECT_FALSE(e.keyed);
  EXPECT_EQ(e.user_data, "typehash=" + ros2::TypeHashOf("mnemo::msg::Task") + ";");
  // Raw frames keep their name and bounded type (data-sharing), and still say their type's hash.
  ASSERT_TRUE(seen.WaitFor("writer mnemo/camera/frames", &e));
  EXPECT_EQ(e.type, "mnemo::msg::Frame");
  EXPECT_EQ(e.user_data, "typehash=" + ros2::TypeHashOf("mnemo_msgs::msg::dds_::Frame_") + ";");
  // The types a ROS 2 participant announces are ROS 2's definitions.
  ASSERT_TRUE(seen.WaitFor("writer rt/mnemo/types", &e));
  EXPECT_EQ(e.type, "mnemo_msgs::msg::dds_::TypeDescription_");
}

TEST(Ros2Naming, EveryRobotsStateReachesALateJoinerWithoutKeys) {
  auto pub = test::TestParticipant("pub", true);
  ASSERT_TRUE(pub);
  std::string error;
  auto writer = Writer<msg::RobotStatePubSubType>::Create(*pub, topics::kRobotState, &error);
  ASSERT_TRUE(writer) << error;
  // Robot r0 writes first and then stays quiet while the others write a lot: with keys a late
  // joiner gets the newest per robot; unkeyed it gets the last kRos2StateDepth samples in order.
  for (int robot = 0; robot < 8; ++robot) {
    for (int i = 1; i <= (robot == 0 ? 1 : 5); ++i) {
      msg::RobotState s;
      s.robot_id("r" + std::to_string(robot));
      s.sim_steps(i);
      ASSERT_TRUE(writer->Write(s));
    }
  }
  auto sub = test::TestParticipant("late", true);
  ASSERT_TRUE(sub);
  Inbox<msg::RobotState> inbox;
  auto reader = Reader<msg::RobotStatePubSubType>::Create(
      *sub, topics::kRobotState, [&](const msg::RobotState& s) { inbox.Push(s); }, &error);
  ASSERT_TRUE(reader) << error;
  ASSERT_TRUE(inbox.WaitForCount(36));
  std::map<std::string, uint32_t> last;
  for (const auto& s : inbox.Items()) last[s.robot_id()] = s.sim_steps();  // in order: the last is the newest
  ASSERT_EQ(last.size(), 8u);
  EXPECT_EQ(last["r0"], 1u);
  for (int robot = 1; robot < 8; ++robot) EXPECT_EQ(last["r" + std::to_string(robot)], 5u);
  // Disposing needs a key: on an unkeyed topic it is a no-op, not an error.
  msg::RobotState s;
  s.robot_id("r1");
  EXPECT_TRUE(writer->Dispose(s));
}

TEST(Ros2Naming, MnemoAndRos2ParticipantsDoNotMix) {
  // A ROS 2 topic exists only in ROS 2 mode; the two namings are two graphs.
  auto plain = test::TestParticipant("plain");
  ASSERT_TRUE(plain);
  std::string error;
  EXPECT_FALSE(RawWriter::Create(*plain, topics::kRosTf, &error));
  EXPECT_NE(error.find("only in ROS 2 mode"), std::string::npos) << error;
  // DDS-Security's keystore names mnemo/* topics: refused with ROS 2 naming, before any file is read.
  ParticipantOptions o;
  o.domain_id = test::TestDomain();
  o.ros2 = true;
  o.security_keystore = "/nonexistent";
  EXPECT_FALSE(Participant::Create(o, &error));
  EXPECT_NE(error.find("DDS-Security"), std::string::npos) << error;
}

TEST(Ros2Naming, ToolsReadRos2TopicsAsBytes) {
  auto pub = test::TestParticipant("pub", true);
  auto sub = test::TestParticipant("sub", true);
  ASSERT_TRUE(pub && sub);
  std::string error;
  Inbox<std::vector<uint8_t>> inbox;
  auto reader = RawReader::Create(
      *sub, topics::kRosDiagnostics, [&](const RawSample& s, const RawMeta&) { inbox.Push(s.bytes); }, &error, true);
  auto writer = RawWriter::Create(*pub, topics::kRosDiagnostics, &error);
  ASSERT_TRUE(reader && writer) << error;
  ASSERT_TRUE(writer->WaitForMatched(1, 10s));
  // An empty DiagnosticArray: header (stamp 0, frame_id ""), no statuses.
  RawSample s;
  s.bytes = {0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  ASSERT_TRUE(writer->Write(s));
  ASSERT_TRUE(inbox.WaitForCount(1));
  EXPECT_EQ(inbox.Items()[0], s.bytes);
  // Tools take a topic by any of its names (kAll and kRos2 hold copies: compare names).
  EXPECT_EQ(topics::Find("/diagnostics")->name, topics::kRosDiagnostics.name);
  EXPECT_EQ(topics::Find("rt/mnemo/health")->name, topics::kHealth.name);
  EXPECT_EQ(topics::Find("/mnemo/health")->name, topics::kHealth.name);
  EXPECT_EQ(topics::Find("/no/such"), nullptr);
}

}  // namespace
}  // namespace mnemo::dds
