#pragma once
// Simulated object detectors over a rendered frame: the ground-truth detector (every visible
// object, exact label and mask) and a faulty one that fails the way real detectors do. Its
// errors are a property of the instance and of the viewpoint, not independent per frame, so a
// memory cannot vote them away over neighbouring frames:
//  - misses grow with distance, occlusion and small size, and persist within a viewpoint cell;
//  - each instance has its own confusability and a persistent look-alike label (from a table of
//    similar categories), confused or not per viewpoint cell;
//  - masks come from the rendered instance image with defects: bleed onto the support surface
//    and background (depth outliers for whoever back-projects them), fragmentation of partly
//    occluded objects, merges of touching objects;
//  - phantoms sit at fixed world positions of the home and show up whenever they are in view;
//  - a confidence score that is informative (lower when far, occluded, confused or a phantom)
//    but noisy.
// Presets: "gt" (no faults), "faulty" (the default), "hard".
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "world/renderer.h"

namespace mnemo::world {

struct Detection {
  std::string label;        ///< ProcTHOR type, e.g. "Mug" (possibly confused)
  float score = 1.0f;
  int u_min = 0, v_min = 0, u_max = 0, v_max = 0;  ///< inclusive pixel box
  uint16_t mask_value = 0;  ///< pixels of the label image equal to this belong to it
  int object = -1;          ///< truth, for evaluation only: object index, -1 for a phantom
};

struct DetectorOptions {
  bool faults = true;            ///< false: the ground-truth detector
  int min_pixels = 15;           ///< fewer visible pixels: not detectable at all
  // Misses: p = clamp(distance term, small-object floor) + occlusion term.
  double miss_near = 0.05;       ///< miss probability at `near_m`
  double miss_far = 0.50;        ///< ... rising linearly to this at `far_m`
  double near_m = 1.0, far_m = 4.0;
  double small_px = 20;          ///< objects whose box is smaller than this on its longer side ...
  double small_miss = 0.50;      ///< ... are missed with at least this probability
  double occlusion_miss = 0.40;  ///< added in proportion to the hidden share of the object
  // Errors persist within a viewpoint cell: camera position on this grid, heading in these bins.
  double viewpoint_cell_m = 0.5;
  double viewpoint_yaw_deg = 45;
  // Confusions: an instance's confusion probability is uniform in [0, 2 confusion] (mean
  // `confusion`); when confused it always takes the same look-alike label.
  double confusion = 0.10;
  // Mask defects.
  double bleed_share = 0.5;      ///< share of instances whose mask bleeds onto its surroundings
  int bleed_px = 3;              ///< ... by 1 to this many pixels
  double fragment_rate = 0.3;    ///< chance a partly occluded object (< 60% visible) splits in two
  double merge_rate = 0.3;       ///< chance two touching detections come out as one
  // Phantoms: persistent sites per room (on furniture tops), reported with this chance per
  // viewpoint cell whenever in view and unoccluded.
  double phantoms_per_room = 0.5;
  double phantom_rate = 0.5;
  double score_noise = 0.08;     ///< per-frame noise on the confidence score
  uint64_t seed = 0;             ///< the home's: its phantom sites and instance traits

  /// "gt", "faulty" (the defaults above) or "hard"; false for another name.
  static bool Preset(const std::string& name, DetectorOptions* out);
};

/// Runs the detector on `frame`, rendered from the world's current state at `world_T_camera`
/// (the true pose) with `camera`. Writes the label image (mask_value per pixel, 0 none) to
/// `mask`. `rng` drives only the per-frame score noise; every fault is a function of the home,
/// the instance and the viewpoint.
std::vector<Detection> Detect(const World& world, const InstanceIds& ids, const RenderedFrame& frame,
                              const CameraModel& camera, const Eigen::Isometry3d& world_T_camera,
                              const DetectorOptions& options, Rng& rng, std::vector<uint16_t>* mask);

/// Truth: the objects a ground-truth detector would report (enough pixels, not in the hand), by
/// index, ascending. A counting pass only: no boxes, no mask.
std::vector<int> VisibleObjects(const World& world, const InstanceIds& ids, const RenderedFrame& frame, int min_pixels);

/// What a close look at arm's length (a failed pick's look at the spot) reports of object `obj`
/// from the camera at `world_T_camera`: the detector's label for it at near range. It errs the
/// way the detector does, with draws of its own (the look is another viewpoint): missed with
/// miss_near ("" then), and confused with the instance's own confusability, always into its
/// persistent look-alike. The ground-truth detector reports the true type.
std::string CloseLook(const World& world, int obj, const Eigen::Isometry3d& world_T_camera, const DetectorOptions& options);

/// Categories a real detector confuses: "Mug" -> {"Cup"}; empty when none.
const std::vector<std::string>& SimilarCategories(const std::string& type);

/// Where the home's phantoms sit (world, metres) and what they look like, for tests and pictures.
struct PhantomSite {
  Eigen::Vector3d position;
  std::string label;
};
std::vector<PhantomSite> PhantomSites(const Home& home, const DetectorOptions& options);

}  // namespace mnemo::world
