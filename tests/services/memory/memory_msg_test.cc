// The memory's conversions: what it reads of the static map and the detector, and what it
// publishes of itself.
#include "memory_msg.h"

#include <cmath>

#include <gtest/gtest.h>

#include "dds/convert.h"

namespace mnemo::memory {
namespace {

msg::Furniture Box(const std::string& id, const Eigen::Vector3d& center, const Eigen::Vector3d& size) {
  msg::Furniture f;
  f.id(id);
  f.type("CounterTop");
  f.room_id("room_0");
  f.center(dds::ToMsg(center));
  f.size(dds::ToMsg(size));
  return f;
}

TEST(MemoryMsg, TheStaticMapsFurnitureIsBoxesAndABadBoxIsNamed) {
  msg::StaticMap m;
  m.furniture({Box("counter_1", {1, 2, 0.45}, {1.2, 0.6, 0.9})});
  std::vector<Furniture> out;
  std::string why;
  ASSERT_TRUE(FurnitureOf(m, &out, &why)) << why;
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].box.min().isApprox(Eigen::Vector3d(0.4, 1.7, 0)));
  EXPECT_TRUE(out[0].box.max().isApprox(Eigen::Vector3d(1.6, 2.3, 0.9)));
  m.furniture().push_back(Box("shelf_2", {0, 0, 0}, {1, -1, 1}));
  EXPECT_FALSE(FurnitureOf(m, &out, &why));
  EXPECT_NE(why.find("shelf_2"), std::string::npos) << why;
  m.furniture().back() = Box("shelf_2", {NAN, 0, 0}, {1, 1, 1});
  EXPECT_FALSE(FurnitureOf(m, &out, &why));
}

TEST(MemoryMsg, DetectionsOfAnotherImageSizeAreRefused) {
  msg::Detections d;
  d.width(320);
  d.height(240);
  msg::CameraIntrinsics k;
  k.width(640);
  k.height(480);
  std::vector<uint16_t> mask;
  std::vector<DetectionView> views;
  std::string why;
  EXPECT_FALSE(LabelImageOf(d, k, &mask, &views, &why));
  EXPECT_NE(why.find("320x240 image for a 640x480 frame"), std::string::npos) << why;
  k.width(320);
  k.height(240);
  EXPECT_TRUE(LabelImageOf(d, k, &mask, &views, &why)) << why;
  EXPECT_EQ(mask.size(), 320u * 240u);
  EXPECT_TRUE(views.empty());
}

TEST(MemoryMsg, TheStateIsEveryEntityWithItsVersionAndTheStepItFollows) {
  Memory memory;
  memory.Reset({{"counter_1", "CounterTop", "room_0", Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)),
                 false, false}});
  msg::Time stamp;
  stamp.sec(5);
  const msg::MemoryState s = StateOf("robot_0", "e1", 12, "a3", memory, stamp);
  EXPECT_EQ(s.frame_seq(), 12u);
  EXPECT_EQ(s.last_action_id(), "a3");
  EXPECT_EQ(s.version(), memory.version());
  ASSERT_EQ(s.entities().size(), memory.entities().size());
  EXPECT_TRUE(s.entities()[0].is_static());
  EXPECT_EQ(s.entities()[0].name(), "counter_1");
  const msg::MemoryUpdate none = UpdateOf("robot_0", "e1", 12, memory, {}, "No updates");
  EXPECT_TRUE(none.ops().empty());
  EXPECT_EQ(none.text(), "No updates");
}

}  // namespace
}  // namespace mnemo::memory
