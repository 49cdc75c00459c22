// ROS 2 on the wire, end to end with the real binaries (docs/operations/ros2.md): a ROS 2 node as
// another DDS sees it (tests/system/cyclone_ros2_peer.cc: Cyclone DDS with ROS 2's names and
// layouts) reads every mirror of `mnemo run --ros2` and plays a real RGB-D sequence as a ROS 2
// camera into the memory; `mnemo record --ros2` writes a rosbag2 file Foxglove's ROS 2 reader
// decodes; ROS 2 mode changes no op stream. Every wait is on a line or an exit, never a sleep.
#include <algorithm>
#include <cstdio>
#include <map>
#include <set>

#include <csignal>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "dds/topics.h"
#include "ros2/names.h"
#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

std::string D() { return std::to_string(test::TestDomain()); }

// The last lines of a process's output, each cut at 300 characters (a decoded frame is megabytes).
std::string Tail(const Subprocess& p, size_t n = 40) {
  const auto lines = p.Lines();
  std::string out;
  for (size_t i = lines.size() > n ? lines.size() - n : 0; i < lines.size(); ++i) out += lines[i].substr(0, 300) + "\n";
  return out;
}

json LastJson(const Subprocess& p) {
  const auto lines = p.Lines();
  for (auto it = lines.rbegin(); it != lines.rend(); ++it) {
    if (!it->empty() && (*it)[0] == '{') return json::parse(*it, nullptr, false);
  }
  return json();
}

// mnemo run's JSON summary (the last lines, from the first "{" line on).
json RunJson(std::vector<std::string> args, std::string* log) {
  std::vector<std::string> argv = {"mnemo", "run", "--domain", D(), "--report", ""};
  argv.insert(argv.end(), args.begin(), args.end());
  auto p = test::Start(argv);
  if (!p) return json();
  EXPECT_EQ(p->Wait(240s).value_or(-1), 0) << Tail(*p);
  const auto lines = p->Lines();
  std::string text;
  bool in = false;
  for (const auto& l : lines) {
    if (l == "{") in = true;
    if (in) text += l + "\n";
    else if (log) *log += l + "\n";
  }
  return json::parse(text, nullptr, false);
}

const char* const kMirrors[] = {"/mnemo/camera/color/image_raw", "/mnemo/camera/aligned_depth_to_color/image_raw",
                                "/mnemo/camera/color/camera_info", "/mnemo/camera/aligned_depth_to_color/camera_info",
                                "/tf", "/tf_static", "/mnemo/perception/detections_2d", "/mnemo/memory/markers",
                                "/diagnostics", "/mnemo/health"};

// A full episode in ROS 2 mode with a ROS 2 node reading every mirror: it decodes every sample it
// takes, receives every sample of the reliable mirrors, and sees each of mnemo's topics as a ROS 2
// topic (rt/..., mnemo_msgs::msg::dds_::X_) with its type hash, raw frames alone keeping their name.
TEST(Ros2, ARos2NodeDecodesEveryMirrorAndSeesEveryTopicAsARos2Topic) {
  auto peer = test::Start({"cyclone_ros2_peer", D(), "read", "200"});
  ASSERT_TRUE(peer && peer->WaitForLine("cyclone-ready", 20s)) << (peer ? Tail(*peer) : "");
  std::string log;
  const json run = RunJson({"--ros2", "--seeds", "0-0", "--participant-profile", "mnemo.participant.network", "--compressed",
                            "--db", test::TempDir("ros2_run") + "/feedback.db"},
                           &log);
  ASSERT_TRUE(run.is_object()) << log;
  ASSERT_EQ(peer->Wait(120s).value_or(-1), 0) << Tail(*peer);
  const json seen = LastJson(*peer);
  ASSERT_TRUE(seen.is_object()) << Tail(*peer);
  const auto& camera = seen["health"]["camera_source"];
  const auto& memory = seen["health"]["memory"];
  const int frames = run["pipeline"]["frames_published"].get<int>();
  ASSERT_GT(frames, 20);
  for (const char* topic : kMirrors) {
    const auto& t = seen["topics"][topic];
    std::printf("%-50s received %5d, decoded %5d\n", topic, t["received"].get<int>(), t["valid"].get<int>());
    EXPECT_GT(t["received"].get<int>(), 0) << topic;
    EXPECT_EQ(t["valid"], t["received"]) << topic << ": " << t["invalid"].dump();  // 100% decoded
  }
  // Reliable mirrors: every sample written reached the node (one per frame for /tf and detections;
  // they are written only while a reader is matched, and this node was the only one).
  for (const char* topic : {"/tf", "/mnemo/perception/detections_2d"}) {
    EXPECT_EQ(seen["topics"][topic]["received"], camera[std::string("ros2/") + topic]) << topic;
    // The frames before the node's readers matched the mirror's writer are written to no one:
    // cross-vendor discovery took up to 7 frame periods under a loaded suite (a bound of 2 failed
    // once that way); 30 is a second at 30 Hz.
    EXPECT_GE(camera[std::string("ros2/") + topic].get<int>(), frames - 30) << topic;
  }
  EXPECT_EQ(seen["topics"]["/mnemo/memory/markers"]["received"], memory["ros2//mnemo/memory/markers"]);
  // Best-effort images over UDP may lose samples (sensor data QoS): what came, of what was written.
  for (const char* topic : {"/mnemo/camera/color/image_raw", "/mnemo/camera/aligned_depth_to_color/image_raw"}) {
    const int written = camera[std::string("ros2/") + topic].get<int>();
    EXPECT_LE(seen["topics"][topic]["received"].get<int>(), written) << topic;
    std::printf("%s: %d of %d written (best effort)\n", topic, seen["topics"][topic]["received"].get<int>(), written);
  }

  // Every endpoint of mnemo's, as discovery shows it.
  std::map<std::string, std::string> type_of;  // DDS topic -> type
  int with_hash = 0;
  for (const auto& e : seen["endpoints"]) {
    if (e["participant"] == seen["self"]) continue;  // the node's own readers
    const std::string topic = e["topic"], type = e["type"];
    if (topic.rfind("DCPS", 0) == 0 || topic.rfind("ros_discovery_info", 0) == 0) continue;
    type_of[topic] = type;
    EXPECT_TRUE(topic.rfind("rt/", 0) == 0 || topic == "mnemo/camera/frames" || topic == "mnemo/camera/frames_lent")
        << topic << " is not a ROS 2 topic";
    EXPECT_EQ(e["user_data"], ros2::TypeHashUserData(ros2::TypeHashOf(type))) << topic << " " << type;
    ++with_hash;
  }
  EXPECT_GT(with_hash, 50);
  for (const auto& t : dds::topics::kAll) {
    if (dds::IsRawFrames(t.qos)) {
      EXPECT_EQ(type_of[std::string(t.name)], t.type);
      continue;
    }
    if (t.name == dds::topics::kDetections.name) continue;  // no process of this run has it
    EXPECT_EQ(type_of[ros2::DdsTopicName(t.name)], ros2::DdsTypeName(t.type)) << t.name;
  }
}

// A ROS 2 RGB-D camera (the peer plays 71 real frames of ICL-NUIM livingroom1 twice at 30 Hz,
// 640x480, with their poses on /tf, under realsense2_camera 4.x's default /camera/camera) through
// camera_source's ROS2 backend (deploy/config/camera_source_ros2.pbtxt) into the memory: every frame
// is consumed, none is rejected; the latency from the image's stamp to the memory's state for it
// is reported.
TEST(Ros2, ARos2CameraFeedsTheMemoryWithNoFrameLostAt30Hz) {
  const std::vector<std::string> ros2 = {"--domain", D(), "--set", "service.dds.ros2=true", "--set",
                                         "service.dds.participant_profile=mnemo.participant.network"};
  std::vector<std::string> argv = {"memory"};
  argv.insert(argv.end(), ros2.begin(), ros2.end());
  auto memory = test::StartReady(argv);
  ASSERT_TRUE(memory);
  // The memory's state per frame, with when it arrived (a ROS 2 mode tool on the same host).
  auto states = test::Start({"mnemo", "--ros2", "echo", "mnemo/memory/state", "--meta", "--domain", D(),
                             "--participant-profile", "mnemo.participant.network", "--seconds", "120"});
  // The shipped example config: a RealSense's topic names.
  argv = {"camera_source", "--config", test::SourcePath("deploy/config/camera_source_ros2.pbtxt"), "--domain", D()};
  auto camera = test::StartReady(argv, 30s);  // ready once its frames matched the memory
  ASSERT_TRUE(camera && states);
  auto peer = test::Start({"cyclone_ros2_peer", D(), "camera", test::SourcePath("tests/data/rgbd/icl_livingroom1_clean"),
                           "30", "2", "/camera/camera"});
  ASSERT_TRUE(peer);
  ASSERT_EQ(peer->Wait(120s).value_or(-1), 0) << Tail(*peer);
  constexpr int kFrames = 142;
  ASSERT_TRUE(peer->WaitForLine("published 142", 1s)) << Tail(*peer);
  ASSERT_TRUE(states->WaitForLine("\"frame_seq\":" + std::to_string(kFrames - 1) + ",", 30s))
      << "the memory never consumed the last frame\n" << Tail(*camera) << Tail(*memory);
  // Frame k of the peer is mnemo frame k when none is lost: its stamp, and when its state came.
  std::map<int64_t, double> stamp_s, consumed_s;
  for (const auto& l : peer->Lines()) {
    long long k, ns;
    if (std::sscanf(l.c_str(), "frame %lld %lld", &k, &ns) == 2) stamp_s[k] = ns * 1e-9;
  }
  for (const auto& l : states->Lines()) {
    const json j = json::parse(l, nullptr, false);
    if (!j.is_object() || !j.contains("data")) continue;
    const int64_t seq = j["data"]["frame_seq"];
    if (j["data"]["episode_id"] == "ros2-robot_0" && !consumed_s.count(seq)) consumed_s[seq] = j["receive_time"];
  }
  ASSERT_EQ(stamp_s.size(), static_cast<size_t>(kFrames));
  std::vector<double> latency_ms;
  for (const auto& [k, t] : stamp_s) {
    if (!consumed_s.count(k)) continue;
    latency_ms.push_back((consumed_s[k] - t) * 1e3);
  }
  // The memory acknowledges each frame it consumed; a state may be skipped only by coalescing,
  // never a frame: the counters below say so.
  EXPECT_GE(latency_ms.size(), static_cast<size_t>(kFrames) * 9 / 10);
  std::sort(latency_ms.begin(), latency_ms.end());
  const double p50 = latency_ms[latency_ms.size() / 2], p95 = latency_ms[latency_ms.size() * 95 / 100];
  std::printf("ROS 2 camera -> memory, 640x480 at 30 Hz: %d frames, latency p50 %.1f ms, p95 %.1f ms, max %.1f ms\n",
              kFrames, p50, p95, latency_ms.back());
  RecordProperty("latency_p50_ms", std::to_string(p50));
  EXPECT_LT(p50, 100.0);
  // The services' own counts: every image in, every frame made and consumed, nothing rejected.
  // Health comes once a second: read until both services' counters show the last frame (under
  // load, discovery alone can take seconds).
  auto health = test::Start({"mnemo", "--ros2", "health", "--domain", D(), "--participant-profile",
                             "mnemo.participant.network", "--seconds", "60"});
  ASSERT_TRUE(health);
  EXPECT_TRUE(health->WaitForLine("\"ros2_camera/frames\":" + std::to_string(kFrames), 30s)) << Tail(*health);
  EXPECT_TRUE(health->WaitForLine("\"frames_without_detections\":" + std::to_string(kFrames), 30s)) << Tail(*health);
  health->Signal(SIGINT);
  ASSERT_EQ(health->Wait(30s).value_or(-1), 0);
  std::map<std::string, json> last;
  for (const auto& l : health->Lines()) {
    const json j = json::parse(l, nullptr, false);
    if (j.is_object() && j.contains("service")) last[j["service"]] = j["counters"];
  }
  ASSERT_TRUE(last.count("camera_source") && last.count("memory")) << Tail(*health);
  const auto& cam = last["camera_source"];
  const auto& mem = last["memory"];
  for (const char* c : {"ros2_camera/color", "ros2_camera/depth", "ros2_camera/frames", "frames"}) {
    EXPECT_EQ(cam.value(c, 0), kFrames) << c << ": " << cam.dump();
  }
  EXPECT_EQ(cam.value("inputs_rejected", 0), 0) << cam.dump();
  // No detector runs here: every frame is consumed, none applied (a frame without detections of
  // its own and no detector matched says nothing of what is there).
  EXPECT_EQ(mem.value("frames", 0) + mem.value("frames_without_detections", 0), kFrames) << mem.dump();
  EXPECT_EQ(mem.value("frames_dropped", 0) + mem.value("frames_lost", 0) + mem.value("inputs_rejected", 0), 0) << mem.dump();
  // mnemo's own tools in ROS 2 mode list the live topics by their DDS names (the camera's topic
  // by camera_source's reader: the peer has gone). Under load discovery takes seconds: wait for
  // the three topics by event, not for a fixed window.
  auto topics = test::Start({"mnemo", "--ros2", "topics", "--json", "--domain", D(), "--participant-profile",
                             "mnemo.participant.network", "--seconds", "30", "--until", "rt/mnemo/memory/state",
                             "--until", "rt/camera/camera/color/image_raw", "--until", "mnemo/camera/frames"});
  ASSERT_EQ(topics->Wait(60s).value_or(-1), 0) << Tail(*topics);
  std::string text;
  for (const auto& l : topics->Lines()) text += l + "\n";
  const json live = json::parse(text, nullptr, false);
  std::map<std::string, std::string> live_types;
  for (const auto& t : live) live_types[t["topic"]] = t["type"];
  EXPECT_EQ(live_types["rt/mnemo/memory/state"], "mnemo_msgs::msg::dds_::MemoryState_") << text.substr(0, 2000);
  EXPECT_EQ(live_types["rt/camera/camera/color/image_raw"], "sensor_msgs::msg::dds_::Image_");
  EXPECT_EQ(live_types["mnemo/camera/frames"], "mnemo::msg::Frame");
}

// `mnemo record --ros2` of an episode is a rosbag2 MCAP file: @mcap/core reads it and Foxglove's
// ROS 2 decoder (@foxglove/rosmsg2-serialization, by each channel's ros2msg schema) decodes every
// message to its last byte.
TEST(Ros2, ARos2RecordingIsARosbag2FileFoxgloveDecodes) {
  const std::string file = test::TempDir("ros2_record") + "/run.mcap";
  auto rec = test::Start({"mnemo", "record", "--ros2", "-o", file, "--domain", D()});
  ASSERT_TRUE(rec && rec->WaitForLine("recording", 20s)) << (rec ? Tail(*rec) : "");
  std::string log;
  ASSERT_TRUE(RunJson({"--ros2", "--seeds", "0-0", "--db", ""}, &log).is_object()) << log;
  rec->Signal(SIGINT);
  ASSERT_EQ(rec->Wait(60s).value_or(-1), 0) << Tail(*rec);
  std::string summary;
  ASSERT_TRUE(rec->WaitForLine(" messages, ", 1s, &summary)) << Tail(*rec);
  const long long recorded = std::stoll(summary.substr(summary.find(": ") + 2));
  Subprocess::Options o;
  o.argv = {"/usr/bin/env", "node", test::SourcePath("tools/mcap-reader/read.mjs"), "--channels", "--max-bytes", "1024", file};
  std::string error;
  auto node = Subprocess::Start(o, &error);
  ASSERT_TRUE(node) << error;
  ASSERT_EQ(node->Wait(120s).value_or(-1), 0) << "Foxglove's readers refused the bag:\n" << Tail(*node, 3);
  const auto lines = node->Lines();
  ASSERT_FALSE(lines.empty());
  const json head = json::parse(lines[0]);
  EXPECT_EQ(head["profile"], "ros2");
  std::map<std::string, std::string> schema_of;
  for (const auto& c : head["channels"]) {
    EXPECT_EQ(c["schema_encoding"], "ros2msg") << c.dump();
    EXPECT_EQ(c["message_encoding"], "cdr");
    const auto* spec = dds::topics::Find(c["topic"].get<std::string>());
    ASSERT_TRUE(spec) << c["topic"];
    EXPECT_EQ(c["schema"], ros2::InterfaceName(spec->type));
    EXPECT_EQ(c["metadata"]["topic_type_hash"], ros2::TypeHashOf(spec->type));
    EXPECT_NE(c["metadata"]["offered_qos_profiles"].get<std::string>().find("reliability: "), std::string::npos);
    schema_of[c["topic"]] = c["schema"];
  }
  for (const char* t : {"/mnemo/health", "/mnemo/memory/state", "/mnemo/camera/frames", "/tf", "/tf_static",
                        "/mnemo/memory/markers", "/mnemo/camera/color/image_raw", "/diagnostics"}) {
    EXPECT_TRUE(schema_of.count(t)) << t;
  }
  std::map<std::string, int> messages;
  for (size_t i = 1; i < lines.size(); ++i) {
    const json m = json::parse(lines[i]);
    ++messages[m["topic"]];
    if (m["topic"] == "/tf") {
      EXPECT_EQ(m["data"]["transforms"][0]["child_frame_id"], "robot_0/camera_link");
    } else if (m["topic"] == "/mnemo/health") {
      EXPECT_FALSE(m["data"]["service"].get<std::string>().empty());
    } else if (m["topic"] == "/mnemo/camera/frames") {
      EXPECT_EQ(m["data"]["color_encoding"], "rgb8");
    }
  }
  EXPECT_EQ(static_cast<long long>(lines.size()) - 1, recorded);  // every message decoded
  for (const char* t : {"/mnemo/health", "/mnemo/memory/state", "/mnemo/camera/frames", "/tf", "/mnemo/memory/markers"}) {
    EXPECT_GT(messages[t], 0) << t;
  }
  // Played back in ROS 2 mode, what echo decodes.
  auto echo = test::Start({"mnemo", "--ros2", "echo", "/mnemo/memory/state", "--count", "1", "--seconds", "60", "--domain", D()});
  auto play = test::Start({"mnemo", "--ros2", "play", file, "--topic", "/mnemo/memory/state", "--wait-readers", "30",
                           "--rate", "100", "--domain", D()});
  ASSERT_TRUE(echo && play);
  ASSERT_EQ(play->Wait(120s).value_or(-1), 0) << Tail(*play);
  ASSERT_EQ(echo->Wait(60s).value_or(-1), 0) << Tail(*echo);
  const json state = LastJson(*echo);
  EXPECT_EQ(state["robot_id"], "robot_0") << Tail(*echo);
}

// ROS 2 mode changes names, keys and histories, not what the stack computes: the same seeds give
// the same op streams as without it, and no frame is lost.
TEST(Ros2, OpStreamsAreTheSameInRos2Mode) {
  std::string log_a, log_b;
  const json a = RunJson({"--seeds", "1-2", "--db", ""}, &log_a);
  const json b = RunJson({"--ros2", "--seeds", "1-2", "--db", ""}, &log_b);
  ASSERT_TRUE(a.is_object() && b.is_object()) << log_a << log_b;
  ASSERT_EQ(a["episodes"].size(), 2u);
  ASSERT_EQ(b["episodes"].size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(a["episodes"][k]["op_stream_hash"], b["episodes"][k]["op_stream_hash"]) << k;
    EXPECT_EQ(a["episodes"][k]["success"], b["episodes"][k]["success"]);
    EXPECT_EQ(a["episodes"][k]["sim_steps"], b["episodes"][k]["sim_steps"]);
  }
  const auto& p = b["pipeline"];
  EXPECT_EQ(p["frames_lost"], 0) << p.dump();
  EXPECT_EQ(p["frames_dropped"], 0) << p.dump();
  EXPECT_EQ(p["memory_ack_timeouts"], 0) << p.dump();
  EXPECT_EQ(p["planner_memory_wait_timeouts"], 0) << p.dump();
}

}  // namespace
}  // namespace mnemo
