// Detections on their own topic: the label image the proposer reads, and the join with frames.
#include "detections.h"

#include "core/mask_runs.h"

#include <gtest/gtest.h>

namespace mnemo::memory {
namespace {

TEST(LabelImage, RunsPaintTheirPixelsAndTheSmallerBoxWinsWhereTwoOverlap) {
  // A 3x2 box at (1,1): runs "outside 1, inside 4, outside 1" over its 6 pixels.
  BoxDetection cup{"Cup", 0.9f, 1, 1, 3, 2, {1, 4, 1}};
  BoxDetection table{"DiningTable", 0.6f, 0, 0, 5, 3, {}};  // no runs: the whole box
  std::vector<uint16_t> mask;
  std::vector<DetectionView> views;
  std::string error;
  ASSERT_TRUE(ToLabelImage({cup, table}, 6, 4, &mask, &views, &error)) << error;
  ASSERT_EQ(views.size(), 2u);
  EXPECT_EQ(views[0].label, "DiningTable");  // the larger box first
  EXPECT_EQ(views[1].label, "Cup");
  const uint16_t t = views[0].mask_value, c = views[1].mask_value;
  // Row 1 of the cup's box: u=1 outside (the table's), u=2,3 inside; row 2: u=1,2 inside, u=3 out.
  EXPECT_EQ(mask[1 * 6 + 1], t);
  EXPECT_EQ(mask[1 * 6 + 2], c);
  EXPECT_EQ(mask[1 * 6 + 3], c);
  EXPECT_EQ(mask[2 * 6 + 1], c);
  EXPECT_EQ(mask[2 * 6 + 2], c);
  EXPECT_EQ(mask[2 * 6 + 3], t);
  EXPECT_EQ(mask[0], t);
  EXPECT_EQ(mask[3 * 6 + 5], t);
}

TEST(LabelImage, RefusesABoxOffTheImageAndRunsThatDoNotCoverTheBox) {
  std::vector<uint16_t> mask;
  std::vector<DetectionView> views;
  std::string error;
  EXPECT_FALSE(ToLabelImage({{"Cup", 1, 0, 0, 6, 1, {}}}, 6, 4, &mask, &views, &error));
  EXPECT_NE(error.find("off the 6x4 image"), std::string::npos) << error;
  EXPECT_FALSE(ToLabelImage({{"Cup", 1, 0, 0, 1, 1, {1, 2}}}, 6, 4, &mask, &views, &error));
  EXPECT_NE(error.find("cover 3 of the box's 4 pixels"), std::string::npos) << error;
}

TEST(LabelImage, EncodedRunsDecodeToTheSameMask) {
  const int w = 5;
  std::vector<uint8_t> inside = {0, 1, 1, 0, 0,  //
                                 1, 1, 0, 0, 1,  //
                                 0, 0, 0, 1, 1};
  const auto runs = EncodeMaskRuns(inside, w, {0, 0, 4, 2});
  EXPECT_EQ(runs, (std::vector<uint32_t>{1, 2, 2, 2, 2, 1, 3, 2}));
  std::vector<uint16_t> mask;
  std::vector<DetectionView> views;
  std::string error;
  ASSERT_TRUE(ToLabelImage({{"Chair", 1, 0, 0, 4, 2, runs}}, w, 3, &mask, &views, &error)) << error;
  for (size_t i = 0; i < inside.size(); ++i) EXPECT_EQ(mask[i] != 0, inside[i] != 0) << i;
  // A mask whose first pixel is inside starts with an empty outside run.
  EXPECT_EQ(EncodeMaskRuns({1, 1, 0}, 3, {0, 0, 2, 0}), (std::vector<uint32_t>{0, 2, 1}));
}

using Join = DetectionJoin<int, std::string>;

TEST(DetectionJoin, PairsByFrameSeqWhicheverComesFirst) {
  Join join;
  join.AddFrame(1, 10, 0.0);
  join.AddDetections(2, "d2", 0.0);  // frame 2's detections before frame 2
  auto out = join.Take(0.1);
  ASSERT_EQ(out.size(), 1u);  // frame 1 is given up: a later frame's detections came
  EXPECT_EQ(out[0].frame, 10);
  EXPECT_FALSE(out[0].detections);
  join.AddFrame(2, 20, 0.2);
  out = join.Take(0.2);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].frame, 20);
  EXPECT_EQ(out[0].detections.value_or(""), "d2");
  EXPECT_EQ(join.frames_without_detections(), 1u);
  EXPECT_EQ(join.detections_without_frame(), 0u);
}

TEST(DetectionJoin, AFrameWaitsAtMostItsWaitAndLateDetectionsAreCounted) {
  Join join({/*wait_s=*/1.0, 8, 64});
  join.AddFrame(5, 50, 10.0);
  EXPECT_TRUE(join.Take(10.5).empty());  // still waiting
  EXPECT_NEAR(join.NextDeadline(10.5).value_or(-1), 0.5, 1e-9);
  auto out = join.Take(11.0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_FALSE(out[0].detections);
  join.AddDetections(5, "late", 11.1);  // its frame went out without them
  EXPECT_EQ(join.detections_without_frame(), 1u);
  join.AddFrame(4, 40, 11.2);  // older than one already out: never applied out of order
  EXPECT_TRUE(join.Take(20.0).empty());
}

TEST(DetectionJoin, FramesComeOutInSeqOrderAndTooManyWaitingGiveUpTheOldest) {
  Join join({1.0, /*max_waiting_frames=*/2, 64});
  join.AddFrame(3, 30, 0.0);
  join.AddFrame(1, 10, 0.0);
  join.AddFrame(2, 20, 0.0);
  join.AddDetections(2, "d2", 0.0);
  join.AddDetections(3, "d3", 0.0);
  const auto out = join.Take(0.0);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].frame, 10);  // three waiting, at most two: frame 1 gives up
  EXPECT_FALSE(out[0].detections);
  EXPECT_EQ(out[1].detections.value_or(""), "d2");
  EXPECT_EQ(out[2].detections.value_or(""), "d3");
}

TEST(DetectionJoin, AResetForgetsWhatWaited) {
  Join join;
  join.AddFrame(7, 70, 0.0);
  join.AddDetections(9, "d9", 0.0);
  join.Reset();
  join.AddFrame(1, 11, 1.0);  // a new episode starts again at a low seq
  join.AddDetections(1, "d1", 1.0);
  const auto out = join.Take(1.0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].detections.value_or(""), "d1");
}

}  // namespace
}  // namespace mnemo::memory
