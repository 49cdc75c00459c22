// The detector service's core, without DDS: household labels, masks from depth, a user's ONNX
// model through OpenCV DNN, and the missing-file errors of the CenterNet runner.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "centernet_detector.h"
#include "core/mask_runs.h"
#include "depth_mask.h"
#include "labels.h"
#include "onnx_detector.h"
#include "test_support.h"

namespace mnemo::detector {
namespace {

TEST(Labels, CocoClassesBecomeHouseholdTypesAndTheRestIsDropped) {
  EXPECT_EQ(HouseholdType("couch").value_or(""), "Sofa");
  EXPECT_EQ(HouseholdType("tv").value_or(""), "Television");
  EXPECT_EQ(HouseholdType("potted plant").value_or(""), "HousePlant");
  EXPECT_EQ(HouseholdType("refrigerator").value_or(""), "Fridge");
  EXPECT_EQ(HouseholdType("dining table").value_or(""), "DiningTable");
  EXPECT_FALSE(HouseholdType("person"));
  EXPECT_FALSE(HouseholdType("giraffe"));
  EXPECT_FALSE(HouseholdType("not a class"));
}

// A box over an object 1 m away in front of a wall 3 m away: the mask is the object's pixels.
TEST(DepthMask, TheMaskIsTheNearestLayerThatCoversTheBoxCentre) {
  const int w = 40, h = 30;
  std::vector<uint16_t> depth(w * h, 3000);  // wall, mm
  for (int v = 8; v < 24; ++v) {
    for (int u = 12; u < 28; ++u) depth[v * w + u] = 1000 + (u % 3);  // the object, a little noise
  }
  depth[10 * w + 15] = 0;  // a hole: invalid depth is never inside
  const PixelBox box{8, 4, 31, 27};
  const auto runs = DepthMask(depth.data(), w, h, 0.001, box, {});
  ASSERT_FALSE(runs.empty());
  int inside = 0, object = 0;
  DecodeMaskRuns(runs, box, [&](int u, int v) {
    ++inside;
    object += depth[v * w + u] < 2000;
  });
  EXPECT_EQ(inside, 16 * 16 - 1);
  EXPECT_EQ(object, inside);
  // No depth at the box's centre: no mask (the whole box stands for the object).
  std::vector<uint16_t> none(w * h, 0);
  EXPECT_TRUE(DepthMask(none.data(), w, h, 0.001, box, {}).empty());
}

std::string TinyOnnx() {
  const std::string out = test::TempDir("onnx") + "/tiny.onnx";
  const std::string cmd = "/usr/bin/python3 " + test::SourcePath("tests/services/detector/make_tiny_onnx.py") + " " + out;
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd << " (needs Debian's python3-onnx)";
  return out;
}

std::string ClassesFile() {
  const std::string path = test::TempDir("onnx_classes") + "/classes.txt";
  std::ofstream(path) << "chair\ncup\n";
  return path;
}

TEST(Onnx, AUsersModelRunsAndItsBoxesComeBackInFramePixels) {
  OnnxDetectorOptions o;
  o.model = TinyOnnx();
  o.classes = ClassesFile();
  o.input_width = 64;
  o.input_height = 64;
  std::string error;
  auto d = OnnxDetector::Load(o, &error);
  ASSERT_TRUE(d) << error;
  EXPECT_EQ(d->Name(), "onnx:tiny.onnx");
  // A 128x96 frame of brightness 153 (0.6): the model's input is stretched 2x and 1.5x.
  std::vector<uint8_t> bright(128 * 96 * 3, 153);
  std::vector<Detection> found;
  ASSERT_TRUE(d->Detect({128, 96, bright.data()}, &found, &error)) << error;
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].label, "cup");  // 0.9 first
  EXPECT_NEAR(found[0].score, 0.9, 1e-4);
  EXPECT_EQ(found[0].u_min, 8);   // centre 8 -> 16, width 8 -> 16
  EXPECT_EQ(found[0].u_max, 24);
  EXPECT_EQ(found[0].v_min, 6);   // centre 8 -> 12, height 8 -> 12
  EXPECT_EQ(found[0].v_max, 18);
  EXPECT_EQ(found[1].label, "chair");
  EXPECT_NEAR(found[1].score, 0.6, 1e-3);
  EXPECT_EQ(found[1].u_min, 48);
  EXPECT_EQ(found[1].v_max, 60);
  // A darker frame (0.2): the chair's score falls under the threshold. The model saw the frame.
  std::vector<uint8_t> dark(128 * 96 * 3, 51);
  ASSERT_TRUE(d->Detect({128, 96, dark.data()}, &found, &error)) << error;
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].label, "cup");
}

TEST(Onnx, AMissingOrBadModelOrClassFileIsAnErrorNamingIt) {
  OnnxDetectorOptions o;
  o.model = "/nonexistent/model.onnx";
  o.classes = ClassesFile();
  std::string error;
  EXPECT_FALSE(OnnxDetector::Load(o, &error));
  EXPECT_NE(error.find("/nonexistent/model.onnx: no such file"), std::string::npos) << error;
  const std::string junk = test::TempDir("onnx_junk") + "/junk.onnx";
  std::ofstream(junk) << "not a model";
  o.model = junk;
  EXPECT_FALSE(OnnxDetector::Load(o, &error));
  EXPECT_NE(error.find(junk + ": "), std::string::npos) << error;
  o.model = TinyOnnx();
  o.classes = "/nonexistent/classes.txt";
  EXPECT_FALSE(OnnxDetector::Load(o, &error));
  EXPECT_NE(error.find("/nonexistent/classes.txt: cannot open"), std::string::npos) << error;
  // Three classes for a model with two: its output has the wrong number of rows.
  const std::string three = test::TempDir("onnx_three") + "/classes.txt";
  std::ofstream(three) << "a\nb\nc\n";
  o.classes = three;
  o.input_width = o.input_height = 64;
  EXPECT_FALSE(OnnxDetector::Load(o, &error));
  EXPECT_NE(error.find("not 1x7xN"), std::string::npos) << error;
}

TEST(Centernet, AMissingRunnerNodeOrModelIsAClearErrorNotAHang) {
  CenternetDetectorOptions o;
  std::string error;
  o.node = "/nonexistent/node";
  EXPECT_FALSE(CenternetDetector::Start(o, &error));
  EXPECT_NE(error.find("no Node.js '/nonexistent/node'"), std::string::npos) << error;
  o.node = "node";
  o.script = "/nonexistent/detector.js";
  EXPECT_FALSE(CenternetDetector::Start(o, &error));
  EXPECT_NE(error.find("/nonexistent/detector.js: no such file"), std::string::npos) << error;
  // The real runner with a model file that is not one: it says so, naming the file, and exits.
  o.script = test::SourcePath("tools/detector/detector.js");
  const std::string bad = test::TempDir("centernet_bad") + "/model.json";
  std::ofstream(bad) << "{\"not\": \"a model\"}";
  o.model = bad;
  o.startup_timeout = std::chrono::seconds(60);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(CenternetDetector::Start(o, &error));
  EXPECT_NE(error.find(bad + ": not a TF.js graph model"), std::string::npos) << error;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(30)) << "the error must not wait for the timeout";
}

}  // namespace
}  // namespace mnemo::detector
