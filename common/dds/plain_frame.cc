#include "dds/plain_frame.h"

#include <algorithm>
#include <cstring>

namespace mnemo::dds {
namespace {

// A char array holds its text NUL-terminated, or unterminated when the text fills it (a robot id
// of 64 characters in char[64]).
template <size_t N>
bool PutText(const std::string& s, std::array<char, N>& out) {
  if (s.size() > N) return false;
  std::memcpy(out.data(), s.data(), s.size());
  if (s.size() < N) out[s.size()] = '\0';
  return true;
}

template <size_t N>
std::string TextOf(const std::array<char, N>& a) {
  return std::string(a.data(), strnlen(a.data(), N));
}

template <size_t N>
bool PutBytes(const std::vector<uint8_t>& v, std::array<uint8_t, N>& out, uint32_t* size) {
  if (v.size() > N) return false;
  std::memcpy(out.data(), v.data(), v.size());
  *size = static_cast<uint32_t>(v.size());
  return true;
}

template <size_t N>
bool TakeBytes(const std::array<uint8_t, N>& a, uint32_t size, std::vector<uint8_t>* out) {
  if (size > N) return false;
  out->assign(a.data(), a.data() + size);
  return true;
}

}  // namespace

bool FillPlainFrame(const msg::Frame& f, msg::PlainFrame* out, std::string* why) {
  auto& p = *out;
  p.stamp(f.stamp());
  p.seq(f.seq());
  p.world_T_camera(f.world_T_camera());
  p.intrinsics(f.intrinsics());
  uint32_t color = 0, depth = 0, mask = 0;
  if (!PutText(f.robot_id().to_string(), p.robot_id()) || !PutText(f.episode_id().to_string(), p.episode_id()) ||
      !PutText(f.color_encoding().to_string(), p.color_encoding()) || !PutText(f.depth_encoding().to_string(), p.depth_encoding())) {
    *why = "an id or encoding is longer than PlainFrame holds";
    return false;
  }
  if (!PutBytes(f.color(), p.color(), &color) || !PutBytes(f.depth(), p.depth(), &depth) || !PutBytes(f.mask(), p.mask(), &mask)) {
    *why = "an image is larger than PlainFrame holds (640x480)";
    return false;
  }
  if (f.detections().size() > p.detections().size()) {
    *why = "more than " + std::to_string(p.detections().size()) + " detections";
    return false;
  }
  p.color_bytes(color);
  p.depth_bytes(depth);
  p.mask_bytes(mask);
  p.detection_count(static_cast<uint32_t>(f.detections().size()));
  for (size_t i = 0; i < f.detections().size(); ++i) {
    const auto& d = f.detections()[i];
    auto& q = p.detections()[i];
    if (!PutText(d.label().to_string(), q.label())) {
      *why = "a detection label is longer than PlainFrame holds";
      return false;
    }
    q.score(d.score());
    q.u_min(d.u_min());
    q.v_min(d.v_min());
    q.u_max(d.u_max());
    q.v_max(d.v_max());
    q.mask_value(d.mask_value());
    q.reserved(0);
  }
  return true;
}

bool FrameOfPlain(const msg::PlainFrame& p, bool with_color, msg::Frame* out, std::string* why) {
  auto& f = *out;
  // Lengths first, once: the writer may be rewriting this slot (a torn sample is caught after).
  const uint32_t color = p.color_bytes(), depth = p.depth_bytes(), mask = p.mask_bytes(), count = p.detection_count();
  if (count > p.detections().size()) {
    *why = "detection_count " + std::to_string(count) + " is more than PlainFrame holds";
    return false;
  }
  f.robot_id(TextOf(p.robot_id()));
  f.episode_id(TextOf(p.episode_id()));
  f.seq(p.seq());
  f.stamp(p.stamp());
  f.world_T_camera(p.world_T_camera());
  f.intrinsics(p.intrinsics());
  f.color_encoding(TextOf(p.color_encoding()));
  f.depth_encoding(TextOf(p.depth_encoding()));
  if (!TakeBytes(p.depth(), depth, &f.depth()) || !TakeBytes(p.mask(), mask, &f.mask()) ||
      !(with_color ? TakeBytes(p.color(), color, &f.color()) : (f.color().clear(), color <= p.color().size()))) {
    *why = "an image length is past its array";
    return false;
  }
  f.detections().resize(count);
  for (uint32_t i = 0; i < count; ++i) {
    const auto& q = p.detections()[i];
    auto& d = f.detections()[i];
    d.label(TextOf(q.label()));
    d.score(q.score());
    d.u_min(q.u_min());
    d.v_min(q.v_min());
    d.u_max(q.u_max());
    d.v_max(q.v_max());
    d.mask_value(q.mask_value());
  }
  return true;
}

}  // namespace mnemo::dds
