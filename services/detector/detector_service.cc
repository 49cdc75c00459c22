#include "detector_service.h"

#include <chrono>

#include "labels.h"

namespace mnemo::detector {

bool DetectorService::Process(const Image& image, const DepthImage& depth, std::vector<Detection>* out, std::string* error) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!detector_->Detect(image, out, error)) return false;
  last_inference_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (options_.household_labels) {
    std::vector<Detection> kept;
    for (auto& d : *out) {
      if (auto type = HouseholdType(d.label)) {
        d.label = *type;
        kept.push_back(std::move(d));
      } else {
        ++dropped_not_household_;
      }
    }
    *out = std::move(kept);
  }
  KeepBest(options_.min_score, options_.max_detections, out);
  if (options_.depth_masks && depth.data) {
    for (auto& d : *out) {
      if (!d.mask_rle.empty()) continue;
      d.mask_rle = DepthMask(depth.data, image.width, image.height, depth.scale, {d.u_min, d.v_min, d.u_max, d.v_max},
                             options_.depth_mask);
    }
  }
  return true;
}

}  // namespace mnemo::detector
