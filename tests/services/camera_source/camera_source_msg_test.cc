// camera_source's conversions: a frame, the static map and the judge's truth as they go out.
#include "camera_source_msg.h"

#include <cstring>
#include <optional>

#include <gtest/gtest.h>

namespace mnemo::camera_source {
namespace {

TEST(CameraSourceMsg, AFrameCarriesItsImagesBitForBitAndAtMostTheIdlsDetections) {
  SimOptions o;
  o.home_seed = 3;
  std::optional<SimFrame> frame;
  SimSource sim(o, [&](const SimFrame& f) { frame = f; });
  sim.EmitCurrentView();
  ASSERT_TRUE(frame);
  SimFrame f = *frame;
  f.stamp_ns = 1234567890123456789;
  world::Detection long_label;
  long_label.label = std::string(60, 'x');
  f.detections.assign(130, long_label);
  msg::Frame m;
  const msg::CameraIntrinsics k = IntrinsicsOf(f);
  FillFrame(f, "robot_0", "e1", StampOf(f), k, &m);
  EXPECT_EQ(m.stamp().sec(), 1234567890);
  EXPECT_EQ(m.stamp().nanosec(), 123456789u);
  EXPECT_EQ(m.intrinsics().width(), 320u);
  EXPECT_DOUBLE_EQ(m.intrinsics().depth_scale(), 0.001);  // depth in millimetres
  ASSERT_EQ(m.color().size(), f.image.rgb.size());
  EXPECT_EQ(std::memcmp(m.color().data(), f.image.rgb.data(), m.color().size()), 0);
  ASSERT_EQ(m.depth().size(), f.image.depth_mm.size() * 2);
  EXPECT_EQ(std::memcmp(m.depth().data(), f.image.depth_mm.data(), m.depth().size()), 0);
  EXPECT_EQ(m.detections().size(), 128u);           // the IDL's bound
  EXPECT_EQ(m.detections()[0].label().size(), 47u);  // a label's
  // The buffers are reused: a smaller frame after a larger one leaves nothing of it behind.
  f.detections.clear();
  FillFrame(f, "robot_0", "e1", StampOf(f), k, &m);
  EXPECT_TRUE(m.detections().empty());
  msg::CompressedFrame c;
  std::string error;
  ASSERT_TRUE(CompressFrame(f, "robot_0", "e1", StampOf(f), k, 90, &c, &error)) << error;
  EXPECT_FALSE(c.color().empty());
  EXPECT_FALSE(c.depth().empty());
  // The compressed frame names its mask's values with the same boxes (a reader off the robot, and
  // mnemo export's EPM prompts, read them).
  world::Detection mug;
  mug.label = "Mug";
  mug.score = 0.8f;
  mug.u_min = 10, mug.v_min = 20, mug.u_max = 30, mug.v_max = 40, mug.mask_value = 1;
  f.detections.assign(2, mug);
  f.detections[1].mask_value = 2;
  ASSERT_TRUE(CompressFrame(f, "robot_0", "e1", StampOf(f), k, 90, &c, &error)) << error;
  FillFrame(f, "robot_0", "e1", StampOf(f), k, &m);
  EXPECT_EQ(c.detections(), m.detections());
}

TEST(CameraSourceMsg, TheStaticMapIsTheHomesAndTheTruthItsObjects) {
  SimOptions o;
  o.home_seed = 5;
  SimSource sim(o, [](const SimFrame&) {});
  const auto& home = sim.home();
  const msg::StaticMap m = StaticMapOf(sim.world(), "robot_0", "e1");
  EXPECT_EQ(m.home_seed(), 5u);
  ASSERT_EQ(m.rooms().size(), home.rooms.size());
  ASSERT_EQ(m.furniture().size(), home.furniture.size());
  EXPECT_EQ(m.furniture()[0].room_id(), home.rooms[home.furniture[0].room].id);
  ASSERT_EQ(m.grid().cells().size(), home.grid.cells().size());
  for (size_t i = 0; i < home.grid.cells().size(); ++i) {
    ASSERT_EQ(m.grid().cells()[i], home.grid.cells()[i] ? 100 : 0) << "cell " << i;  // ROS occupancy values
  }
  const msg::GroundTruth g = GroundTruthOf(sim, "robot_0", "e1", 7);
  EXPECT_EQ(g.frame_seq(), 7u);
  ASSERT_EQ(g.objects().size(), home.objects.size());
  EXPECT_EQ(g.objects()[0].id(), home.objects[0].id);
  const msg::RobotState s = RobotStateOf(sim.world(), "robot_0", "e1", 7);
  EXPECT_EQ(s.last_frame_seq(), 7u);
  EXPECT_TRUE(s.held_object().empty());
}

}  // namespace
}  // namespace mnemo::camera_source
