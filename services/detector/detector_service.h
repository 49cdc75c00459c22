#pragma once
// What the detector service does with one frame, without DDS: the model's detections, their labels
// as household types (labels.h), the weak ones dropped, and a mask from depth for each box the
// model gave no mask (depth_mask.h).
#include <memory>
#include <string>
#include <vector>

#include "depth_mask.h"
#include "detector.h"

namespace mnemo::detector {

struct DetectorServiceOptions {
  bool household_labels = true;  ///< COCO names -> household types, non-household classes dropped
  bool depth_masks = true;
  DepthMaskOptions depth_mask;
  float min_score = 0.3f;
  size_t max_detections = 20;
};

/// A depth image borrowed for the call: row-major, the colour image's size, in units of
/// `scale` metres, 0 = invalid.
struct DepthImage {
  const uint16_t* data = nullptr;
  double scale = 0.001;
};

class DetectorService {
 public:
  DetectorService(std::unique_ptr<Detector> detector, const DetectorServiceOptions& options)
      : detector_(std::move(detector)), options_(options) {}

  /// The detections of one frame. False with `error` when the model failed.
  bool Process(const Image& image, const DepthImage& depth, std::vector<Detection>* out, std::string* error);

  const Detector& detector() const { return *detector_; }
  /// Detections whose class is no household object, dropped so far.
  uint64_t dropped_not_household() const { return dropped_not_household_; }
  /// The model's time on the last frame, milliseconds (wall clock).
  double last_inference_ms() const { return last_inference_ms_; }

 private:
  std::unique_ptr<Detector> detector_;
  DetectorServiceOptions options_;
  uint64_t dropped_not_household_ = 0;
  double last_inference_ms_ = 0;
};

}  // namespace mnemo::detector
