#include "memory_config.h"

#include <sys/stat.h>

#include "core/robot_set.h"
#include "llm/chat_client.h"
#include "mnemo/records/likelihood.pb.h"
#include "planning/likelihood.h"

namespace mnemo::memory {

bool ValidateConfig(const config::MemoryConfig& c, const ConfigLoader& loader, ConfigError* error) {
  auto fail = [&](const std::string& f, const std::string& why) {
    *error = loader.ErrorAt(c, f, why);
    return false;
  };
  if (c.save_every_frames() < 1) return fail("save_every_frames", "must be >= 1");
  if (c.min_sightings() < 1) return fail("min_sightings", "must be >= 1");
  if (c.remove_after_misses() < 1) return fail("remove_after_misses", "must be >= 1");
  if (!(c.association_gate_m() > 0 && c.association_gate_m() <= 2)) return fail("association_gate_m", "must be in (0, 2] metres");
  if (!(c.mask_interior_power() >= 0 && c.mask_interior_power() <= 16)) return fail("mask_interior_power", "must be in [0, 16]");
  if (c.fragment_gap_px() > 64) return fail("fragment_gap_px", "must be <= 64 pixels (negative: off)");
  if (!(c.fragment_gate_m() >= 0 && c.fragment_gate_m() <= 2)) return fail("fragment_gate_m", "must be in [0, 2] metres");
  if (!(c.label_score_power() >= 0 && c.label_score_power() <= 8)) return fail("label_score_power", "must be in [0, 8]");
  if (!(c.min_valid_depth_share() >= 0 && c.min_valid_depth_share() <= 1)) return fail("min_valid_depth_share", "must be in [0, 1]");
  if (!(c.merge_gate_m() >= 0 && c.merge_gate_m() <= 2)) return fail("merge_gate_m", "must be in [0, 2] metres (0: off)");
  if (c.merge_codetected_frames() < 1) return fail("merge_codetected_frames", "must be >= 1");
  if (c.max_queued_frames() < 1 || c.max_queued_frames() > 256) return fail("max_queued_frames", "must be in [1, 256]");
  if (c.max_robots() < 1 || c.max_robots() > 10000) return fail("max_robots", "must be in [1, 10000]");
  if (!(c.detections_wait_s() > 0 && c.detections_wait_s() <= 60)) return fail("detections_wait_s", "must be in (0, 60] seconds");
  if (!(c.moved_extent_share() >= 0 && c.moved_extent_share() <= 2)) return fail("moved_extent_share", "must be in [0, 2]");
  if (!(c.gone_gate() > 0 && c.gone_gate() <= 1)) return fail("gone_gate", "must be in (0, 1]");
  if (!c.perception_file().empty()) {
    std::string why;
    if (!LoadLabelModel(c.perception_file(), &why)) return fail("perception_file", why);
  }
  {
    RobotSet robots;
    std::string bad;
    if (!robots.Parse(c.robots(), &bad)) return fail("robots", bad);
  }
  if (c.proposer() != "geometric" && c.proposer() != "vlm") return fail("proposer", "must be geometric or vlm");
  if (c.vlm_every_frames() < 1) return fail("vlm_every_frames", "must be >= 1");
  if (c.proposer() == "vlm") {
    if (!c.has_vlm() || c.vlm().endpoint().empty()) return fail("proposer", "vlm needs vlm { endpoint: ... model: ... }");
    llm::ClientOptions o;
    std::string field, why;
    if (!llm::OptionsFromConfig(c.vlm(), &o, &field, &why)) return fail("vlm." + field, why);
  }
  if (!c.state_dir().empty()) {
    struct stat st;
    if (stat(c.state_dir().c_str(), &st) != 0 && mkdir(c.state_dir().c_str(), 0755) != 0) {
      return fail("state_dir", "cannot create directory '" + c.state_dir() + "'");
    }
  }
  return true;
}

ProposerOptions ProposerOptionsFrom(const config::MemoryConfig& c) {
  ProposerOptions po;
  po.min_sightings = c.min_sightings();
  po.remove_after_misses = c.remove_after_misses();
  po.refine_centroids = c.refine_centroids();
  po.association_gate_m = c.association_gate_m();
  po.mask_interior_power = c.mask_interior_power();
  po.fragment_gap_px = c.fragment_gap_px();
  po.fragment_gate_m = c.fragment_gate_m();
  po.label_score_power = c.label_score_power();
  po.whole_views_place = c.whole_views_place();
  po.min_valid_depth_share = c.min_valid_depth_share();
  po.merge_gate_m = c.merge_gate_m();
  po.merge_codetected_frames = c.merge_codetected_frames();
  po.moved_extent_share = c.moved_extent_share();
  po.gone_gate = c.gone_gate();
  return po;
}

std::shared_ptr<const planning::LabelModel> LoadLabelModel(const std::string& path, std::string* error) {
  records::LikelihoodModel model;
  planning::LearnedLikelihood policy;
  if (!planning::LoadPolicyText(path, &model, &policy, error)) return nullptr;
  return std::make_shared<const planning::LabelModel>(policy.labels());
}

DetectionJoinOptions DetectionJoinOptionsFrom(const config::MemoryConfig& c) {
  DetectionJoinOptions jo;
  jo.wait_s = c.detections_wait_s();
  return jo;
}

VlmOptions VlmOptionsFrom(const config::MemoryConfig& c) {
  VlmOptions vo;
  vo.send_detections = c.vlm_send_detections();
  vo.every_frames = c.vlm_every_frames();
  vo.refine_centroids = c.refine_centroids();
  return vo;
}

}  // namespace mnemo::memory
