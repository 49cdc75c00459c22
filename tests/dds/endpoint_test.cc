// In-process DDS tests: two participants in one process on the test's own domain, waiting on
// matching and delivery events, never sleeping.
#include "dds/endpoint.h"

#include <algorithm>
#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>

#include <gtest/gtest.h>

#include "dds/convert.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/plain_framePubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "core/inbox.h"
#include "dds_test_support.h"
#include "test_support.h"

namespace mnemo::dds {
namespace {

using namespace std::chrono_literals;

std::unique_ptr<Participant> MakeParticipant(const std::string& name) { return test::TestParticipant(name); }

template <class T>
using Inbox = mnemo::Inbox<T>;

TEST(Endpoints, EventTopicDeliversEverySampleInOrder) {
  auto pub = MakeParticipant("pub");
  auto sub = MakeParticipant("sub");
  std::string error;
  Inbox<msg::Action> inbox;
  auto reader = Reader<msg::ActionPubSubType>::Create(
      *sub, topics::kActions, [&](const msg::Action& a) { inbox.Push(a); }, &error);
  ASSERT_TRUE(reader) << error;
  auto writer = Writer<msg::ActionPubSubType>::Create(*pub, topics::kActions, &error);
  ASSERT_TRUE(writer) << error;
  ASSERT_TRUE(writer->WaitForMatched(1, 10s));
  ASSERT_TRUE(reader->WaitForMatched(1, 10s));

  constexpr int kCount = 500;
  for (int i = 0; i < kCount; ++i) {
    msg::Action a;
    a.robot_id("r1");
    a.action_id("a" + std::to_string(i));
    a.step_index(i);
    a.program("navigate(\"counter_3\")");
    ASSERT_TRUE(writer->Write(a));
  }
  ASSERT_TRUE(inbox.WaitForCount(kCount));
  const auto items = inbox.Items();
  for (int i = 0; i < kCount; ++i) EXPECT_EQ(items[i].step_index(), static_cast<uint32_t>(i));
  EXPECT_EQ(reader->lost(), 0);
}

TEST(Endpoints, StateTopicGivesLateJoinerTheLastValuePerKey) {
  auto pub = MakeParticipant("pub");
  std::string error;
  auto writer = Writer<msg::RobotStatePubSubType>::Create(*pub, topics::kRobotState, &error);
  ASSERT_TRUE(writer) << error;
  for (int i = 1; i <= 3; ++i) {
    msg::RobotState s;
    s.robot_id("alpha");
    s.sim_steps(i);
    ASSERT_TRUE(writer->Write(s));
  }
  msg::RobotState b;
  b.robot_id("beta");
  b.sim_steps(42);
  ASSERT_TRUE(writer->Write(b));

  auto sub = MakeParticipant("late");
  Inbox<msg::RobotState> inbox;
  auto reader = Reader<msg::RobotStatePubSubType>::Create(
      *sub, topics::kRobotState, [&](const msg::RobotState& s) { inbox.Push(s); }, &error);
  ASSERT_TRUE(reader) << error;
  ASSERT_TRUE(inbox.WaitForCount(2));
  std::map<std::string, uint32_t> last;
  for (const auto& s : inbox.Items()) last[s.robot_id()] = s.sim_steps();
  EXPECT_EQ(last["alpha"], 3u);
  EXPECT_EQ(last["beta"], 42u);
  EXPECT_EQ(inbox.Items().size(), 2u);  // keep last 1 per key: the older alpha values are gone
}

TEST(Endpoints, FullSizeFrameArrivesIntact) {
  auto pub = MakeParticipant("camera");
  auto sub = MakeParticipant("memory");
  std::string error;
  Inbox<msg::Frame> inbox;
  auto reader = Reader<msg::FramePubSubType>::Create(
      *sub, topics::kFrames, [&](const msg::Frame& f) { inbox.Push(f); }, &error);
  ASSERT_TRUE(reader) << error;
  auto writer = Writer<msg::FramePubSubType>::Create(*pub, topics::kFrames, &error);
  ASSERT_TRUE(writer) << error;
  ASSERT_TRUE(writer->WaitForMatched(1, 10s));
  ASSERT_TRUE(reader->WaitForMatched(1, 10s));  // volatile: a sample written before the reader matched is not sent

  msg::Frame f;
  f.robot_id("r1");
  f.seq(7);
  f.color().resize(640 * 480 * 3);
  f.depth().resize(640 * 480 * 2);
  for (size_t i = 0; i < f.color().size(); ++i) f.color()[i] = static_cast<uint8_t>(i % 251);
  for (size_t i = 0; i < f.depth().size(); ++i) f.depth()[i] = static_cast<uint8_t>(i % 241);
  msg::Detection d;
  d.label("mug");
  d.mask_value(1);
  f.detections().push_back(d);
  f.world_T_camera(ToMsg(Eigen::Isometry3d(Eigen::Translation3d(1.0, 2.0, 1.2))));
  ASSERT_TRUE(writer->Write(f));
  ASSERT_TRUE(inbox.WaitForCount(1));
  const auto got = inbox.Items()[0];
  EXPECT_EQ(got.seq(), 7u);
  EXPECT_EQ(got.color(), f.color());
  EXPECT_EQ(got.depth(), f.depth());
  ASSERT_EQ(got.detections().size(), 1u);
  EXPECT_EQ(got.detections()[0].label().to_string(), "mug");
  EXPECT_NEAR(FromMsg(got.world_T_camera()).translation().y(), 2.0, 1e-12);
}

// A plain frame lent by the writer and taken by loan: what the reader decodes is the camera's
// frame, field for field; a type that is not plain cannot be lent, and says so. (In one process
// Fast DDS delivers intra-process, not by data-sharing: the slow reader of another process is
// TransportBench.ALoanReaderSlowerThanThePoolDropsTheFrameOverwrittenUnderIt.)
TEST(Endpoints, LentFrameIsReadInPlaceByALoanReader) {
  auto pub = MakeParticipant("camera");
  auto sub = MakeParticipant("memory");
  constexpr TopicSpec kLent{"mnemo/test/frames_plain", "mnemo::msg::PlainFrame", QosClass::kLoanedFrames};
  struct Got {
    uint64_t seq;
    uint32_t color_bytes;
    bool pixels_ok;
    std::string robot;
  };
  std::string error;
  Inbox<Got> inbox;
  auto reader = LoanReader<msg::PlainFramePubSubType, Got>::Create(
      *sub, kLent,
      [](const msg::PlainFrame& f, const SampleMeta&) -> std::optional<Got> {
        bool ok = true;
        const size_t n = std::min<size_t>(f.color_bytes(), f.color().size());  // bounded before use
        for (size_t i = 0; i < n; i += 4099) ok = ok && f.color()[i] == static_cast<uint8_t>(i + f.seq());
        return Got{f.seq(), f.color_bytes(), ok, std::string(f.robot_id().data())};
      },
      [&](Got&& g) { inbox.Push(std::move(g)); }, &error);
  ASSERT_TRUE(reader) << error;
  auto writer = Writer<msg::PlainFramePubSubType>::Create(*pub, kLent, &error);
  ASSERT_TRUE(writer) << error;
  ASSERT_TRUE(writer->WaitForMatched(1, 10s));
  ASSERT_TRUE(reader->WaitForMatched(1, 10s));
  for (uint64_t k = 0; k < 3; ++k) {
    auto loan = writer->Borrow(&error);
    ASSERT_TRUE(loan) << error;
    loan->seq(k);
    loan->robot_id().fill(0);
    std::memcpy(loan->robot_id().data(), "r1", 2);
    loan->color_bytes(640 * 480 * 3);
    for (size_t i = 0; i < loan->color_bytes(); ++i) loan->color()[i] = static_cast<uint8_t>(i + k);
    ASSERT_TRUE(writer->Publish(std::move(loan)));
    ASSERT_TRUE(inbox.WaitForCount(k + 1));  // one at a time: nothing here tests a slow reader
  }
  const auto got = inbox.Items();
  for (uint64_t k = 0; k < 3; ++k) {
    EXPECT_EQ(got[k].seq, k);
    EXPECT_EQ(got[k].color_bytes, 640u * 480u * 3u);
    EXPECT_TRUE(got[k].pixels_ok) << k;
    EXPECT_EQ(got[k].robot, "r1");
  }
  EXPECT_EQ(reader->overwritten(), 0);
  EXPECT_EQ(reader->lost(), 0);
  {
    auto unused = writer->Borrow(&error);  // dropped unpublished: back to the pool, nothing sent
    ASSERT_TRUE(unused) << error;
  }
  auto copied = Writer<msg::FramePubSubType>::Create(*pub, topics::kFrames, &error);
  ASSERT_TRUE(copied) << error;
  auto refused = copied->Borrow(&error);
  EXPECT_FALSE(refused);
  EXPECT_NE(error.find("not plain"), std::string::npos) << error;
}

TEST(Participant, MissingProfileIsAStartupErrorNamingIt) {
  ParticipantOptions o;
  o.domain_id = test::TestDomain();
  o.profile = "mnemo.participant.nonexistent";
  std::string error;
  EXPECT_FALSE(Participant::Create(o, &error));
  EXPECT_NE(error.find("mnemo.participant.nonexistent"), std::string::npos) << error;

  o.profile = "mnemo.participant.local";
  o.profiles_file = "/nonexistent/profiles.xml";
  EXPECT_FALSE(Participant::Create(o, &error));
  EXPECT_NE(error.find("/nonexistent/profiles.xml"), std::string::npos) << error;
}

TEST(Participant, TopicTypeMismatchIsRefused) {
  auto p = MakeParticipant("p");
  std::string error;
  auto w = Writer<msg::TaskPubSubType>::Create(*p, topics::kActions, &error);
  EXPECT_FALSE(w);
  EXPECT_NE(error.find("mnemo::msg::Action"), std::string::npos) << error;
}

}  // namespace
}  // namespace mnemo::dds
