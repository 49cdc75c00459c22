#include "tum_replay.h"

#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "frame_codec.h"
#include "test_support.h"

namespace mnemo::camera_source {
namespace {

// A three-frame TUM folder: colour at 30 Hz, depth 5 ms later, poses at 100 Hz.
std::string MakeSequence(const std::string& name) {
  const std::string dir = test::TempDir(name);
  mkdir((dir + "/rgb").c_str(), 0777);
  mkdir((dir + "/depth").c_str(), 0777);
  std::ofstream rgb(dir + "/rgb.txt"), depth(dir + "/depth.txt"), gt(dir + "/groundtruth.txt");
  rgb << "# color images\n# file: 'test'\n# timestamp filename\n";
  depth << "# depth maps\n";
  gt << "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
  for (int k = 0; k < 3; ++k) {
    const double t = 100.0 + k / 30.0;
    const std::string c = "rgb/" + std::to_string(k) + ".png", d = "depth/" + std::to_string(k) + ".png";
    cv::imwrite(dir + "/" + c, cv::Mat(48, 64, CV_8UC3, cv::Scalar(10 * k, 20, 30)));
    cv::imwrite(dir + "/" + d, cv::Mat(48, 64, CV_16UC1, cv::Scalar(5000 + k)));
    rgb << std::fixed << t << " " << c << "\n";
    depth << std::fixed << t + 0.005 << " " << d << "\n";
  }
  for (int k = 0; k < 12; ++k) gt << std::fixed << 100.0 + k / 100.0 << " " << k * 0.01 << " 0 1.5 0 0 0 1\n";
  return dir;
}

TEST(TumReplay, AssociatesColourDepthAndPose) {
  const std::string dir = MakeSequence("tum-ok");
  TumSequence seq;
  std::string error;
  ASSERT_TRUE(LoadTumSequence(dir, 0.02, &seq, &error)) << error;
  ASSERT_EQ(seq.entries.size(), 3u);
  EXPECT_NEAR(seq.entries[1].world_T_camera.translation().x(), 0.03, 1e-9);  // pose at t=100.03
  TumImages img;
  ASSERT_TRUE(LoadTumImages(seq.entries[2], &img, &error)) << error;
  EXPECT_EQ(img.width, 64);
  EXPECT_EQ(img.depth[0], 5002);
  // BGR (10k, 20, 30) on disk is RGB (30, 20, 10k) in memory; k = 2.
  EXPECT_EQ(img.rgb[0], 30);
  EXPECT_EQ(img.rgb[2], 20);
}

// A folder's camera.json says which camera recorded it; a bad one is an error naming the file.
TEST(TumReplay, CameraJsonGivesTheIntrinsicsAndDepthUnits) {
  const std::string dir = MakeSequence("tum-camera");
  TumSequence seq;
  std::string error;
  ASSERT_TRUE(LoadTumSequence(dir, 0.02, &seq, &error)) << error;
  EXPECT_FALSE(seq.camera);
  std::ofstream(dir + "/camera.json") << R"({"fx": 525, "fy": 526, "cx": 319.5, "cy": 239.5, "depth_units_per_m": 1000})";
  ASSERT_TRUE(LoadTumSequence(dir, 0.02, &seq, &error)) << error;
  ASSERT_TRUE(seq.camera);
  EXPECT_DOUBLE_EQ(seq.camera->fy, 526);
  EXPECT_DOUBLE_EQ(seq.camera->depth_units_per_m, 1000);
  std::ofstream(dir + "/camera.json") << R"({"fx": 525, "fy": -1, "cx": 319.5, "cy": 239.5, "depth_units_per_m": 1000})";
  EXPECT_FALSE(LoadTumSequence(dir, 0.02, &seq, &error));
  EXPECT_NE(error.find("camera.json: needs a positive number \"fy\""), std::string::npos) << error;
}

TEST(TumReplay, MalformedFolderErrorsNameFileAndLine) {
  TumSequence seq;
  std::string error;
  EXPECT_FALSE(LoadTumSequence("/nonexistent/tum", 0.02, &seq, &error));
  EXPECT_NE(error.find("/nonexistent/tum/rgb.txt"), std::string::npos);

  std::string dir = MakeSequence("tum-badline");
  std::ofstream(dir + "/rgb.txt", std::ios::app) << "not-a-number rgb/x.png\n";
  EXPECT_FALSE(LoadTumSequence(dir, 0.02, &seq, &error));
  EXPECT_NE(error.find("rgb.txt:7:"), std::string::npos) << error;

  dir = MakeSequence("tum-nan");
  std::ofstream(dir + "/groundtruth.txt", std::ios::app) << "100.5 nan 0 0 0 0 0 1\n";
  EXPECT_FALSE(LoadTumSequence(dir, 0.02, &seq, &error));
  EXPECT_NE(error.find("groundtruth.txt:15: non-finite"), std::string::npos) << error;

  dir = MakeSequence("tum-quat");
  std::ofstream(dir + "/groundtruth.txt", std::ios::app) << "100.5 0 0 0 0 0 0 3\n";
  EXPECT_FALSE(LoadTumSequence(dir, 0.02, &seq, &error));
  EXPECT_NE(error.find("not unit"), std::string::npos) << error;

  dir = MakeSequence("tum-far");
  EXPECT_FALSE(LoadTumSequence(dir, 0.001, &seq, &error));  // depth is 5 ms off
  EXPECT_NE(error.find("no colour frame"), std::string::npos) << error;
}

TEST(TumReplay, WrongImageKindIsAnError) {
  const std::string dir = MakeSequence("tum-kind");
  cv::imwrite(dir + "/depth/1.png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(3)));
  TumSequence seq;
  std::string error;
  ASSERT_TRUE(LoadTumSequence(dir, 0.02, &seq, &error));
  TumImages img;
  EXPECT_FALSE(LoadTumImages(seq.entries[1], &img, &error));
  EXPECT_NE(error.find("depth/1.png"), std::string::npos) << error;
}

TEST(FrameCodec, PngIsLosslessAndJpegClose) {
  std::vector<uint16_t> depth(64 * 48);
  for (size_t i = 0; i < depth.size(); ++i) depth[i] = static_cast<uint16_t>(400 + i * 3);
  std::vector<uint8_t> png, jpg, rgb(64 * 48 * 3, 128);
  std::string error;
  ASSERT_TRUE(EncodePng16(depth.data(), 64, 48, &png, &error)) << error;
  int w, h;
  std::vector<uint16_t> back;
  ASSERT_TRUE(DecodePng16(png, &w, &h, &back, &error)) << error;
  EXPECT_EQ(back, depth);
  ASSERT_TRUE(EncodeJpeg(rgb.data(), 64, 48, 90, &jpg, &error)) << error;
  EXPECT_LT(jpg.size(), rgb.size());
  std::vector<uint8_t> rgb_back;
  ASSERT_TRUE(DecodeJpeg(jpg, &w, &h, &rgb_back, &error));
  EXPECT_NEAR(rgb_back[100], 128, 3);
  EXPECT_FALSE(DecodePng16({1, 2, 3}, &w, &h, &back, &error));
}

}  // namespace
}  // namespace mnemo::camera_source
