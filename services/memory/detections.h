#pragma once
// Detections that arrive on their own (mnemo/perception/detections, from a detector that is not
// part of the camera) and the frames they belong to: the label image the proposer reads, and the
// join of frames with their detections by seq. No DDS.
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "geometric_proposer.h"

namespace mnemo::memory {

/// One detection as a detector reports it (Detection2D in idl/mnemo/msg/perception.idl): an
/// inclusive pixel box and the object's pixels inside it as runs (core/mask_runs.h); no runs: the
/// whole box.
struct BoxDetection {
  std::string label;
  float score = 1;
  int u_min = 0, v_min = 0, u_max = 0, v_max = 0;
  std::vector<uint32_t> mask_rle;
};

/// Paints `detections` into a label image (`width` x `height`, 0 = no detection, k + 1 = the
/// pixels of the k-th view in `views`) and the views the proposer takes. Larger boxes are painted
/// first, so the pixels two detections share go to the smaller one, usually the object in front
/// (a cup on a table). False with `error` when a box is off the image or its runs do not cover it.
bool ToLabelImage(const std::vector<BoxDetection>& detections, int width, int height, std::vector<uint16_t>* mask,
                  std::vector<DetectionView>* views, std::string* error);

struct DetectionJoinOptions {
  /// How long a frame waits for its detections, seconds. A frame whose detections do not come
  /// is not applied: with nothing detected, every entity in view would collect a miss.
  double wait_s = 2.0;
  size_t max_waiting_frames = 8;       ///< beyond: the oldest is given up on
  size_t max_waiting_detections = 64;  ///< detections of frames not seen yet
};

/// Pairs a live camera's frames with a separate detector's detections by frame seq, per robot.
/// Topics are not ordered with each other, so either may come first; a detector slower than the
/// camera skips frames, and works in seq order, so detections of a later frame tell that an
/// earlier waiting frame's will not come. Frames come out in seq order.
template <class Frame, class Detections>
class DetectionJoin {
 public:
  struct Paired {
    Frame frame;
    std::optional<Detections> detections;  ///< nullopt: given up on (not applied, only consumed)
  };

  explicit DetectionJoin(const DetectionJoinOptions& o = {}) : options_(o) {}

  void AddFrame(uint64_t seq, Frame f, double now_s) {
    if (seq <= last_out_ && any_out_) return;  // a repeat or a frame older than one already out
    frames_[seq] = Waiting{std::move(f), now_s};
  }

  void AddDetections(uint64_t seq, Detections d, double now_s) {
    newest_detections_ = std::max(newest_detections_, seq);
    if (any_out_ && seq <= last_out_) {
      ++detections_without_frame_;  // its frame went out without them, or never came
      return;
    }
    detections_[seq] = {std::move(d), now_s};
    while (detections_.size() > options_.max_waiting_detections) {
      detections_.erase(detections_.begin());
      ++detections_without_frame_;
    }
  }

  /// The frames that are ready, in seq order: each paired with its detections, or given up on
  /// (its wait ran out, or a later frame's detections came first).
  std::vector<Paired> Take(double now_s) {
    std::vector<Paired> out;
    while (!frames_.empty()) {
      auto f = frames_.begin();
      auto d = detections_.find(f->first);
      if (d != detections_.end()) {
        Emit(f, std::move(d->second.detections), &out);
        detections_.erase(d);
        continue;
      }
      const bool passed = newest_detections_ > f->first;
      const bool overflow = frames_.size() > options_.max_waiting_frames;
      if (!passed && !overflow && now_s - f->second.since_s < options_.wait_s) break;
      ++frames_without_detections_;
      Emit(f, std::nullopt, &out);
    }
    // Detections older than every waiting frame whose frame went by: they will find none.
    while (!detections_.empty() && any_out_ && detections_.begin()->first <= last_out_) {
      detections_.erase(detections_.begin());
      ++detections_without_frame_;
    }
    return out;
  }

  /// A new episode: nothing waits any more.
  void Reset() {
    frames_.clear();
    detections_.clear();
    any_out_ = false;
    last_out_ = 0;
    newest_detections_ = 0;
  }

  size_t waiting_frames() const { return frames_.size(); }
  /// Seconds until the oldest waiting frame's wait runs out; nullopt when none waits.
  std::optional<double> NextDeadline(double now_s) const {
    if (frames_.empty()) return std::nullopt;
    return std::max(0.0, options_.wait_s - (now_s - frames_.begin()->second.since_s));
  }
  uint64_t frames_without_detections() const { return frames_without_detections_; }
  uint64_t detections_without_frame() const { return detections_without_frame_; }

 private:
  struct Waiting {
    Frame frame;
    double since_s = 0;
  };
  struct Held {
    Detections detections;
    double since_s = 0;
  };
  void Emit(typename std::map<uint64_t, Waiting>::iterator f, std::optional<Detections> d, std::vector<Paired>* out) {
    last_out_ = f->first;
    any_out_ = true;
    out->push_back({std::move(f->second.frame), std::move(d)});
    frames_.erase(f);
  }

  DetectionJoinOptions options_;
  std::map<uint64_t, Waiting> frames_;
  std::map<uint64_t, Held> detections_;
  bool any_out_ = false;
  uint64_t last_out_ = 0;
  uint64_t newest_detections_ = 0;
  uint64_t frames_without_detections_ = 0;
  uint64_t detections_without_frame_ = 0;
};

}  // namespace mnemo::memory
