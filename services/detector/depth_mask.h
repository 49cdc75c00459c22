#pragma once
// A mask for a box from the frame's depth. A box holds background too (the wall between a chair's
// legs, the floor under a table); the object is the nearest depth layer that covers a fair share
// of the box's central region. No DDS.
#include <cstdint>
#include <vector>

#include "core/mask_runs.h"

namespace mnemo::detector {

struct DepthMaskOptions {
  double band_m = 0.10;      ///< half-width of the layer at 0 m, metres ...
  double band_per_m = 0.05;  ///< ... growing with its range (depth noise and object depth grow with it)
  double min_share = 0.15;   ///< of the central region's valid pixels the layer must cover
};

/// The box's pixels on its object's depth layer, as mask runs (core/mask_runs.h). `depth` is the
/// frame's, row-major `width` x `height`, in units of `depth_scale` metres (0: invalid). Empty when
/// the box's centre has too little valid depth to tell (the whole box is then the mask).
std::vector<uint32_t> DepthMask(const uint16_t* depth, int width, int height, double depth_scale, const PixelBox& box,
                                const DepthMaskOptions& options);

}  // namespace mnemo::detector
