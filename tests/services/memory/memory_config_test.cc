// The memory's config: what the service validates and the options it builds from it.
#include "memory_config.h"

#include <fstream>

#include <gtest/gtest.h>

#include "test_support.h"

namespace mnemo::memory {
namespace {

TEST(MemoryConfig, TheDefaultsAreValidAndAreTheProposersOwn) {
  const config::MemoryConfig c;
  ConfigLoader loader;
  ConfigError err;
  EXPECT_TRUE(ValidateConfig(c, loader, &err)) << err.ToString();
  // The proto's defaults and the core's are written in two places; the service and the bench
  // run the proto's, the core's unit tests the struct's. They must be the same options.
  const ProposerOptions from = ProposerOptionsFrom(c), core;
  EXPECT_EQ(from.min_sightings, core.min_sightings);
  EXPECT_EQ(from.remove_after_misses, core.remove_after_misses);
  EXPECT_EQ(from.refine_centroids, core.refine_centroids);
  EXPECT_EQ(from.association_gate_m, core.association_gate_m);
  EXPECT_EQ(from.mask_interior_power, core.mask_interior_power);
  EXPECT_EQ(from.fragment_gap_px, core.fragment_gap_px);
  EXPECT_EQ(from.fragment_gate_m, core.fragment_gate_m);
  EXPECT_EQ(from.label_score_power, core.label_score_power);
  EXPECT_EQ(from.whole_views_place, core.whole_views_place);
  EXPECT_EQ(from.min_valid_depth_share, core.min_valid_depth_share);
  EXPECT_EQ(from.merge_gate_m, core.merge_gate_m);
  EXPECT_EQ(from.merge_codetected_frames, core.merge_codetected_frames);
  EXPECT_EQ(from.moved_extent_share, core.moved_extent_share);
  EXPECT_EQ(from.gone_gate, core.gone_gate);
  EXPECT_EQ(DetectionJoinOptionsFrom(c).wait_s, DetectionJoinOptions().wait_s);
  EXPECT_EQ(VlmOptionsFrom(c).every_frames, VlmOptions().every_frames);
  EXPECT_EQ(VlmOptionsFrom(c).send_detections, VlmOptions().send_detections);
}

TEST(MemoryConfig, EveryFieldReachesTheOptionOfItsName) {
  config::MemoryConfig c;
  ConfigLoader loader;
  ConfigError err;
  ASSERT_TRUE(test::LoadConfigText("association_gate_m: 0.7\nmask_interior_power: 2\nrefine_centroids: false\n",
                                   {"min_sightings=3", "remove_after_misses=6", "fragment_gap_px=-1", "fragment_gate_m=0.3",
                                    "label_score_power=1", "whole_views_place=false", "min_valid_depth_share=0.25",
                                    "merge_gate_m=0", "merge_codetected_frames=5", "moved_extent_share=0.5",
                                    "detections_wait_s=4", "vlm_every_frames=3", "vlm_send_detections=false", "gone_gate=0.7"},
                                   &c, &loader, &err))
      << err.ToString();
  ASSERT_TRUE(ValidateConfig(c, loader, &err)) << err.ToString();
  const ProposerOptions o = ProposerOptionsFrom(c);
  EXPECT_EQ(o.association_gate_m, 0.7);
  EXPECT_EQ(o.mask_interior_power, 2);
  EXPECT_FALSE(o.refine_centroids);
  EXPECT_EQ(o.min_sightings, 3);
  EXPECT_EQ(o.remove_after_misses, 6);
  EXPECT_EQ(o.fragment_gap_px, -1);
  EXPECT_EQ(o.fragment_gate_m, 0.3);
  EXPECT_EQ(o.label_score_power, 1);
  EXPECT_FALSE(o.whole_views_place);
  EXPECT_EQ(o.min_valid_depth_share, 0.25);
  EXPECT_EQ(o.merge_gate_m, 0);
  EXPECT_EQ(o.merge_codetected_frames, 5);
  EXPECT_EQ(o.moved_extent_share, 0.5);
  EXPECT_EQ(o.gone_gate, 0.7);
  EXPECT_EQ(DetectionJoinOptionsFrom(c).wait_s, 4);
  const VlmOptions v = VlmOptionsFrom(c);
  EXPECT_EQ(v.every_frames, 3);
  EXPECT_FALSE(v.send_detections);
  EXPECT_FALSE(v.refine_centroids);  // one switch for both proposers
}

TEST(MemoryConfig, ABadFieldIsNamedWithTheLineThatSetIt) {
  config::MemoryConfig c;
  ConfigLoader loader;
  ConfigError err;
  ASSERT_TRUE(test::LoadConfigText("min_sightings: 1\nassociation_gate_m: 3\n", {}, &c, &loader, &err)) << err.ToString();
  EXPECT_FALSE(ValidateConfig(c, loader, &err));
  EXPECT_EQ(err.field, "association_gate_m");
  EXPECT_EQ(err.line, 2);
  EXPECT_NE(err.message.find("(0, 2]"), std::string::npos) << err.message;
  // From the command line: no line, the field still named.
  config::MemoryConfig d;
  ConfigLoader l2;
  ASSERT_TRUE(test::LoadConfigText("", {"proposer=vlm"}, &d, &l2, &err));
  EXPECT_FALSE(ValidateConfig(d, l2, &err));
  EXPECT_EQ(err.field, "proposer");
  EXPECT_NE(err.message.find("vlm needs vlm { endpoint"), std::string::npos) << err.message;
  config::MemoryConfig r;
  ConfigLoader l3;
  ASSERT_TRUE(test::LoadConfigText("", {"robots=a,,b"}, &r, &l3, &err));
  EXPECT_FALSE(ValidateConfig(r, l3, &err));
  EXPECT_EQ(err.field, "robots");
}

// perception_file: the policy's text form (what the planner's likelihood_file holds). A file that
// is missing, does not parse or holds a bad label count is refused at start, naming the file.
TEST(MemoryConfig, APerceptionFileIsAPolicyWhoseLabelModelLoadsOrTheFieldIsNamed) {
  const std::string dir = test::TempDir("memory-perception");
  const auto refused = [&](const std::string& text, const std::string& says) {
    const std::string path = dir + "/policy.txt";
    std::ofstream(path, std::ios::trunc) << text;
    config::MemoryConfig c;
    ConfigLoader loader;
    ConfigError err;
    ASSERT_TRUE(test::LoadConfigText("", {"perception_file=" + path}, &c, &loader, &err)) << err.ToString();
    EXPECT_FALSE(ValidateConfig(c, loader, &err)) << text;
    EXPECT_EQ(err.field, "perception_file");
    EXPECT_NE(err.message.find(path), std::string::npos) << err.message;
    EXPECT_NE(err.message.find(says), std::string::npos) << err.message;
  };
  refused("this is not a policy", "not a LikelihoodModel");
  refused("format_version: 1\nperception { format_version: 1 labels { label: \"Cup\" checked: 1 gone: 2 } }\n", "'Cup'");
  const std::string good = dir + "/good.txt";
  std::ofstream(good, std::ios::trunc) << "format_version: 1\nperception { format_version: 1 labels { label: \"Cup\" checked: 4 "
                                          "gone: 1 truth { category: \"Mug\" count: 2 } } }\n";
  std::string error;
  const auto model = LoadLabelModel(good, &error);
  ASSERT_TRUE(model) << error;
  EXPECT_GT(model->TruthShare("Cup", "Mug"), 0);
  EXPECT_FALSE(LoadLabelModel(dir + "/missing.txt", &error));
  EXPECT_NE(error.find("cannot open"), std::string::npos) << error;
}

}  // namespace
}  // namespace mnemo::memory
