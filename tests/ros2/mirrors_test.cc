// ROS 2 mode's mirror topics (common/ros2/mirrors.h) in one process: they publish only while read,
// and with no reader they cost a matched-count check per sample (the target: at most 1%
// of a core at 30 Hz). Waits on matching and delivery, never sleeps.
#include <time.h>

#include <cstdio>

#include <thread>

#include <gtest/gtest.h>

#include "core/inbox.h"
#include "dds/endpoint.h"
#include "dds_test_support.h"
#include "ros2/mirrors.h"

namespace mnemo::ros2 {
namespace {

using namespace std::chrono_literals;

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

// A 640x480 frame, the largest mnemo carries: 900 kB of colour, 600 kB of depth.
msg::Frame BigFrame(uint64_t seq) {
  msg::Frame f;
  f.robot_id("robot_0");
  f.seq(seq);
  f.stamp().sec(1700000000);
  auto& k = f.intrinsics();
  k.width(640);
  k.height(480);
  k.fx(525);
  k.fy(525);
  k.cx(319.5);
  k.cy(239.5);
  k.depth_scale(0.001);
  f.color().assign(640 * 480 * 3, 100);
  f.depth().assign(640 * 480 * 2, 3);
  f.world_T_camera().orientation().w(1);
  return f;
}

TEST(Ros2Mirrors, PublishOnlyWhileReadAndCostNothingOtherwise) {
  auto pub = test::TestParticipant("camera", /*ros2=*/true);
  ASSERT_TRUE(pub);
  Counters counters;
  std::string error;
  auto mirror = FrameMirror::Create(*pub, "robot_0", {}, &counters, &error);
  ASSERT_TRUE(mirror) << error;
  EXPECT_FALSE(mirror->AnyReader());
  const msg::Frame frame = BigFrame(1);
  constexpr int kCalls = 3000;
  const double t0 = ThreadCpuSeconds();
  for (int i = 0; i < kCalls; ++i) mirror->OnFrame(frame);
  const double per_call_us = (ThreadCpuSeconds() - t0) / kCalls * 1e6;
  // At 30 frames a second: the share of one core the mirrors take while nobody reads them.
  const double share = per_call_us * 1e-6 * 30;
  std::printf("mirror cost with no reader: %.3f us CPU per 640x480 frame, %.5f%% of a core at 30 Hz\n", per_call_us,
              share * 100);
  RecordProperty("no_reader_us_per_frame", std::to_string(per_call_us));
  EXPECT_LE(share, 0.01);
  EXPECT_EQ(counters.Get("ros2//mnemo/camera/color/image_raw").load(), 0);
  EXPECT_EQ(counters.Get("ros2//tf").load(), 0);
  EXPECT_EQ(counters.Get("ros2//tf_static").load(), 1);  // transient local: written once, at start

  // A reader comes: the colour image goes out, byte for byte, and nothing else is converted.
  auto sub = test::TestParticipant("ros", true);
  ASSERT_TRUE(sub);
  Inbox<RosImage> images;
  auto reader = dds::Reader<sensor_msgs::msg::dds_::Image_PubSubType>::Create(
      *sub, dds::topics::kRosColorImage, [&](const RosImage& m) { images.Push(m); }, &error);
  ASSERT_TRUE(reader) << error;
  Inbox<RosTfMessage> statics;
  auto static_reader = dds::Reader<tf2_msgs::msg::dds_::TFMessage_PubSubType>::Create(
      *sub, dds::topics::kRosTfStatic, [&](const RosTfMessage& m) { statics.Push(m); }, &error);
  ASSERT_TRUE(static_reader) << error;
  ASSERT_TRUE(reader->WaitForMatched(1, 10s));
  // The writers' side of the match may come after the reader's: AnyReader() turns true by then.
  for (const auto deadline = std::chrono::steady_clock::now() + 10s;
       !mirror->AnyReader() && std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(mirror->AnyReader());
  // Best effort (sensor data): write until one arrives, at most 100.
  int written = 0;
  while (written < 100 && images.Items().empty()) {
    mirror->OnFrame(frame);
    ++written;
    images.WaitForCount(1, 50ms);
  }
  ASSERT_FALSE(images.Items().empty());
  const RosImage got = images.Items()[0];
  EXPECT_EQ(got.encoding(), "rgb8");
  EXPECT_EQ(got.width(), 640u);
  EXPECT_EQ(got.step(), 1920u);
  EXPECT_EQ(got.data().size(), frame.color().size());
  EXPECT_EQ(got.data()[12345], 100);
  EXPECT_EQ(counters.Get("ros2//mnemo/camera/color/image_raw").load(), written);
  EXPECT_EQ(counters.Get("ros2//mnemo/camera/aligned_depth_to_color/image_raw").load(), 0);
  // The late /tf_static reader got the static transform written before it existed.
  ASSERT_TRUE(statics.WaitForCount(1));
  EXPECT_EQ(statics.Items()[0].transforms()[0].child_frame_id(), "robot_0/camera_color_optical_frame");
}

TEST(Ros2Mirrors, MarkersAreLatchedForALateRviz) {
  auto pub = test::TestParticipant("memory", true);
  ASSERT_TRUE(pub);
  Counters counters;
  std::string error;
  auto mirror = MemoryMirror::Create(*pub, &counters, &error);
  ASSERT_TRUE(mirror) << error;
  auto sub = test::TestParticipant("rviz", true);
  ASSERT_TRUE(sub);
  Inbox<RosMarkers> markers;
  auto reader = dds::Reader<visualization_msgs::msg::dds_::MarkerArray_PubSubType>::Create(
      *sub, dds::topics::kRosMarkers, [&](const RosMarkers& m) { markers.Push(m); }, &error);
  ASSERT_TRUE(reader && reader->WaitForMatched(1, 10s)) << error;
  // The mirror writes only while read, so its writer's side of the match must be in too (under
  // load it came after the reader's, and the one state below went to no one).
  ASSERT_TRUE(mirror->WaitForReaders(1, 10s));
  msg::MemoryState s;
  s.robot_id("robot_0");
  msg::Entity e;
  e.id(3);
  e.name("mug_3");
  s.entities().push_back(e);
  mirror->OnState(s);
  ASSERT_TRUE(markers.WaitForCount(1));
  EXPECT_EQ(markers.Items()[0].markers().size(), 4u);  // two DELETEALLs, a sphere and its label
  // RViz started afterwards still gets the current set (transient local, keep last 1).
  Inbox<RosMarkers> late;
  auto late_reader = dds::Reader<visualization_msgs::msg::dds_::MarkerArray_PubSubType>::Create(
      *sub, dds::topics::kRosMarkers, [&](const RosMarkers& m) { late.Push(m); }, &error);
  ASSERT_TRUE(late_reader) << error;
  ASSERT_TRUE(late.WaitForCount(1));
  EXPECT_EQ(late.Items()[0].markers()[2].text(), "");
  EXPECT_EQ(late.Items()[0].markers()[3].text(), "mug_3");
}

}  // namespace
}  // namespace mnemo::ros2
