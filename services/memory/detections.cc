#include "detections.h"

#include <algorithm>
#include <numeric>

#include "core/mask_runs.h"

namespace mnemo::memory {

bool ToLabelImage(const std::vector<BoxDetection>& detections, int width, int height, std::vector<uint16_t>* mask,
                  std::vector<DetectionView>* views, std::string* error) {
  mask->assign(static_cast<size_t>(width) * height, 0);
  views->clear();
  if (detections.size() >= 65535) {
    *error = "more detections than a 16-bit label image holds";
    return false;
  }
  std::vector<size_t> order(detections.size());
  std::iota(order.begin(), order.end(), 0);
  auto area = [&](size_t k) {
    const auto& d = detections[k];
    return PixelBox{d.u_min, d.v_min, d.u_max, d.v_max}.Area();
  };
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return area(a) > area(b); });
  for (size_t k : order) {
    const auto& d = detections[k];
    if (d.u_min < 0 || d.v_min < 0 || d.u_min > d.u_max || d.v_min > d.v_max || d.u_max >= width || d.v_max >= height) {
      *error = "detection " + std::to_string(k) + " (" + d.label + "): box off the " + std::to_string(width) + "x" +
               std::to_string(height) + " image or inverted";
      return false;
    }
    const uint16_t value = static_cast<uint16_t>(views->size() + 1);
    const PixelBox box{d.u_min, d.v_min, d.u_max, d.v_max};
    auto paint = [&](int u, int v) { (*mask)[static_cast<size_t>(v) * width + u] = value; };
    if (d.mask_rle.empty()) {
      for (int v = d.v_min; v <= d.v_max; ++v) {
        for (int u = d.u_min; u <= d.u_max; ++u) paint(u, v);
      }
    } else if (const int64_t covered = DecodeMaskRuns(d.mask_rle, box, paint); covered != box.Area()) {
      *error = "detection " + std::to_string(k) + " (" + d.label + "): mask runs cover " + std::to_string(covered) +
               " of the box's " + std::to_string(box.Area()) + " pixels";
      return false;
    }
    views->push_back({d.label, d.score, d.u_min, d.v_min, d.u_max, d.v_max, value});
  }
  return true;
}

}  // namespace mnemo::memory
