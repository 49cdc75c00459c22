#pragma once
// A detector of objects in colour images, behind one interface: the CenterNet that
// @vladmandic/human ships (run in a Node.js process, centernet_detector.h) or a user's ONNX model
// (OpenCV DNN, onnx_detector.h). No DDS.
#include <cstdint>
#include <string>
#include <vector>

namespace mnemo::detector {

/// A row-major RGB image, borrowed for the call.
struct Image {
  int width = 0, height = 0;
  const uint8_t* rgb = nullptr;  ///< width * height * 3 bytes
};

/// One object found in an image. Boxes are inclusive pixel bounds on the image.
struct Detection {
  std::string label;     ///< the model's class name ("dining table")
  int class_id = -1;     ///< the model's class id (the COCO category id for COCO models); -1: none
  float score = 0;       ///< [0, 1]
  int u_min = 0, v_min = 0, u_max = 0, v_max = 0;
  /// The object's pixels inside the box, as Detection2D.mask_rle (idl/mnemo/msg/perception.idl);
  /// empty: the model gives boxes only.
  std::vector<uint32_t> mask_rle;
};

class Detector {
 public:
  virtual ~Detector() = default;
  /// Detects in `image`; false with `error` when the model could not run (the detector may then be
  /// unusable: a dead model process is not restarted here).
  virtual bool Detect(const Image& image, std::vector<Detection>* out, std::string* error) = 0;
  /// "centernet-coco80", "onnx:<file>": what Detections.detector says.
  virtual std::string Name() const = 0;
};

/// Keeps the detections scoring at least `min_score`, best first, at most `max_count`.
void KeepBest(float min_score, size_t max_count, std::vector<Detection>* detections);

}  // namespace mnemo::detector
