#include "camera_source_config.h"

#include <cmath>
#include <tuple>
#include <vector>

namespace mnemo::camera_source {

bool ValidateConfig(const config::CameraSourceConfig& c, const ConfigLoader& loader, ConfigError* error) {
  auto fail = [&](const std::string& field, const std::string& why) {
    *error = loader.ErrorAt(c, field, why);
    return false;
  };
  if (c.robot_id().empty() || c.robot_id().size() > 63) return fail("robot_id", "must be 1 to 63 characters");
  if (c.sim().width() <= 0 || c.sim().width() > 640) return fail("sim.width", "must be in [1, 640]");
  if (c.sim().height() <= 0 || c.sim().height() > 480) return fail("sim.height", "must be in [1, 480]");
  if (!(c.sim().person_rate() >= 0 && c.sim().person_rate() <= 1)) return fail("sim.person_rate", "must be in [0, 1]");
  if (!(c.sim().frame_rate_hz() >= 0)) return fail("sim.frame_rate_hz", "must be >= 0");
  if (!(c.sim().home_perturbation() >= 0)) return fail("sim.home_perturbation", "must be >= 0");
  if (!(c.sim().view_spacing_m() > 0)) return fail("sim.view_spacing_m", "must be > 0");
  world::DetectorOptions preset;
  if (!world::DetectorOptions::Preset(c.sim().detector(), &preset)) return fail("sim.detector", "must be gt, faulty or hard");
  {
    const auto& d = c.sim().detector_params();
    auto prob = [](double p) { return p >= 0 && p <= 1; };
    if (d.has_min_pixels() && d.min_pixels() < 1) return fail("sim.detector_params.min_pixels", "must be >= 1");
    for (const auto& [name, has, v] : std::vector<std::tuple<const char*, bool, double>>{
             {"miss_near", d.has_miss_near(), d.miss_near()}, {"miss_far", d.has_miss_far(), d.miss_far()},
             {"small_miss", d.has_small_miss(), d.small_miss()}, {"occlusion_miss", d.has_occlusion_miss(), d.occlusion_miss()},
             {"confusion", d.has_confusion(), d.confusion() * 2}, {"bleed_share", d.has_bleed_share(), d.bleed_share()},
             {"fragment_rate", d.has_fragment_rate(), d.fragment_rate()}, {"merge_rate", d.has_merge_rate(), d.merge_rate()},
             {"phantom_rate", d.has_phantom_rate(), d.phantom_rate()}}) {
      if (has && !prob(v)) return fail(std::string("sim.detector_params.") + name, "must be a probability in [0, 1] (confusion: [0, 0.5])");
    }
    if (d.has_near_m() && !(d.near_m() > 0)) return fail("sim.detector_params.near_m", "must be > 0");
    const double near_m = d.has_near_m() ? d.near_m() : preset.near_m;
    if (d.has_far_m() && !(d.far_m() > near_m)) return fail("sim.detector_params.far_m", "must be > near_m");
    if (d.has_viewpoint_cell_m() && !(d.viewpoint_cell_m() > 0)) return fail("sim.detector_params.viewpoint_cell_m", "must be > 0");
    if (d.has_viewpoint_yaw_deg() && !(d.viewpoint_yaw_deg() > 0 && d.viewpoint_yaw_deg() <= 360)) {
      return fail("sim.detector_params.viewpoint_yaw_deg", "must be in (0, 360]");
    }
    if (d.has_bleed_px() && (d.bleed_px() < 0 || d.bleed_px() > 20)) return fail("sim.detector_params.bleed_px", "must be in [0, 20]");
    if (d.has_phantoms_per_room() && !(d.phantoms_per_room() >= 0 && d.phantoms_per_room() <= 10)) {
      return fail("sim.detector_params.phantoms_per_room", "must be in [0, 10]");
    }
    if (d.has_small_px() && !(d.small_px() >= 0)) return fail("sim.detector_params.small_px", "must be >= 0");
    if (d.has_score_noise() && !(d.score_noise() >= 0 && d.score_noise() <= 1)) return fail("sim.detector_params.score_noise", "must be in [0, 1]");
  }
  if (c.sim().frames_in_flight() < 1 || c.sim().frames_in_flight() > 4) {
    return fail("sim.frames_in_flight", "must be in [1, 4] (the frames writer keeps the last 4)");
  }
  if (!(c.sim().memory_ack_timeout_s() > 0)) return fail("sim.memory_ack_timeout_s", "must be > 0");
  if (!(c.sim().pick_radius_m() > 0 && c.sim().pick_radius_m() <= 2)) return fail("sim.pick_radius_m", "must be in (0, 2] metres");
  const auto& lo = c.sim().localisation();
  if (!(lo.sigma_xy_m() >= 0 && lo.sigma_xy_m() <= 1)) return fail("sim.localisation.sigma_xy_m", "must be in [0, 1] metres");
  if (!(lo.sigma_yaw_deg() >= 0 && lo.sigma_yaw_deg() <= 30)) return fail("sim.localisation.sigma_yaw_deg", "must be in [0, 30]");
  if (!(lo.correlation_s() > 0)) return fail("sim.localisation.correlation_s", "must be > 0");
  if (!(lo.seconds_per_view() > 0)) return fail("sim.localisation.seconds_per_view", "must be > 0");
  if (c.jpeg_quality() < 1 || c.jpeg_quality() > 100) return fail("jpeg_quality", "must be in [1, 100]");
  if (c.backend() == config::CameraSourceConfig::REPLAY) {
    if (c.replay().path().empty()) return fail("replay.path", "is required with backend REPLAY");
    if (!(c.replay().rate_hz() > 0)) return fail("replay.rate_hz", "must be > 0");
    if (!(c.replay().depth_units_per_m() > 0)) return fail("replay.depth_units_per_m", "must be > 0");
    if (c.replay().frame_readers() < 1 || c.replay().frame_readers() > 64) return fail("replay.frame_readers", "must be in [1, 64]");
  }
  return true;
}

SimOptions SimOptionsFrom(const config::CameraSourceConfig& c) {
  SimOptions o;
  o.home_seed = c.sim().home_seed();
  o.home.perturbation = c.sim().home_perturbation();
  o.world.person_rate = c.sim().person_rate();
  o.world.view_spacing_m = c.sim().view_spacing_m();
  o.width = c.sim().width();
  o.height = c.sim().height();
  world::DetectorOptions::Preset(c.sim().detector(), &o.detector);  // the name was validated
  const auto& d = c.sim().detector_params();
  auto& od = o.detector;
  if (d.has_min_pixels()) od.min_pixels = d.min_pixels();
  if (d.has_miss_near()) od.miss_near = d.miss_near();
  if (d.has_miss_far()) od.miss_far = d.miss_far();
  if (d.has_near_m()) od.near_m = d.near_m();
  if (d.has_far_m()) od.far_m = d.far_m();
  if (d.has_small_px()) od.small_px = d.small_px();
  if (d.has_small_miss()) od.small_miss = d.small_miss();
  if (d.has_occlusion_miss()) od.occlusion_miss = d.occlusion_miss();
  if (d.has_viewpoint_cell_m()) od.viewpoint_cell_m = d.viewpoint_cell_m();
  if (d.has_viewpoint_yaw_deg()) od.viewpoint_yaw_deg = d.viewpoint_yaw_deg();
  if (d.has_confusion()) od.confusion = d.confusion();
  if (d.has_bleed_share()) od.bleed_share = d.bleed_share();
  if (d.has_bleed_px()) od.bleed_px = d.bleed_px();
  if (d.has_fragment_rate()) od.fragment_rate = d.fragment_rate();
  if (d.has_merge_rate()) od.merge_rate = d.merge_rate();
  if (d.has_phantoms_per_room()) od.phantoms_per_room = d.phantoms_per_room();
  if (d.has_phantom_rate()) od.phantom_rate = d.phantom_rate();
  if (d.has_score_noise()) od.score_noise = d.score_noise();
  o.depth_noise = c.sim().depth_noise();
  o.pose_noise = c.sim().pose_noise();
  const auto& lo = c.sim().localisation();
  o.world.localisation.sigma_xy_m = lo.sigma_xy_m();
  o.world.localisation.sigma_yaw_rad = lo.sigma_yaw_deg() * M_PI / 180;
  o.world.localisation.correlation_s = lo.correlation_s();
  o.world.localisation.seconds_per_view = lo.seconds_per_view();
  o.world.pick_radius_m = c.sim().pick_radius_m();
  return o;
}

}  // namespace mnemo::camera_source
