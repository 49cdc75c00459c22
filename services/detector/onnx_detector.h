#pragma once
// A user's own detector: an ONNX model through OpenCV's DNN module (Debian's OpenCV 4.6 reads
// ONNX, and TensorFlow GraphDefs, but not TF.js). The output layout is YOLOv8's, which most current
// exports share: [1, 4 + C, N], per candidate its box centre, width and height in input pixels and
// C class scores. Runs on the CPU, one thread (the service runs one detector per core it is given).
#include <memory>
#include <string>
#include <vector>

#include "detector.h"

namespace mnemo::detector {

struct OnnxDetectorOptions {
  std::string model;    ///< the .onnx file
  std::string classes;  ///< class names, one per line, in output order
  int input_width = 640, input_height = 640;
  double scale = 1.0 / 255;  ///< input = RGB byte * scale
  double nms_iou = 0.45;
  float min_score = 0.3f;
  int max_detections = 20;
};

class OnnxDetector : public Detector {
 public:
  /// Loads the model and the class names. nullptr with `error` naming the file that is missing,
  /// unreadable or not a model OpenCV can run, or whose output does not have C + 4 rows.
  static std::unique_ptr<OnnxDetector> Load(const OnnxDetectorOptions& options, std::string* error);
  ~OnnxDetector() override;

  bool Detect(const Image& image, std::vector<Detection>* out, std::string* error) override;
  std::string Name() const override;

 private:
  OnnxDetector() = default;
  struct Impl;  // the OpenCV network: its headers stay out of this one
  OnnxDetectorOptions options_;
  std::unique_ptr<Impl> impl_;
  std::vector<std::string> classes_;
};

}  // namespace mnemo::detector
