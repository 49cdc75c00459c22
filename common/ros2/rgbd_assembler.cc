#include "ros2/rgbd_assembler.h"

#include <cmath>
#include <cstring>

namespace mnemo::ros2 {
namespace {

constexpr int kMaxWidth = 640, kMaxHeight = 480;  // mnemo::msg::Frame's bound (idl/mnemo/msg/sensor.idl)

std::string Describe(const RosImage& in) {
  return in.encoding() + " image at t=" + std::to_string(Nanoseconds(in.header().stamp()) * 1e-9) + " s";
}

// Size, step and length checks every image passes; `bpp` bytes per pixel.
bool CheckLayout(const RosImage& in, size_t bpp, std::string* why) {
  if (in.width() == 0 || in.height() == 0 || in.width() > kMaxWidth || in.height() > kMaxHeight) {
    *why = std::to_string(in.width()) + "x" + std::to_string(in.height()) + " is not within 1x1 to 640x480 (resize at the driver)";
    return false;
  }
  if (in.step() < in.width() * bpp) {
    *why = "step " + std::to_string(in.step()) + " is shorter than a row of " + std::to_string(in.width() * bpp) + " bytes";
    return false;
  }
  if (in.data().size() < static_cast<size_t>(in.step()) * in.height()) {
    *why = std::to_string(in.data().size()) + " bytes, fewer than step x height = " +
           std::to_string(static_cast<size_t>(in.step()) * in.height());
    return false;
  }
  return true;
}

Eigen::Isometry3d FromRos(const geometry_msgs::msg::dds_::Transform_& t) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const auto& q = t.rotation();
  const Eigen::Quaterniond quat(q.w(), q.x(), q.y(), q.z());
  // Not normalised here: TfBuffer refuses a quaternion that is not a unit one.
  out.linear() = quat.norm() > 0 ? quat.toRotationMatrix() : Eigen::Matrix3d::Zero();
  out.translation() = Eigen::Vector3d(t.translation().x(), t.translation().y(), t.translation().z());
  return out;
}

}  // namespace

RgbdAssembler::RgbdAssembler(const Options& options, Reject reject) : options_(options), reject_(std::move(reject)) {}

bool RgbdAssembler::ColorOf(const RosImage& in, Image* out, std::string* why) const {
  const std::string& e = in.encoding();
  const size_t bpp = e == "rgb8" || e == "bgr8" ? 3 : e == "rgba8" || e == "bgra8" ? 4 : 0;
  if (!bpp) {
    *why = "colour encoding '" + e + "' is not rgb8, bgr8, rgba8 or bgra8";
    return false;
  }
  if (!CheckLayout(in, bpp, why)) return false;
  const bool bgr = e[0] == 'b';
  out->width = static_cast<int>(in.width());
  out->height = static_cast<int>(in.height());
  out->rgb.resize(static_cast<size_t>(out->width) * out->height * 3);
  uint8_t* dst = out->rgb.data();
  for (int v = 0; v < out->height; ++v) {
    const uint8_t* row = in.data().data() + static_cast<size_t>(v) * in.step();
    if (bpp == 3 && !bgr) {
      std::memcpy(dst, row, static_cast<size_t>(out->width) * 3);
      dst += static_cast<size_t>(out->width) * 3;
      continue;
    }
    for (int u = 0; u < out->width; ++u, row += bpp) {
      *dst++ = row[bgr ? 2 : 0];
      *dst++ = row[1];
      *dst++ = row[bgr ? 0 : 2];
    }
  }
  return true;
}

bool RgbdAssembler::DepthOf(const RosImage& in, Image* out, std::string* why) const {
  const std::string& e = in.encoding();
  const bool u16 = e == "16UC1" || e == "mono16", f32 = e == "32FC1";
  if (!u16 && !f32) {
    *why = "depth encoding '" + e + "' is not 16UC1, mono16 or 32FC1";
    return false;
  }
  if (!CheckLayout(in, u16 ? 2 : 4, why)) return false;
  out->width = static_cast<int>(in.width());
  out->height = static_cast<int>(in.height());
  out->depth_mm.resize(static_cast<size_t>(out->width) * out->height);
  const bool swap = in.is_bigendian() != 0;  // this host is little-endian (x86, arm64)
  const double to_mm = 1000.0 / options_.depth_units_per_m;
  uint16_t* dst = out->depth_mm.data();
  for (int v = 0; v < out->height; ++v) {
    const uint8_t* row = in.data().data() + static_cast<size_t>(v) * in.step();
    for (int u = 0; u < out->width; ++u) {
      double mm = 0;
      if (u16) {
        uint16_t raw;
        std::memcpy(&raw, row + 2 * u, 2);
        if (swap) raw = static_cast<uint16_t>((raw >> 8) | (raw << 8));
        mm = raw * to_mm;
      } else {
        uint32_t bits;
        std::memcpy(&bits, row + 4 * u, 4);
        if (swap) bits = __builtin_bswap32(bits);
        float m;
        std::memcpy(&m, &bits, 4);
        mm = std::isfinite(m) && m > 0 ? m * 1000.0 : 0;  // REP 117: NaN and +-Inf are no reading
      }
      *dst++ = static_cast<uint16_t>(std::min(65535.0, std::round(mm)));
    }
  }
  return true;
}

void RgbdAssembler::AddColor(const RosImage& in, Clock::time_point now) {
  Image img;
  std::string why;
  if (!ColorOf(in, &img, &why)) {
    reject_("ros2_camera/bad_color", Describe(in), why);
    return;
  }
  img.stamp_ns = Nanoseconds(in.header().stamp());
  img.frame_id = in.header().frame_id();
  img.received = now;
  colors_.push_back(std::move(img));
  Pair();
}

void RgbdAssembler::AddDepth(const RosImage& in, Clock::time_point now) {
  Image img;
  std::string why;
  if (!DepthOf(in, &img, &why)) {
    reject_("ros2_camera/bad_depth", Describe(in), why);
    return;
  }
  img.stamp_ns = Nanoseconds(in.header().stamp());
  img.frame_id = in.header().frame_id();
  img.received = now;
  depths_.push_back(std::move(img));
  Pair();
}

void RgbdAssembler::AddCameraInfo(const RosCameraInfo& info) {
  const auto& k = info.k();
  if (!(k[0] > 0 && k[4] > 0) || !std::isfinite(k[2]) || !std::isfinite(k[5]) || info.width() == 0 || info.height() == 0) {
    reject_("ros2_camera/bad_camera_info", "camera_info", "needs a size and K with fx, fy > 0");
    return;
  }
  intrinsics_ = Intrinsics{static_cast<int>(info.width()), static_cast<int>(info.height()), k[0], k[4], k[2], k[5]};
}

void RgbdAssembler::AddTf(const RosTfMessage& tf, bool is_static) {
  for (const auto& t : tf.transforms()) {
    std::string why;
    if (!tf_.Add(t.header().frame_id(), t.child_frame_id(), Nanoseconds(t.header().stamp()), FromRos(t.transform()),
                 is_static, &why)) {
      reject_("ros2_camera/bad_tf", is_static ? "a /tf_static transform" : "a /tf transform", why);
    }
  }
}

void RgbdAssembler::Pair() {
  // The oldest colour with the depth nearest in time; an image that can no longer meet a partner
  // (the other stream has moved past it by more than the slop) is dropped and counted.
  while (!colors_.empty() && !depths_.empty()) {
    const Image& c = colors_.front();
    size_t best = 0;
    int64_t best_dt = INT64_MAX;
    for (size_t i = 0; i < depths_.size(); ++i) {
      const int64_t dt = std::llabs(depths_[i].stamp_ns - c.stamp_ns);
      if (dt < best_dt) {
        best_dt = dt;
        best = i;
      }
    }
    if (best_dt <= options_.sync_slop_ns) {
      for (size_t i = 0; i < best; ++i) {
        reject_("ros2_camera/unpaired_depth", "depth image at t=" + std::to_string(depths_.front().stamp_ns * 1e-9) + " s",
                "no colour image within the sync slop");
        depths_.pop_front();
      }
      pairs_.emplace_back(std::move(colors_.front()), std::move(depths_.front()));
      colors_.pop_front();
      depths_.pop_front();
    } else if (depths_.front().stamp_ns < c.stamp_ns - options_.sync_slop_ns) {
      // Older than this colour by more than the slop, and every later colour is newer still.
      reject_("ros2_camera/unpaired_depth", "depth image at t=" + std::to_string(depths_.front().stamp_ns * 1e-9) + " s",
              "no colour image within the sync slop");
      depths_.pop_front();
    } else {
      // The oldest depth is newer than this colour by more than the slop, and later ones are newer.
      reject_("ros2_camera/unpaired_color", "colour image at t=" + std::to_string(c.stamp_ns * 1e-9) + " s",
              "no depth image within the sync slop");
      colors_.pop_front();
    }
  }
  for (auto* q : {&colors_, &depths_}) {
    while (q->size() > options_.max_queued) {
      reject_(q == &colors_ ? "ros2_camera/unpaired_color" : "ros2_camera/unpaired_depth", "image at t=" +
              std::to_string(q->front().stamp_ns * 1e-9) + " s", "its partner did not come");
      q->pop_front();
    }
  }
}

std::vector<RgbdFrame> RgbdAssembler::Take(Clock::time_point now) {
  std::vector<RgbdFrame> out;
  while (!pairs_.empty()) {
    auto& [color, depth] = pairs_.front();
    const std::string what = "frame at t=" + std::to_string(color.stamp_ns * 1e-9) + " s";
    const bool late = now - color.received > options_.tf_timeout;
    if (color.width != depth.width || color.height != depth.height) {
      reject_("ros2_camera/size_mismatch", what,
              "colour " + std::to_string(color.width) + "x" + std::to_string(color.height) + ", depth " +
                  std::to_string(depth.width) + "x" + std::to_string(depth.height) + " (the depth must be aligned to colour)");
      pairs_.pop_front();
      continue;
    }
    if (!intrinsics_ || intrinsics_->width != color.width || intrinsics_->height != color.height) {
      if (!late) break;
      reject_("ros2_camera/no_camera_info", what, "no camera_info of its size " + std::to_string(color.width) + "x" +
                                                      std::to_string(color.height) + " came");
      pairs_.pop_front();
      continue;
    }
    const std::string& camera = options_.camera_frame.empty() ? color.frame_id : options_.camera_frame;
    RgbdFrame f;
    std::string why;
    if (!tf_.Lookup(options_.map_frame, camera, color.stamp_ns, &f.world_T_camera, &why)) {
      if (!late) break;  // the transform for its stamp may still come
      reject_("ros2_camera/no_pose", what, why);
      pairs_.pop_front();
      continue;
    }
    f.stamp_ns = color.stamp_ns;
    f.frame_id = camera;
    f.width = color.width;
    f.height = color.height;
    f.fx = intrinsics_->fx;
    f.fy = intrinsics_->fy;
    f.cx = intrinsics_->cx;
    f.cy = intrinsics_->cy;
    f.rgb = std::move(color.rgb);
    f.depth_mm = std::move(depth.depth_mm);
    f.received = color.received;
    out.push_back(std::move(f));
    pairs_.pop_front();
  }
  return out;
}

}  // namespace mnemo::ros2
