// camera_source's config: what it validates and the simulator options it builds.
#include "camera_source_config.h"

#include <cmath>

#include <gtest/gtest.h>

#include "test_support.h"

namespace mnemo::camera_source {
namespace {

TEST(CameraSourceConfig, TheDefaultsAreValid) {
  const config::CameraSourceConfig c;
  ConfigLoader loader;
  ConfigError err;
  EXPECT_TRUE(ValidateConfig(c, loader, &err)) << err.ToString();
}

TEST(CameraSourceConfig, ADetectorPresetTakesItsOverridesAndTheRestReachTheSimulator) {
  config::CameraSourceConfig c;
  ConfigLoader loader;
  ConfigError err;
  ASSERT_TRUE(test::LoadConfigText("sim {\n  detector: \"faulty\"\n  detector_params { miss_near: 0.2 confusion: 0.15 }\n}\n",
                                   {"sim.home_seed=17", "sim.width=320", "sim.height=240", "sim.person_rate=0.25",
                                    "sim.localisation.sigma_yaw_deg=2", "sim.pick_radius_m=0.4"},
                                   &c, &loader, &err))
      << err.ToString();
  ASSERT_TRUE(ValidateConfig(c, loader, &err)) << err.ToString();
  const SimOptions o = SimOptionsFrom(c);
  world::DetectorOptions faulty;
  ASSERT_TRUE(world::DetectorOptions::Preset("faulty", &faulty));
  EXPECT_EQ(o.detector.miss_near, 0.2);   // overridden
  EXPECT_EQ(o.detector.confusion, 0.15);  // overridden
  EXPECT_EQ(o.detector.miss_far, faulty.miss_far);  // the preset's
  EXPECT_EQ(o.detector.faults, faulty.faults);
  EXPECT_EQ(o.home_seed, 17u);
  EXPECT_EQ(o.width, 320);
  EXPECT_EQ(o.height, 240);
  EXPECT_EQ(o.world.person_rate, 0.25);
  EXPECT_NEAR(o.world.localisation.sigma_yaw_rad, 2 * M_PI / 180, 1e-12);  // degrees in the config, radians in the core
  EXPECT_EQ(o.world.pick_radius_m, 0.4);
}

TEST(CameraSourceConfig, ABadFieldIsNamedWithTheLineThatSetIt) {
  config::CameraSourceConfig c;
  ConfigLoader loader;
  ConfigError err;
  ASSERT_TRUE(test::LoadConfigText("sim {\n  width: 320\n  detector_params {\n    confusion: 0.7\n  }\n}\n", {}, &c, &loader, &err))
      << err.ToString();
  EXPECT_FALSE(ValidateConfig(c, loader, &err));
  EXPECT_EQ(err.field, "sim.detector_params.confusion");
  EXPECT_EQ(err.line, 4);
  config::CameraSourceConfig d;
  ConfigLoader l2;
  ASSERT_TRUE(test::LoadConfigText("", {"sim.detector=perfect"}, &d, &l2, &err));
  EXPECT_FALSE(ValidateConfig(d, l2, &err));
  EXPECT_EQ(err.field, "sim.detector");
  EXPECT_EQ(err.file, "--set");
}

}  // namespace
}  // namespace mnemo::camera_source
