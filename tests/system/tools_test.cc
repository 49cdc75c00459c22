// The DDS tools of the mnemo CLI as a user runs them (real processes, the test's own domain), and
// the peers mnemo must never break: a bare Fast DDS participant without mnemo's types, the stock
// discovery server, and a recording read by the MCAP reference readers (code no one here wrote).
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <dirent.h>
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "dds/endpoint.h"
#include "dds/topics.h"
#include "dds_test_support.h"
#include "idl/cdr_json.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

std::string D() { return std::to_string(test::TestDomain()); }

std::unique_ptr<Subprocess> Mnemo(std::vector<std::string> args) {
  args.insert(args.begin(), "mnemo");
  return test::Start(std::move(args));
}

// The JSON lines a process printed (its other lines are logs).
std::vector<nlohmann::json> JsonLines(const Subprocess& p) {
  std::vector<nlohmann::json> out;
  for (const auto& l : p.Lines()) {
    if (!l.empty() && l[0] == '{') out.push_back(nlohmann::json::parse(l));
  }
  return out;
}

std::string Tail(const Subprocess& p) {
  std::string s;
  for (const auto& l : p.Lines()) s += l.substr(0, 400) + "\n";
  return s;
}

msg::Health SomeHealth() {
  msg::Health h;
  h.service("tester");
  h.instance("tester@here:1");
  h.state(msg::SERVICE_DEGRADED);
  h.version("9.9");
  h.stamp().sec(1700000123);
  h.stamp().nanosec(456);
  h.uptime_s(12.25);
  msg::Counter c;
  c.name("frames_dropped");
  c.value(-7);  // signed, on purpose
  h.counters().push_back(c);
  h.last_error("disk full");
  return h;
}

msg::TaskStatus SomeStatus() {
  msg::TaskStatus s;
  s.robot_id("robot_9");
  s.episode_id("ep-1");
  s.task_id("task-1");
  s.state(msg::TASK_FAILED);
  s.planning_cycles(17);
  s.message("could not find the mug");
  s.stamp().sec(1700000200);
  return s;
}

msg::MemoryState SomeMemory() {
  msg::MemoryState m;
  m.robot_id("robot_9");
  m.episode_id("ep-1");
  m.version(12345678901ull);
  m.frame_seq(99);
  for (int i = 0; i < 2; ++i) {
    msg::Entity e;
    e.id(static_cast<uint32_t>(10 + i));
    e.name(i ? "mug_2" : "table_1");
    e.category(i ? "mug" : "table");
    e.centroid().x(1.5 + i);
    e.centroid().y(-2.25);
    e.centroid().z(0.75);
    e.is_static(i == 0);
    e.observations(3 + i);
    if (i) {
      msg::EntityRelation r;
      r.predicate("on");
      r.target("table_1");
      e.relations().push_back(r);
    }
    m.entities().push_back(e);
  }
  return m;
}

msg::CompressedFrame SomeCompressed(uint64_t seq) {
  msg::CompressedFrame f;
  f.robot_id("robot_9");
  f.seq(seq);
  f.intrinsics().width(320);
  f.intrinsics().height(240);
  f.intrinsics().fx(262.5);
  f.color_format("jpeg");
  f.depth_format("png16");
  std::vector<uint8_t> color(3000);
  for (size_t i = 0; i < color.size(); ++i) color[i] = static_cast<uint8_t>(i * 7 + seq);
  f.color(color);
  f.depth({0x89, 'P', 'N', 'G'});
  msg::Detection d;
  d.label("Mug");
  d.score(0.75f);
  d.u_min(3);
  d.v_max(200);
  d.mask_value(2);
  f.detections().push_back(d);
  return f;
}

std::string Base64(const std::vector<uint8_t>& v) { return idl::Base64(v.data(), v.size()); }

// Publishes the four samples above on the test's domain, each writer waiting for a reader first.
class Publisher {
 public:
  explicit Publisher(int readers = 1) : participant_(test::TestParticipant("mnemo/test publisher")) {
    std::string error;
    health_ = dds::Writer<msg::HealthPubSubType>::Create(*participant_, dds::topics::kHealth, &error);
    status_ = dds::Writer<msg::TaskStatusPubSubType>::Create(*participant_, dds::topics::kTaskStatus, &error);
    memory_ = dds::Writer<msg::MemoryStatePubSubType>::Create(*participant_, dds::topics::kMemoryState, &error);
    compressed_ =
        dds::Writer<msg::CompressedFramePubSubType>::Create(*participant_, dds::topics::kCompressedFrames, &error);
    EXPECT_TRUE(health_ && status_ && memory_ && compressed_) << error;
    readers_ = static_cast<size_t>(readers);
  }
  bool WaitForReaders() {
    for (dds::WriterBase* w : {static_cast<dds::WriterBase*>(health_.get()), static_cast<dds::WriterBase*>(status_.get()),
                               static_cast<dds::WriterBase*>(memory_.get()),
                               static_cast<dds::WriterBase*>(compressed_.get())}) {
      if (!w->WaitForMatched(readers_, 30s)) return false;
    }
    return true;
  }
  void PublishAll() {
    EXPECT_TRUE(health_->Write(SomeHealth()));
    EXPECT_TRUE(status_->Write(SomeStatus()));
    EXPECT_TRUE(memory_->Write(SomeMemory()));
    // Best effort (the class of compressed frames): a few, as a camera would send them.
    for (uint64_t seq = 1; seq <= 5; ++seq) EXPECT_TRUE(compressed_->Write(SomeCompressed(seq)));
    for (dds::WriterBase* w : {static_cast<dds::WriterBase*>(health_.get()), static_cast<dds::WriterBase*>(status_.get()),
                               static_cast<dds::WriterBase*>(memory_.get())}) {
      EXPECT_TRUE(w->WaitForAcknowledgments(20s));
    }
  }
  dds::Participant& participant() { return *participant_; }

 private:
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::HealthPubSubType>> health_;
  std::unique_ptr<dds::Writer<msg::TaskStatusPubSubType>> status_;
  std::unique_ptr<dds::Writer<msg::MemoryStatePubSubType>> memory_;
  std::unique_ptr<dds::Writer<msg::CompressedFramePubSubType>> compressed_;
  size_t readers_ = 1;
};

// Values as the omgidl reader decodes them: enums as numbers, octets as base64, int64 as numbers.
void ExpectPublishedValues(const std::map<std::string, std::vector<nlohmann::json>>& by_topic) {
  ASSERT_EQ(by_topic.count("mnemo/health"), 1u);
  const auto& h = by_topic.at("mnemo/health").at(0);
  EXPECT_EQ(h["service"], "tester");
  EXPECT_EQ(h["state"], 2);  // SERVICE_DEGRADED
  EXPECT_EQ(h["stamp"]["sec"], 1700000123);
  EXPECT_EQ(h["stamp"]["nanosec"], 456);
  EXPECT_DOUBLE_EQ(h["uptime_s"].get<double>(), 12.25);
  EXPECT_EQ(h["counters"][0]["name"], "frames_dropped");
  EXPECT_EQ(h["counters"][0]["value"], -7);
  EXPECT_EQ(h["last_error"], "disk full");

  ASSERT_EQ(by_topic.count("mnemo/planner/task_status"), 1u);
  const auto& s = by_topic.at("mnemo/planner/task_status").at(0);
  EXPECT_EQ(s["robot_id"], "robot_9");
  EXPECT_EQ(s["state"], 3);  // TASK_FAILED
  EXPECT_EQ(s["planning_cycles"], 17);
  EXPECT_EQ(s["message"], "could not find the mug");

  ASSERT_EQ(by_topic.count("mnemo/memory/state"), 1u);
  const auto& m = by_topic.at("mnemo/memory/state").at(0);
  EXPECT_EQ(m["version"], 12345678901ull);
  EXPECT_EQ(m["frame_seq"], 99);
  ASSERT_EQ(m["entities"].size(), 2u);
  EXPECT_EQ(m["entities"][1]["name"], "mug_2");
  EXPECT_DOUBLE_EQ(m["entities"][1]["centroid"]["x"].get<double>(), 2.5);
  EXPECT_DOUBLE_EQ(m["entities"][1]["centroid"]["y"].get<double>(), -2.25);
  EXPECT_EQ(m["entities"][1]["relations"][0]["target"], "table_1");
  EXPECT_EQ(m["entities"][0]["is_static"], true);
  EXPECT_EQ(m["entities"][1]["observations"], 4);

  ASSERT_EQ(by_topic.count("mnemo/camera/frames_compressed"), 1u) << "no compressed frame arrived";
  for (const auto& f : by_topic.at("mnemo/camera/frames_compressed")) {
    const uint64_t seq = f["seq"].get<uint64_t>();
    const auto sent = SomeCompressed(seq);
    EXPECT_EQ(f["color"], Base64(sent.color())) << "frame " << seq;
    EXPECT_EQ(f["depth"], Base64(sent.depth()));
    EXPECT_EQ(f["color_format"], "jpeg");
    EXPECT_EQ(f["intrinsics"]["width"], 320);
    EXPECT_DOUBLE_EQ(f["intrinsics"]["fx"].get<double>(), 262.5);
    EXPECT_EQ(f["detections"][0]["label"], "Mug");
    EXPECT_FLOAT_EQ(f["detections"][0]["score"].get<float>(), 0.75f);
    EXPECT_EQ(f["detections"][0]["v_max"], 200);
  }
}

const std::vector<std::string> kRecorded = {"mnemo/health", "mnemo/planner/task_status", "mnemo/memory/state",
                                            "mnemo/camera/frames_compressed"};

// Records the four samples with `mnemo record` (`every_topic`: as a user would, no --topic);
// returns the file ("" on failure).
std::string RecordSamples(const std::string& name, bool every_topic = false) {
  const std::string file = test::TempDir(name) + "/samples.mcap";
  std::vector<std::string> args = {"record", "-o", file, "--domain", D()};
  for (const auto& t : kRecorded) {
    if (!every_topic) args.insert(args.end(), {"--topic", t});
  }
  auto rec = Mnemo(args);
  if (!rec) return "";
  {
    Publisher pub;
    // Both sides matched: the writers see the recorder's readers, and the recorder says it sees
    // the (best-effort) compressed frame writer.
    if (!rec->WaitForLine("1 writer(s) on mnemo/camera/frames_compressed", 30s) || !pub.WaitForReaders()) {
      ADD_FAILURE() << "mnemo record's readers never matched:\n" << Tail(*rec);
      return "";
    }
    pub.PublishAll();
  }
  rec->Signal(SIGINT);
  const auto rc = rec->Wait(30s);
  EXPECT_EQ(rc.value_or(-1), 0) << Tail(*rec);
  return file;
}

TEST(DdsTools, ARecordingReadsBackInTheMcapReferenceReaders) {
  const std::string file = RecordSamples("record-ref");
  ASSERT_FALSE(file.empty());
  Subprocess::Options o;
  o.argv = {"/usr/bin/env", "node", test::SourcePath("tools/mcap-reader/read.mjs"), file};
  std::string error;
  auto node = Subprocess::Start(o, &error);
  ASSERT_TRUE(node) << error;
  ASSERT_EQ(node->Wait(60s).value_or(-1), 0) << "the reference reader refused the recording:\n" << Tail(*node);
  std::map<std::string, std::vector<nlohmann::json>> by_topic;
  for (const auto& line : JsonLines(*node)) {
    EXPECT_EQ(line["schema"], std::string(dds::topics::Find(line["topic"].get<std::string>())->type));
    // The writer's source timestamp, ns (a string: past 2^53, JSON numbers lose digits).
    EXPECT_GT(std::stod(line["publish_time"].get<std::string>()), 1.6e18);
    by_topic[line["topic"]].push_back(line["data"]);
  }
  ExpectPublishedValues(by_topic);
}

TEST(DdsTools, PlayRepublishesARecordingThatEchoDecodes) {
  const std::string file = RecordSamples("record-play");
  ASSERT_FALSE(file.empty());
  // echo is the reader here: it prints what play publishes, decoded by mnemo's IDL.
  auto echo = Mnemo({"echo", "mnemo/memory/state", "--domain", D(), "--count", "1", "--enum-numbers", "--seconds", "60"});
  auto play = Mnemo({"play", file, "--domain", D(), "--wait-readers", "30", "--topic", "mnemo/memory/state"});
  ASSERT_TRUE(echo && play);
  ASSERT_EQ(play->Wait(60s).value_or(-1), 0) << Tail(*play);
  ASSERT_EQ(echo->Wait(60s).value_or(-1), 0) << Tail(*echo);
  const auto lines = JsonLines(*echo);
  ASSERT_EQ(lines.size(), 1u) << Tail(*echo);
  std::map<std::string, std::vector<nlohmann::json>> by_topic = {{"mnemo/memory/state", {lines[0]}}};
  const auto& m = lines[0];
  EXPECT_EQ(m["version"], 12345678901ull);
  EXPECT_EQ(m["entities"][1]["relations"][0]["target"], "table_1");
  EXPECT_EQ(m["entities"][1]["centroid"]["x"], 2.5);
}

// A default recording holds every topic, mnemo/types among them; playing it all publishes what
// was recorded (the player announces the types itself).
TEST(DdsTools, PlayPlaysADefaultRecordingOfEveryTopic) {
  const std::string file = RecordSamples("record-play-all", /*every_topic=*/true);
  ASSERT_FALSE(file.empty());
  auto echo = Mnemo({"echo", "mnemo/memory/state", "--domain", D(), "--count", "1", "--seconds", "60"});
  // Most topics have no reader here: the wait is one deadline for all of them.
  auto play = Mnemo({"play", file, "--domain", D(), "--wait-readers", "10"});
  ASSERT_TRUE(echo && play);
  ASSERT_EQ(play->Wait(60s).value_or(-1), 0) << Tail(*play);
  ASSERT_EQ(echo->Wait(60s).value_or(-1), 0) << Tail(*echo);
  const auto lines = JsonLines(*echo);
  ASSERT_EQ(lines.size(), 1u) << Tail(*echo);
  EXPECT_EQ(lines[0]["version"], 12345678901ull);
}

TEST(DdsTools, EchoPrintsSamplesAsJsonAndHzMeasuresThem) {
  auto participant = test::TestParticipant("mnemo/test publisher");
  std::string error;
  auto status = dds::Writer<msg::TaskStatusPubSubType>::Create(*participant, dds::topics::kTaskStatus, &error);
  ASSERT_TRUE(status) << error;
  auto echo = Mnemo({"echo", "mnemo/planner/task_status", "--domain", D(), "--count", "1", "--meta", "--seconds", "60"});
  ASSERT_TRUE(status->WaitForMatched(1, 30s)) << Tail(*echo);  // an event topic: volatile
  EXPECT_TRUE(status->Write(SomeStatus()));
  ASSERT_EQ(echo->Wait(60s).value_or(-1), 0) << Tail(*echo);
  const auto lines = JsonLines(*echo);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0]["topic"], "mnemo/planner/task_status");
  EXPECT_EQ(lines[0]["data"]["state"], "TASK_FAILED");
  EXPECT_EQ(lines[0]["data"]["message"], "could not find the mug");
  EXPECT_GT(lines[0]["source_time"].get<double>(), 1.6e9);

  // hz: a 50 Hz writer for 2.5 s, measured by the tool until Ctrl-C (its summary line then).
  ASSERT_TRUE(status->WaitForMatchedAtMost(0, 30s));  // echo's reader gone
  auto hz = Mnemo({"hz", "mnemo/planner/task_status", "--domain", D(), "--period", "1", "--json"});
  ASSERT_TRUE(status->WaitForMatched(1, 30s)) << Tail(*hz);
  const auto until = std::chrono::steady_clock::now() + 2500ms;
  for (auto next = std::chrono::steady_clock::now(); next < until; next += 20ms) {
    status->Write(SomeStatus());
    std::this_thread::sleep_until(next);  // the rate under test: a clock, not a wait for an event
  }
  EXPECT_TRUE(status->WaitForAcknowledgments(20s));
  hz->Signal(SIGINT);
  const auto rc = hz->Wait(60s);
  ASSERT_EQ(rc.value_or(-1), 0) << Tail(*hz);
  const auto reports = JsonLines(*hz);
  ASSERT_FALSE(reports.empty());
  const auto& summary = reports.back();
  ASSERT_TRUE(summary.value("summary", false)) << summary.dump();
  EXPECT_GT(summary["samples"].get<int>(), 40);
  EXPECT_NEAR(summary["rate_hz"].get<double>(), 50.0, 15.0);
  EXPECT_GT(summary["bandwidth_Bps"].get<double>(), 50.0 * 60);  // each sample is > 60 bytes
  ASSERT_TRUE(summary.contains("latency_ms"));
  EXPECT_GE(summary["latency_ms"]["p50"].get<double>(), 0.0);
  EXPECT_LT(summary["latency_ms"]["p50"].get<double>(), 500.0);
}

TEST(DdsTools, TopicsShowsLiveEndpointsWithTheirProcesses) {
  auto participant = test::TestParticipant("mnemo/test publisher");
  std::string error;
  auto health = dds::Writer<msg::HealthPubSubType>::Create(*participant, dds::topics::kHealth, &error);
  auto reader = dds::Reader<msg::TaskStatusPubSubType>::Create(
      *participant, dds::topics::kTaskStatus, [](const msg::TaskStatus&) {}, &error);
  ASSERT_TRUE(health && reader) << error;
  auto topics = Mnemo({"topics", "--domain", D(), "--json", "--seconds", "30", "--until", "mnemo/health", "--until",
                       "mnemo/planner/task_status", "--until", "mnemo/types"});
  ASSERT_EQ(topics->Wait(60s).value_or(-1), 0) << Tail(*topics);
  std::string text;
  for (const auto& l : topics->Lines()) text += l + "\n";
  const auto j = nlohmann::json::parse(text);
  std::map<std::string, nlohmann::json> by_topic;
  for (const auto& t : j) by_topic[t["topic"]] = t;
  ASSERT_TRUE(by_topic.count("mnemo/health")) << text;
  const auto& w = by_topic["mnemo/health"]["writers"];
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0]["participant"], "mnemo/test publisher");
  EXPECT_EQ(w[0]["pid"], getpid());
  EXPECT_EQ(w[0]["reliability"], "reliable");
  EXPECT_EQ(w[0]["durability"], "transient local");
  EXPECT_EQ(by_topic["mnemo/health"]["type"], "mnemo::msg::Health");
  ASSERT_TRUE(by_topic.count("mnemo/planner/task_status"));
  EXPECT_EQ(by_topic["mnemo/planner/task_status"]["readers"].size(), 1u);
  // The writer announced its type's IDL: tools that lack mnemo's build learn it there.
  ASSERT_TRUE(by_topic.count("mnemo/types")) << text;
  EXPECT_EQ(by_topic["mnemo/types"]["writers"].size(), 1u);
}

TEST(DdsTools, EveryCommandExitsTwoOnAnUnknownTopicOrABadArgument) {
  const std::vector<std::vector<std::string>> cases = {
      {"echo", "mnemo/no_such_topic", "--domain", D()},
      {"hz", "no/such", "--domain", D()},
      {"record", "-o", "/tmp/never.mcap", "--topic", "mnemo/nope", "--domain", D()},
      {"play", "/nonexistent.mcap"},
      {"topics", "--seconds", "-1"},
      {"echo", "mnemo/health", "--domain", "999"},
      {"hz", "mnemo/health", "--period", "0"},
      {"echo"},
  };
  for (const auto& c : cases) {
    auto p = Mnemo(c);
    const auto rc = p->Wait(30s);
    std::string cmd;
    for (const auto& a : c) cmd += a + " ";
    EXPECT_EQ(rc.value_or(-1), 2) << cmd << "\n" << Tail(*p);
    EXPECT_FALSE(p->Lines().empty()) << cmd << ": no message";
  }
}

// A bare Fast DDS participant (no mnemo type registered, default transports) on the domain of a
// running stack: it must not crash and must not be sent XTypes type information.
TEST(Peers, ABareFastDdsParticipantSurvivesARunningStack) {
  auto bare = test::StartReady({"bare_participant", D(), "12", "120"});
  ASSERT_TRUE(bare);
  auto run = Mnemo({"run", "--seeds", "0-0", "--domain", D(), "--db", "", "--report", ""});
  ASSERT_EQ(run->Wait(240s).value_or(-1), 0) << Tail(*run);
  const auto rc = bare->Wait(150s);
  ASSERT_EQ(rc.value_or(-1), 0) << "the bare participant died (status " << rc.value_or(-1) << "):\n" << Tail(*bare);
  const auto lines = JsonLines(*bare);
  ASSERT_EQ(lines.size(), 1u) << Tail(*bare);
  EXPECT_GE(lines[0]["writers"].get<int>(), 12);
  EXPECT_EQ(lines[0]["with_type_information"], 0);
  EXPECT_EQ(lines[0]["with_type_object"], 0);
}

// Another vendor's peer: Cyclone DDS 0.10 with types its own idlc generated from idl/ reads a
// running stack's health and raw frames over UDP (the stack on the network profile) and decodes
// them to the values mnemo published. Before mnemo stopped sending TypeInformation, Cyclone
// dropped every mnemo endpoint ("pid 75 (TYPE_INFORMATION) invalid").
TEST(Peers, ACycloneDdsReaderDecodesHealthAndRawFrames) {
  auto health = test::Start({"cyclone_peer", D(), "health", "6", "150"});
  auto frames = test::Start({"cyclone_peer", D(), "frames", "3", "150"});
  ASSERT_TRUE(health && frames);
  ASSERT_TRUE(health->WaitForLine("cyclone-ready", 20s)) << Tail(*health);
  ASSERT_TRUE(frames->WaitForLine("cyclone-ready", 20s)) << Tail(*frames);
  // The stack first, then a task once Cyclone matched the camera's writer: frames flow only
  // during a task, so none is sent before the other vendor can take it.
  auto up = Mnemo({"up", "--domain", D(), "--db", "", "--detector", "gt", "--participant-profile", "mnemo.participant.network"});
  ASSERT_TRUE(up->WaitForLine("mnemo-ready stack", 90s)) << Tail(*up);
  ASSERT_TRUE(frames->WaitForLine("cyclone-matched", 60s)) << "Cyclone never matched mnemo's raw frame writer\n" << Tail(*frames);
  auto task = Mnemo({"task", "Move the toilet paper to the counter top.", "--home", "0", "--domain", D(), "--participant-profile",
                     "mnemo.participant.network"});
  ASSERT_EQ(task->Wait(200s).value_or(-1), 0) << Tail(*task);
  ASSERT_EQ(health->Wait(60s).value_or(-1), 0) << Tail(*health);
  ASSERT_EQ(frames->Wait(60s).value_or(-1), 0) << Tail(*frames);
  up->Signal(SIGINT);
  EXPECT_EQ(up->Wait(60s).value_or(-1), 0) << Tail(*up);
  std::set<std::string> services;
  int with_counters = 0;  // a service's first health (starting) may have none yet
  for (const auto& l : health->Lines()) {
    if (l.rfind("health ", 0) != 0) continue;
    services.insert(l.substr(15, l.find(' ', 15) - 15));
    EXPECT_NE(l.find(" version=" MNEMO_TEST_VERSION), std::string::npos) << l;
    with_counters += l.find(" counters=0 ") == std::string::npos;
  }
  EXPECT_GE(services.size(), 2u) << Tail(*health);
  EXPECT_GE(with_counters, 1) << "no counters decoded:\n" << Tail(*health);
  int decoded = 0;
  for (const auto& l : frames->Lines()) {
    if (l.rfind("frame ", 0) != 0) continue;
    ++decoded;
    // The simulated camera's default 320x240: rgb8 and 16-bit depth, every byte of both.
    EXPECT_NE(l.find("robot=robot_0 "), std::string::npos) << l;
    EXPECT_NE(l.find(" 320x240 color=230400 depth=153600 "), std::string::npos) << l;
  }
  EXPECT_EQ(decoded, 3) << Tail(*frames);
}

// The README's robot + off-board planner setup: every process is a client of the stock Fast DDS
// discovery server (Debian's fastdds tool), on the network profile; a full episode runs through.
TEST(Peers, TheStockDiscoveryServerCarriesAFullEpisode) {
  const int port = 24000 + test::TestDomain();
  Subprocess::Options so;
  so.argv = {"/usr/bin/env", "fastdds", "discovery", "-i", "0", "-l", "127.0.0.1", "-p", std::to_string(port)};
  std::string error;
  auto server = Subprocess::Start(so, &error);
  ASSERT_TRUE(server) << error;
  ASSERT_TRUE(server->WaitForLine("Server Addresses", 30s)) << Tail(*server);
  const std::string address = "127.0.0.1:" + std::to_string(port);
  auto run = test::Start({"mnemo", "run", "--seeds", "0-0", "--domain", D(), "--db", "", "--report", "", "--participant-profile",
                          "mnemo.participant.network"},
                         {{"ROS_DISCOVERY_SERVER", address}});
  ASSERT_EQ(run->Wait(240s).value_or(-1), 0) << Tail(*run);
  std::string out;
  for (const auto& l : run->Lines()) out += l + "\n";
  EXPECT_NE(out.find("judge:"), std::string::npos) << out;
  EXPECT_FALSE(server->Wait(0ms).has_value()) << "the discovery server died:\n" << Tail(*server);
  server->Signal(SIGINT);
  server->Wait(10s);
}

// Fast DDS statistics for Fast DDS Monitor: off by default, on with service.dds.statistics (what
// `mnemo run --statistics` sets on every service).
TEST(Peers, FastDdsStatisticsTopicsAppearWhenSwitchedOn) {
  auto on = test::StartReady({"camera_source", "--domain", D(), "--log-level", "warn", "--set",
                              "service.dds.statistics=true"});
  auto off = test::StartReady({"camera_source", "--domain", D(), "--log-level", "warn"});
  ASSERT_TRUE(on && off);
  {
    // Both are up and discoverable (their health writers matched ours) before the tool listens.
    auto participant = test::TestParticipant("mnemo/test");
    std::string error;
    auto health = dds::Reader<msg::HealthPubSubType>::Create(*participant, dds::topics::kHealth,
                                                            [](const msg::Health&) {}, &error);
    ASSERT_TRUE(health) << error;
    ASSERT_TRUE(health->WaitForMatched(2, 60s));
  }
  auto topics = Mnemo({"topics", "--domain", D(), "--json", "--seconds", "6"});
  ASSERT_EQ(topics->Wait(60s).value_or(-1), 0) << Tail(*topics);
  std::string text;
  for (const auto& l : topics->Lines()) text += l + "\n";
  std::set<std::string> from_on, from_off;
  for (const auto& t : nlohmann::json::parse(text)) {
    const std::string name = t["topic"];
    if (name.rfind("_fastdds_statistics_", 0) != 0) continue;
    for (const auto& w : t["writers"]) {
      if (w.value("pid", 0) == on->pid()) from_on.insert(name);
      if (w.value("pid", 0) == off->pid()) from_off.insert(name);
    }
  }
  EXPECT_GE(from_on.size(), 10u) << text;
  EXPECT_TRUE(from_on.count("_fastdds_statistics_history2history_latency"));
  EXPECT_TRUE(from_off.empty());
}

// The data-sharing pools of process `pid`: Fast DDS 2.9 names them by the writer's GUID, whose
// prefix holds the low 16 bits of the pid in bytes 4-5, little-endian
// ("fast_datasharing_01.0f.78.fd.43.25.d4.87.00.00.00.00_0.0.3.3" is pid 0x2543's). Other tests
// run beside this one: only our processes' pools are ours to judge.
std::set<std::string> PoolsOf(pid_t pid) {
  std::set<std::string> out;
  char id[8];
  std::snprintf(id, sizeof(id), "%02x.%02x", pid & 0xff, (pid >> 8) & 0xff);
  if (DIR* d = opendir("/dev/shm")) {
    while (dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      // "fast_datasharing_" + "vv.vv.hh.hh." then the pid bytes
      if (n.rfind("fast_datasharing_", 0) == 0 && n.size() > 34 && n.compare(17 + 12, 5, id) == 0) out.insert(n);
    }
    closedir(d);
  }
  return out;
}

// `fastdds shm clean` leaves the data-sharing pools of a killed process; `mnemo shm-clean` removes
// them, and not the pools live processes map.
TEST(DdsTools, ShmCleanRemovesTheDataSharingPoolsOfAKilledProcess) {
  auto camera = test::StartReady({"camera_source", "--domain", D(), "--log-level", "warn"});
  ASSERT_TRUE(camera);
  const auto killed = PoolsOf(camera->pid());
  ASSERT_FALSE(killed.empty()) << "camera_source's frame writer made no data-sharing pool";
  camera->Signal(SIGKILL);
  camera->Wait(10s);
  auto live = test::StartReady({"camera_source", "--domain", D(), "--log-level", "warn"});
  ASSERT_TRUE(live);
  const auto live_pools = PoolsOf(live->pid());
  ASSERT_FALSE(live_pools.empty());
  for (const auto& p : killed) {
    struct stat st;
    EXPECT_EQ(stat(("/dev/shm/" + p).c_str(), &st), 0) << p << " vanished on its own";
  }
  auto clean = Mnemo({"shm-clean"});
  ASSERT_EQ(clean->Wait(60s).value_or(-1), 0) << Tail(*clean);
  for (const auto& p : killed) {
    struct stat st;
    EXPECT_NE(stat(("/dev/shm/" + p).c_str(), &st), 0) << p << " of the killed process is still there";
  }
  EXPECT_EQ(PoolsOf(live->pid()), live_pools) << "a live process's pool was removed";
}

}  // namespace
}  // namespace mnemo
