#pragma once
// The vlm op proposer (EPM): a vision-language model writes each frame's memory operations. It
// is sent the frame's colour image (JPEG), the robot's camera pose, optionally the detector's
// boxes, and the memory as text in the paper's form (one entity per line: id, name, centroid,
// description), and answers in the op language of ops.h. The reply is parsed by the strict op
// parser and applied by Memory::Apply, which checks every pixel against the depth image and
// applies a batch all or nothing: a malformed or invalid reply changes nothing and is reported
// with its reason. Centroids of added and updated objects are then refined with Ceres from the
// depth points around the op's pixel, as the geometric proposer refines its segments. The
// robot's own actions (held, placed, opened) are still applied by the geometric proposer.
#include <memory>
#include <string>
#include <vector>

#include "centroid_refiner.h"
#include "geometric_proposer.h"
#include "llm/chat_client.h"
#include "memory.h"

namespace mnemo::memory {

struct VlmOptions {
  bool send_detections = true;
  int every_frames = 1;     ///< ask on every n-th frame only
  int jpeg_quality = 85;
  int refine_radius_px = 6;        ///< depth points within this many pixels of the op's pixel ...
  double refine_depth_gate_m = 0.15;  ///< ... and this close in depth to it are the object's
  bool refine_centroids = true;
  double sigma_a_m = 0.01, sigma_b_per_m = 0.01;  ///< depth sigma of a point = a + b z^2
  RefineOptions refine_options;
};

struct VlmResult {
  bool asked = false;            ///< false: a frame skipped by every_frames
  bool endpoint_failed = false;  ///< no reply (timeouts, HTTP errors after retries)
  bool rejected = false;         ///< a reply that did not parse or was invalid for this frame
  std::string error;             ///< why, when endpoint_failed or rejected
  std::string reply;             ///< the model's text
};

class VlmProposer {
 public:
  VlmProposer(std::shared_ptr<llm::ChatClient> client, const VlmOptions& options) : client_(std::move(client)), options_(options) {}

  /// `rgb`: width*height*3 bytes, rgb8, borrowed for the call (may be null: then nothing is
  /// asked). Applied ops go into report->ops.
  VlmResult ProcessFrame(Memory* memory, const FrameView& frame, const uint8_t* rgb, const std::vector<DetectionView>& detections,
                         FrameReport* report);

  /// "3: mug_3 (1.20, 0.40, 0.90): Mug, on counter_top_1", one entity per line.
  static std::string MemoryText(const Memory& memory);
  /// The request for one frame (public for tests and the benchmark).
  llm::Request BuildRequest(const Memory& memory, const FrameView& frame, const std::string& jpeg,
                            const std::vector<DetectionView>& detections) const;

 private:
  void Refine(Memory* memory, const FrameView& frame, const Op& op) const;

  std::shared_ptr<llm::ChatClient> client_;
  VlmOptions options_;
  uint64_t frames_ = 0;
};

}  // namespace mnemo::memory
