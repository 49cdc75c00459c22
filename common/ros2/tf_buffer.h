#pragma once
// A small tf2 buffer: the transforms of /tf and /tf_static, looked up between any two frames of
// one tree at a time, as tf2's BufferCore::lookupTransform does (a chain through the frames'
// common ancestor; each dynamic transform interpolated between its two samples around the time,
// linearly in translation and by slerp in rotation; static ones valid at every time; no
// extrapolation beyond the newest or oldest sample). Plain C++, no DDS. Not thread-safe: one
// owner feeds and asks.
#include <cstdint>
#include <deque>
#include <map>
#include <string>

#include <Eigen/Geometry>

namespace mnemo::ros2 {

class TfBuffer {
 public:
  /// `cache_ns`: how much history each dynamic transform keeps (tf2's default: 10 s).
  explicit TfBuffer(int64_t cache_ns = 10'000'000'000LL) : cache_ns_(cache_ns) {}

  /// parent_T_child at `stamp_ns` (a static one: at any time). False with `why` for a transform
  /// that is not finite, has no unit quaternion, names one frame twice or would close a loop.
  bool Add(const std::string& parent, const std::string& child, int64_t stamp_ns, const Eigen::Isometry3d& parent_T_child,
           bool is_static, std::string* why);

  /// target_T_source at `stamp_ns`. False with `why`: a frame unknown, the two not in one tree,
  /// or the time outside a transform's samples (tf2's extrapolation errors).
  bool Lookup(const std::string& target, const std::string& source, int64_t stamp_ns, Eigen::Isometry3d* target_T_source,
              std::string* why) const;

 private:
  struct Sample {
    int64_t stamp_ns;
    Eigen::Isometry3d parent_T_child;
  };
  struct Link {
    std::string parent;
    bool is_static = false;
    std::deque<Sample> samples;  // by stamp, oldest first; a static link keeps one
  };
  // parent_T_child of `child`'s link at `stamp_ns`.
  bool At(const std::string& child, const Link& link, int64_t stamp_ns, Eigen::Isometry3d* out, std::string* why) const;

  int64_t cache_ns_;
  std::map<std::string, Link> links_;  // by child frame: a frame has one parent
};

}  // namespace mnemo::ros2
