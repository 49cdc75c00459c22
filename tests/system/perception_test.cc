// Real perception through the real processes: camera_source replays real RGB-D frames
// (tests/data/rgbd/), the detector service runs the packaged COCO CenterNet on them, and the
// memory makes entities of its detections, with no static map.
#include <cmath>
#include <sys/stat.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

using test::Joined;

nlohmann::json Summary(const std::vector<std::string>& lines) {
  const std::string out = Joined(lines);
  const size_t open = out.find("\n{\n"), close = out.find("\n}\n", open);
  if (open == std::string::npos || close == std::string::npos) return nullptr;
  return nlohmann::json::parse(out.substr(open + 1, close - open + 2), nullptr, false);
}

bool Exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}

// The chair of the ICL living room, in view in every one of the 71 frames and seen from several
// sides, becomes one entity (no other Chair entity where it stands), whose centroid stays within
// 10 cm of where it ends after its first three views; the TV on the wall becomes an entity too.
// Every frame is applied with its detections: none lost, none without.
TEST(Perception, ARealChairBecomesOneEntityWhoseCentroidStaysWithin10Cm) {
  const std::string report = test::TempDir("replay_report");
  auto p = test::Start({"mnemo", "run", "--mode", "replay", "--sequence", test::SourcePath("tests/data/rgbd/icl_livingroom1_clean"),
                        "--report", report});
  ASSERT_TRUE(p);
  ASSERT_EQ(p->Wait(300s).value_or(-1), 0) << Joined(p->Lines());
  const auto j = Summary(p->Lines());
  ASSERT_TRUE(j.is_object()) << Joined(p->Lines());
  EXPECT_EQ(j["frames"]["published"], 71);
  EXPECT_EQ(j["frames"]["applied_with_detections"], 71);
  EXPECT_EQ(j["frames"]["without_detections"], 0);
  EXPECT_EQ(j["frames"]["lost"], 0);
  const nlohmann::json* chair = nullptr;
  for (const auto& e : j["memory"]["entities"]) {
    if (e["category"] == "Chair" && (!chair || e["views"].get<int>() > (*chair)["views"].get<int>())) chair = &e;
  }
  ASSERT_TRUE(chair) << j.dump(2);
  EXPECT_GE((*chair)["views"].get<int>(), 20) << chair->dump();
  EXPECT_LE((*chair)["centroid_spread_cm"]["max_after_3_views"].get<double>(), 10.0) << chair->dump();
  auto at = [](const nlohmann::json& e) {
    return std::vector<double>{e["centroid_m"][0].get<double>(), e["centroid_m"][1].get<double>(), e["centroid_m"][2].get<double>()};
  };
  const auto c = at(*chair);
  int tvs = 0;
  for (const auto& e : j["memory"]["entities"]) {
    tvs += e["category"] == "Television";
    if (&e == chair || e["category"] != "Chair") continue;
    const auto o = at(e);
    EXPECT_GT(std::hypot(o[0] - c[0], o[1] - c[1], o[2] - c[2]), 0.5) << "a second Chair entity where the chair is: " << e.dump();
  }
  EXPECT_GE(tvs, 1) << j.dump(2);
  EXPECT_GT(j["detector"]["frames_per_s_one_process"].get<double>(), 0.0);
  EXPECT_TRUE(Exists(report + "/map.png"));
  EXPECT_TRUE(Exists(report + "/index.html"));
}

// A detector whose model runner or model is missing stops at start-up with a clear error naming
// the file, exit status 1, and does not hang; a config error is status 2 naming the field.
TEST(Perception, TheDetectorServiceNamesAMissingModelAtStartUp) {
  const std::string domain = std::to_string(test::TestDomain());
  auto script = test::Start({"detector", "--domain", domain, "--set", "centernet.script=/nonexistent/detector.js"});
  ASSERT_TRUE(script);
  EXPECT_EQ(script->Wait(30s).value_or(-1), 1);
  EXPECT_NE(Joined(script->Lines()).find("/nonexistent/detector.js: no such file"), std::string::npos) << Joined(script->Lines());
  auto onnx = test::Start({"detector", "--domain", domain, "--set", "backend=ONNX", "--set", "onnx.model=/nonexistent/m.onnx",
                           "--set", "onnx.classes=/nonexistent/c.txt"});
  ASSERT_TRUE(onnx);
  EXPECT_EQ(onnx->Wait(30s).value_or(-1), 1);
  EXPECT_NE(Joined(onnx->Lines()).find("/nonexistent/c.txt: cannot open"), std::string::npos) << Joined(onnx->Lines());
  auto config = test::Start({"detector", "--domain", domain, "--set", "backend=ONNX"});
  ASSERT_TRUE(config);
  EXPECT_EQ(config->Wait(30s).value_or(-1), 2);
  EXPECT_NE(Joined(config->Lines()).find("onnx.model"), std::string::npos) << Joined(config->Lines());
}

}  // namespace
}  // namespace mnemo
