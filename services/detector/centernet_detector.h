#pragma once
// The COCO-80 CenterNet that npm's @vladmandic/human ships, run by tools/detector/detector.js on
// TensorFlow.js's wasm backend in a Node.js process this detector starts and owns. Frames go to its
// stdin, detections come back as one JSON line each (the protocol is in detector.js). Measured on
// this 2-core machine, one core: as fast as OpenCV DNN on the same graph (docs/services/detector.md).
#include <chrono>
#include <memory>
#include <string>

#include "core/subprocess.h"
#include "detector.h"

namespace mnemo::detector {

struct CenternetDetectorOptions {
  std::string node = "node";  ///< Node.js 20: a name on PATH, or a path
  std::string script;         ///< detector.js
  std::string model;          ///< model.json; empty: detector.js's default (human's CenterNet)
  bool letterbox = false;
  float min_score = 0.3f;
  int max_detections = 20;
  std::chrono::milliseconds startup_timeout{60000};
  std::chrono::milliseconds frame_timeout{20000};
};

class CenternetDetector : public Detector {
 public:
  /// Starts the model runner and waits until it has loaded the model. nullptr with `error` when
  /// Node.js, the script or its packages, or the model are missing or bad (the error names which
  /// file), or when it is not ready within startup_timeout.
  static std::unique_ptr<CenternetDetector> Start(const CenternetDetectorOptions& options, std::string* error);

  bool Detect(const Image& image, std::vector<Detection>* out, std::string* error) override;
  std::string Name() const override { return "centernet-coco80"; }
  /// What the runner said when it was ready (model file, input size, startup time).
  const std::string& ready_line() const { return ready_line_; }

 private:
  CenternetDetector() = default;
  /// The next JSON object the runner printed (its other lines are diagnostics, kept in `notes_`).
  bool NextJson(std::chrono::milliseconds timeout, std::string* line);

  CenternetDetectorOptions options_;
  std::unique_ptr<Subprocess> runner_;
  size_t cursor_ = 0;
  uint32_t next_id_ = 0;
  std::string ready_line_;
  std::string notes_;  // the runner's last diagnostics, for an error message
};

/// Where `name` runs from: itself when it holds a '/', else the first executable PATH entry; empty
/// when none.
std::string FindExecutable(const std::string& name);

}  // namespace mnemo::detector
