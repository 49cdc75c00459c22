// The real camera_source process on the test's own domain: static map and frames arrive, a
// Navigate step is executed and judged, bad actions get a failure result, bad configs and a
// malformed replay folder exit with status 2.
#include <unistd.h>

#include <condition_variable>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "dds/endpoint.h"
#include "dds/health_publisher.h"
#include "dds/plain_frame.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/plain_framePubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "frame_codec.h"
#include "core/inbox.h"
#include "dds_test_support.h"
#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

template <class T>
using Inbox = mnemo::Inbox<T>;

msg::Action MakeAction(const std::string& id, msg::Skill skill, std::vector<std::string> args) {
  msg::Action a;
  a.robot_id("robot_t");
  a.action_id(id);
  msg::SkillCall c;
  c.skill(skill);
  c.args(args);
  a.calls().push_back(c);
  return a;
}

TEST(CameraSourceSystem, PublishesTheWorldAndExecutesASteps) {
  const std::string domain = std::to_string(test::TestDomain());
  auto proc = test::StartReady({"camera_source", "--config", test::SourcePath("deploy/config/camera_source.pbtxt"),
                                "--domain", domain, "--set", "robot_id=robot_t", "--set", "sim.home_seed=4"});
  ASSERT_TRUE(proc);

  auto p = test::TestParticipant();
  ASSERT_TRUE(p);
  std::string error;
  Inbox<msg::StaticMap> maps;
  Inbox<msg::Frame> frames;
  Inbox<msg::ActionResult> results;
  Inbox<msg::StepFeedback> feedback;
  Inbox<msg::Health> health;
  auto r1 = dds::Reader<msg::StaticMapPubSubType>::Create(*p, dds::topics::kStaticMap, [&](const auto& m) { maps.Push(m); }, &error);
  auto r2 = dds::Reader<msg::FramePubSubType>::Create(*p, dds::topics::kFrames, [&](const auto& f) {
    msg::Frame light = f;  // keep metadata only
    light.color().clear();
    light.depth().clear();
    light.mask().clear();
    frames.Push(light);
  }, &error);
  auto r3 = dds::Reader<msg::ActionResultPubSubType>::Create(*p, dds::topics::kActionResults, [&](const auto& r) { results.Push(r); }, &error);
  auto r4 = dds::Reader<msg::StepFeedbackPubSubType>::Create(*p, dds::topics::kStepFeedback, [&](const auto& f) { feedback.Push(f); }, &error);
  auto r5 = dds::Reader<msg::HealthPubSubType>::Create(*p, dds::topics::kHealth, [&](const auto& h) { health.Push(h); }, &error);
  auto actions = dds::Writer<msg::ActionPubSubType>::Create(*p, dds::topics::kActions, &error);
  ASSERT_TRUE(r1 && r2 && r3 && r4 && r5 && actions) << error;

  // The static map is state: it arrives though it was published before we joined.
  const auto map = maps.WaitFor([](const msg::StaticMap& m) { return m.robot_id() == "robot_t"; });
  ASSERT_TRUE(map);
  EXPECT_EQ(map->home_seed(), 4u);
  ASSERT_FALSE(map->furniture().empty());
  EXPECT_EQ(map->grid().cells().size(), size_t(map->grid().width()) * map->grid().height());
  const std::string target = map->furniture().back().id();

  ASSERT_TRUE(actions->WaitForMatched(1, 20s));
  auto nav = MakeAction("a1", msg::SKILL_NAVIGATE, {target});
  msg::GoalPredicate at;
  at.predicate("at");
  at.target(target);
  nav.target_state().push_back(at);
  ASSERT_TRUE(actions->Write(nav));
  const auto res = results.WaitFor([](const msg::ActionResult& r) { return r.action_id() == "a1"; });
  ASSERT_TRUE(res);
  EXPECT_TRUE(res->success()) << res->failure_reason();
  EXPECT_GT(res->travel_m(), 0.0);
  const auto fb = feedback.WaitFor([](const msg::StepFeedback& f) { return f.action_id() == "a1"; });
  ASSERT_TRUE(fb);
  EXPECT_TRUE(fb->target_reached()) << fb->reason();
  const auto frame = frames.WaitFor([](const msg::Frame& f) { return f.seq() > 1; });
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->intrinsics().width(), 320u);
  EXPECT_EQ(frame->robot_id().to_string(), "robot_t");

  // Unknown entity: a failed step with the reason, not a crash.
  ASSERT_TRUE(actions->Write(MakeAction("a2", msg::SKILL_PICK, {"unicorn_1"})));
  const auto bad = results.WaitFor([](const msg::ActionResult& r) { return r.action_id() == "a2"; });
  ASSERT_TRUE(bad);
  EXPECT_FALSE(bad->success());
  EXPECT_NE(bad->failure_reason().find("unicorn_1"), std::string::npos);
  // Malformed: no calls. Rejected, counted, answered.
  msg::Action empty;
  empty.robot_id("robot_t");
  empty.action_id("a3");
  ASSERT_TRUE(actions->Write(empty));
  const auto rej = results.WaitFor([](const msg::ActionResult& r) { return r.action_id() == "a3"; });
  ASSERT_TRUE(rej);
  EXPECT_NE(rej->failure_reason().find("malformed"), std::string::npos);
  // Another robot's action is not ours to execute.
  auto other = MakeAction("a4", msg::SKILL_WAIT, {});
  other.robot_id("robot_other");
  ASSERT_TRUE(actions->Write(other));
  const auto counted = health.WaitFor([](const msg::Health& h) {
    for (const auto& c : h.counters()) {
      if (c.name() == "inputs_rejected" && c.value() >= 1) return true;
    }
    return false;
  });
  EXPECT_TRUE(counted);
  EXPECT_FALSE(results.WaitFor([](const msg::ActionResult& r) { return r.action_id() == "a4"; }, 500ms));
  EXPECT_EQ(proc->Stop(), 0);  // clean exit on SIGTERM
}

TEST(CameraSourceSystem, BadConfigAndMalformedReplayExitWithStatus2) {
  auto run = [](std::vector<std::string> args) {
    args.insert(args.begin(), test::BinaryPath("camera_source"));
    Subprocess::Options o;
    o.argv = args;
    std::string error;
    auto p = Subprocess::Start(o, &error);
    EXPECT_TRUE(p) << error;
    const int rc = p->Wait(30s).value_or(-1);
    std::string out;
    for (const auto& l : p->Lines()) out += l + "\n";
    return std::make_pair(rc, out);
  };
  auto [rc1, out1] = run({"--set", "sim.width=4000"});
  EXPECT_EQ(rc1, 2);
  EXPECT_NE(out1.find("sim.width"), std::string::npos) << out1;
  const std::string dir = test::TempDir("bad-replay");
  std::ofstream(dir + "/rgb.txt") << "1.0 a.png\nbroken\n";
  std::ofstream(dir + "/depth.txt") << "1.0 a.png\n";
  std::ofstream(dir + "/groundtruth.txt") << "1.0 0 0 0 0 0 0 1\n";
  auto [rc2, out2] = run({"--domain", std::to_string(test::TestDomain()), "--set", "backend=REPLAY", "--set",
                          "replay.path=" + dir});
  EXPECT_EQ(rc2, 2);
  EXPECT_NE(out2.find("rgb.txt:2"), std::string::npos) << out2;
}

double CpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  std::getline(in, line);
  std::istringstream rest(line.substr(line.rfind(')') + 2));
  std::string field;
  double ticks = 0;
  for (int k = 3; k <= 15 && rest >> field; ++k) {
    if (k == 14 || k == 15) ticks += std::stod(field);  // utime, stime
  }
  return ticks / sysconf(_SC_CLK_TCK);
}

// A looping replay whose images cannot be read neither burns a core nor floods the log: each bad
// frame takes its slot of the frame clock, rejections are logged at most once a second, and a
// pass with nothing readable backs off. Measured over a fixed window: a rate, not an event.
TEST(CameraSourceSystem, AnUnreadableLoopingReplayBacksOff) {
  const std::string dir = test::TempDir("unreadable-replay");
  std::ofstream(dir + "/rgb.txt") << "1.0 rgb/a.png\n1.1 rgb/b.png\n";
  std::ofstream(dir + "/depth.txt") << "1.0 depth/a.png\n1.1 depth/b.png\n";
  std::ofstream(dir + "/groundtruth.txt") << "1.0 0 0 0 0 0 0 1\n1.1 0 0 0 0 0 0 1\n";
  auto proc = test::StartReady({"camera_source", "--domain", std::to_string(test::TestDomain()), "--set", "backend=REPLAY",
                                "--set", "replay.path=" + dir, "--set", "replay.loop=true", "--set", "replay.rate_hz=1000"});
  ASSERT_TRUE(proc);
  const double cpu0 = CpuSeconds(proc->pid());
  std::this_thread::sleep_for(3s);
  const double cpu = CpuSeconds(proc->pid()) - cpu0;
  size_t lines = proc->Lines().size();
  EXPECT_LT(cpu, 1.0) << "a core was burnt";
  EXPECT_LT(lines, 30u) << "the log was flooded";
  EXPECT_EQ(proc->Stop(), 0);
}

// A memory that matches the camera's frames only after some went out (a memory restarted
// mid-step: its frames reader is new, and raw frames are volatile) gets them written again while
// the camera waits for it, instead of a wait of sim.memory_ack_timeout_s for frames it never had.
// Seen in Kill.AMemoryKilledMidRun... once the simulator got fast enough to send frames during
// the memory's restart.
TEST(CameraSourceSystem, FramesANewlyMatchedMemoryMissedGoOutAgain) {
  auto proc = test::StartReady({"camera_source", "--domain", std::to_string(test::TestDomain()), "--set", "robot_id=robot_t",
                                "--set", "sim.home_seed=4", "--set", "sim.memory_ack_timeout_s=30", "--set",
                                "service.health_period_s=0.2"});
  ASSERT_TRUE(proc);
  auto p = test::TestParticipant();
  ASSERT_TRUE(p);
  std::string error;
  Inbox<msg::StaticMap> maps;
  Inbox<msg::Health> health;
  auto map_reader = dds::Reader<msg::StaticMapPubSubType>::Create(*p, dds::topics::kStaticMap, [&](const auto& m) { maps.Push(m); }, &error);
  auto health_reader = dds::Reader<msg::HealthPubSubType>::Create(*p, dds::topics::kHealth, [&](const auto& h) { health.Push(h); }, &error);
  auto acks = dds::Writer<msg::MemoryStatePubSubType>::Create(*p, dds::topics::kMemoryState, &error);
  auto actions = dds::Writer<msg::ActionPubSubType>::Create(*p, dds::topics::kActions, &error);
  ASSERT_TRUE(map_reader && health_reader && acks && actions) << error;
  const auto map = maps.WaitFor([](const msg::StaticMap& m) { return m.robot_id() == "robot_t"; });
  ASSERT_TRUE(map);
  ASSERT_TRUE(acks->WaitForMatched(1, 20s) && actions->WaitForMatched(1, 20s));
  // The memory has the map, and no frames reader yet: the first frames of a step go out to nobody.
  msg::MemoryState ack;
  ack.robot_id("robot_t");
  ack.episode_id(map->episode_id());
  ASSERT_TRUE(acks->Write(ack));
  ASSERT_TRUE(acks->WaitForAcknowledgments(10s));
  ASSERT_TRUE(actions->Write(MakeAction("e1", msg::SKILL_EXPLORE, {map->furniture().front().room_id()})));
  ASSERT_TRUE(health.WaitFor([](const msg::Health& h) {
    return h.service() == "camera_source" && dds::CounterIn(h, "frames_without_reader") >= 2;
  }, 20s)) << "the camera sent no frames before a reader matched";
  // Now the memory's frames reader matches: it must get those frames while the camera waits.
  Inbox<uint64_t> seqs;
  auto frames = dds::Reader<msg::FramePubSubType>::Create(*p, dds::topics::kFrames, [&](const msg::Frame& f) { seqs.Push(f.seq()); }, &error);
  ASSERT_TRUE(frames) << error;
  const auto first = seqs.WaitFor([](uint64_t) { return true; }, 10s);
  ASSERT_TRUE(first) << "the frames sent before the reader matched never came";
  const auto again = health.WaitFor([](const msg::Health& h) {
    return h.service() == "camera_source" && dds::CounterIn(h, "frames_sent_again") >= 1;
  }, 10s);
  EXPECT_TRUE(again);
  // Consumed: the camera goes on with the step.
  ack.frame_seq(*first + 8);
  ASSERT_TRUE(acks->Write(ack));
  EXPECT_TRUE(seqs.WaitFor([&](uint64_t s) { return s > *first + 2; }, 10s)) << "the camera did not go on";
  EXPECT_EQ(proc->Stop(), 0);
}

}  // namespace
}  // namespace mnemo

namespace mnemo {
namespace {

// A process that reads both raw topics (as the memory does) is sent each frame once, lent; a
// process that reads only the copied topic (the detector, a DDS tool) still gets every frame
// copied, and the two carry the same frame.
TEST(CameraSourceSystem, LendsFramesToLocalReadersOfBothTopicsAndCopiesThemForTheRest) {
  auto proc = test::StartReady(
      {"camera_source", "--domain", std::to_string(test::TestDomain()), "--set", "robot_id=robot_t", "--set", "publish_lent=true"});
  ASSERT_TRUE(proc);
  auto both = test::TestParticipant("mnemo/test-both");
  auto copying = test::TestParticipant("mnemo/test-copying");
  ASSERT_TRUE(both && copying);
  std::string error;
  Inbox<msg::Frame> lent, copied_to_both, copied;
  auto lent_reader = dds::LoanReader<msg::PlainFramePubSubType, msg::Frame>::Create(
      *both, dds::topics::kLentFrames,
      [](const msg::PlainFrame& p, const dds::SampleMeta&) -> std::optional<msg::Frame> {
        msg::Frame f;
        std::string why;
        if (!dds::FrameOfPlain(p, true, &f, &why)) return std::nullopt;
        return f;
      },
      [&](msg::Frame&& f) { lent.Push(f); }, &error);
  ASSERT_TRUE(lent_reader) << error;
  auto both_copied = dds::Reader<msg::FramePubSubType>::Create(*both, dds::topics::kFrames, [&](const msg::Frame& f) { copied_to_both.Push(f); }, &error);
  auto actions = dds::Writer<msg::ActionPubSubType>::Create(*both, dds::topics::kActions, &error);
  ASSERT_TRUE(both_copied && actions) << error;
  ASSERT_TRUE(lent_reader->WaitForMatched(1, 20s) && both_copied->WaitForMatched(1, 20s) && actions->WaitForMatched(1, 20s));

  ASSERT_TRUE(actions->Write(MakeAction("l1", msg::SKILL_EXPLORE, {"living_room_1"})));
  ASSERT_TRUE(lent.WaitForCount(5, 30s)) << "no lent frames";
  // From the first lent frame on, the camera knew this process reads the lent topic: nothing
  // after it came copied (before it, the copied reader may have matched first).
  const uint64_t first_lent = lent.Items().front().seq();
  for (const auto& f : copied_to_both.Items()) EXPECT_LT(f.seq(), first_lent) << "frame " << f.seq() << " came both ways";

  // A copying-only reader joins: it is sent every frame copied from then on.
  auto copying_reader = dds::Reader<msg::FramePubSubType>::Create(*copying, dds::topics::kFrames, [&](const msg::Frame& f) { copied.Push(f); }, &error);
  ASSERT_TRUE(copying_reader) << error;
  ASSERT_TRUE(copying_reader->WaitForMatched(1, 20s));
  ASSERT_TRUE(actions->Write(MakeAction("l2", msg::SKILL_EXPLORE, {"living_room_1"})));
  ASSERT_TRUE(copied.WaitForCount(5, 30s)) << "a reader of the copied topic only got no frames";
  const uint64_t newest = copied.Items().back().seq();
  ASSERT_TRUE(lent.WaitFor([&](const msg::Frame& f) { return f.seq() >= newest; }, 10s)) << "lending stopped";
  int compared = 0;
  for (const auto& c : copied.Items()) {
    for (const auto& l : lent.Items()) {
      if (l.seq() != c.seq()) continue;
      EXPECT_TRUE(l == c) << "the lent and the copied frame " << c.seq() << " differ";
      EXPECT_FALSE(c.depth().empty());
      ++compared;
    }
  }
  EXPECT_GE(compared, 3);
  EXPECT_EQ(proc->Stop(), 0);
}

// Off-board route: JPEG colour and 16-bit PNG depth on frames_compressed, decodable.
TEST(CameraSourceSystem, PublishesCompressedFramesForOffBoardReaders) {
  auto proc = test::StartReady({"camera_source", "--domain", std::to_string(test::TestDomain()), "--set",
                                "publish_compressed=true", "--set", "publish_raw=false", "--set", "sim.depth_noise=false"});
  ASSERT_TRUE(proc);
  auto p = test::TestParticipant();
  ASSERT_TRUE(p);
  std::string error;
  Inbox<msg::CompressedFrame> frames;
  auto reader = dds::Reader<msg::CompressedFramePubSubType>::Create(
      *p, dds::topics::kCompressedFrames, [&](const auto& f) { frames.Push(f); }, &error);
  auto actions = dds::Writer<msg::ActionPubSubType>::Create(*p, dds::topics::kActions, &error);
  ASSERT_TRUE(reader && actions) << error;
  ASSERT_TRUE(actions->WaitForMatched(1, 20s));
  ASSERT_TRUE(reader->WaitForMatched(1, 20s));
  auto a = MakeAction("c1", msg::SKILL_EXPLORE, {"living_room_1"});
  a.robot_id("robot_0");
  ASSERT_TRUE(actions->Write(a));
  const auto f = frames.WaitFor([](const msg::CompressedFrame& c) { return !c.color().empty(); });
  ASSERT_TRUE(f);
  EXPECT_EQ(f->color_format(), "jpeg");
  EXPECT_EQ(f->depth_format(), "png16");
  int w = 0, h = 0;
  std::vector<uint8_t> rgb;
  std::vector<uint16_t> depth;
  ASSERT_TRUE(camera_source::DecodeJpeg(f->color(), &w, &h, &rgb, &error)) << error;
  EXPECT_EQ(w, 320);
  EXPECT_EQ(h, 240);
  ASSERT_TRUE(camera_source::DecodePng16(f->depth(), &w, &h, &depth, &error)) << error;
  EXPECT_EQ(depth.size(), 320u * 240u);
  int valid = 0;
  for (auto d : depth) valid += d > 0;
  EXPECT_GT(valid, 1000);
  EXPECT_LT(f->color().size() + f->depth().size(), 320u * 240u * 5u);  // smaller than raw
}

}  // namespace
}  // namespace mnemo
