#include "depth_mask.h"

#include <algorithm>
#include <cmath>

namespace mnemo::detector {

std::vector<uint32_t> DepthMask(const uint16_t* depth, int width, int height, double depth_scale, const PixelBox& box,
                                const DepthMaskOptions& o) {
  // The central half of the box in each direction: where the object is, whatever its shape.
  const int cu0 = box.u_min + static_cast<int>(box.Width() / 4), cu1 = box.u_max - static_cast<int>(box.Width() / 4);
  const int bh = box.v_max - box.v_min + 1;
  const int cv0 = box.v_min + bh / 4, cv1 = box.v_max - bh / 4;
  std::vector<double> z;
  for (int v = cv0; v <= cv1; ++v) {
    for (int u = cu0; u <= cu1; ++u) {
      const uint16_t d = depth[static_cast<size_t>(v) * width + u];
      if (d > 0) z.push_back(d * depth_scale);
    }
  }
  const size_t central = static_cast<size_t>(std::max(1, cu1 - cu0 + 1)) * std::max(1, cv1 - cv0 + 1);
  if (z.size() < 8 || z.size() * 4 < central) return {};  // too little depth to tell the layers apart
  std::sort(z.begin(), z.end());
  // The nearest window [z_i, z_i + 2 band(z_i)] holding at least min_share of the values.
  const size_t need = std::max<size_t>(1, static_cast<size_t>(std::ceil(o.min_share * z.size())));
  double layer = z[z.size() / 2];
  for (size_t i = 0, j = 0; i < z.size(); ++i) {
    const double top = z[i] + 2 * (o.band_m + o.band_per_m * z[i]);
    j = std::max(j, i);
    while (j < z.size() && z[j] <= top) ++j;
    if (j - i >= need) {
      layer = z[i + (j - i) / 2];  // the window's median
      break;
    }
  }
  const double band = o.band_m + o.band_per_m * layer;
  std::vector<uint8_t> inside(static_cast<size_t>(width) * height, 0);
  size_t count = 0;
  for (int v = box.v_min; v <= box.v_max; ++v) {
    for (int u = box.u_min; u <= box.u_max; ++u) {
      const size_t i = static_cast<size_t>(v) * width + u;
      const uint16_t d = depth[i];
      if (d > 0 && std::fabs(d * depth_scale - layer) <= band) {
        inside[i] = 1;
        ++count;
      }
    }
  }
  (void)height;
  if (count == 0) return {};
  return EncodeMaskRuns(inside, width, box);
}

}  // namespace mnemo::detector
