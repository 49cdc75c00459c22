#pragma once
// Simulated object detectors over a rendered frame: the ground-truth detector (every visible
// object, exact label and mask) and a faulty one with the faults of a real detector: misses that
// grow with distance and for small objects, confusions between similar categories, and spurious
// detections.
#include <string>
#include <vector>

#include "world/renderer.h"

namespace mnemo::world {

struct Detection {
  std::string label;        ///< ProcTHOR type, e.g. "Mug" (possibly confused)
  float score = 1.0f;
  int u_min = 0, v_min = 0, u_max = 0, v_max = 0;  ///< inclusive pixel box
  uint16_t mask_value = 0;  ///< pixels of the label image equal to this belong to it
  int object = -1;          ///< truth, for evaluation only: object index, -1 for a spurious one
};

struct DetectorOptions {
  bool faults = true;            ///< false: the ground-truth detector
  int min_pixels = 15;           ///< fewer visible pixels: not detectable at all
  double miss_near = 0.05;       ///< miss probability at `near_m`
  double miss_far = 0.50;        ///< ... rising linearly to this at `far_m`
  double near_m = 1.0, far_m = 4.0;
  double small_px = 20;          ///< objects whose box is smaller than this on its longer side ...
  double small_miss = 0.50;      ///< ... are missed with at least this probability
  double confusion = 0.10;       ///< chance a label is swapped within its similarity group
  double spurious_per_frame = 0.10;
};

/// Runs the detector on `frame` (rendered from the world's current state). Writes the label
/// image (detection index + 1 per pixel, 0 none) to `mask`.
std::vector<Detection> Detect(const World& world, const InstanceIds& ids, const RenderedFrame& frame,
                              const DetectorOptions& options, Rng& rng, std::vector<uint16_t>* mask);

/// Truth: the objects a ground-truth detector would report (enough pixels, not in the hand), by
/// index, ascending. A counting pass only: no boxes, no mask.
std::vector<int> VisibleObjects(const World& world, const InstanceIds& ids, const RenderedFrame& frame, int min_pixels);

/// Categories a real detector confuses: "Mug" -> {"Cup"}; empty when none.
const std::vector<std::string>& SimilarCategories(const std::string& type);

}  // namespace mnemo::world
