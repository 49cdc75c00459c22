#include "ros2/convert.h"

#include <cmath>
#include <cstring>
#include <functional>

namespace mnemo::ros2 {
namespace {

using std_msgs::msg::dds_::Header_;

Header_ Header(const msg::Time& stamp, const std::string& frame_id) {
  Header_ h;
  h.stamp(ToRos(stamp));
  h.frame_id(frame_id);
  return h;
}

Eigen::Isometry3d FromMsg(const msg::Pose& p) {
  const auto& q = p.orientation();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position().x(), p.position().y(), p.position().z());
  return t;
}

void SetTransform(const Eigen::Isometry3d& t, geometry_msgs::msg::dds_::Transform_* out) {
  const Eigen::Quaterniond q(t.rotation());
  out->translation().x(t.translation().x());
  out->translation().y(t.translation().y());
  out->translation().z(t.translation().z());
  out->rotation().x(q.x());
  out->rotation().y(q.y());
  out->rotation().z(q.z());
  out->rotation().w(q.w());
}

vision_msgs::msg::dds_::Detection2D_ Detection(const std::string& label, double score, int u_min, int v_min, int u_max,
                                               int v_max, const std::string& id, const Header_& header) {
  vision_msgs::msg::dds_::Detection2D_ d;
  d.header(header);
  vision_msgs::msg::dds_::ObjectHypothesisWithPose_ h;
  h.hypothesis().class_id(label);
  h.hypothesis().score(score);
  h.pose().pose().orientation().w(1.0);
  d.results().push_back(h);
  // Pixel centres: the inclusive box [u_min, u_max] is u_max - u_min + 1 pixels wide.
  d.bbox().center().position().x(0.5 * (u_min + u_max));
  d.bbox().center().position().y(0.5 * (v_min + v_max));
  d.bbox().size_x(u_max - u_min + 1);
  d.bbox().size_y(v_max - v_min + 1);
  d.id(id);
  return d;
}

// A stable colour per category: a hue from its hash, full saturation.
std_msgs::msg::dds_::ColorRGBA_ CategoryColor(const std::string& category, float alpha) {
  const double hue = static_cast<double>(std::hash<std::string>{}(category) % 360) / 60.0;
  const double x = 1 - std::fabs(std::fmod(hue, 2.0) - 1);
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(hue)) {
    case 0: r = 1; g = x; break;
    case 1: r = x; g = 1; break;
    case 2: g = 1; b = x; break;
    case 3: g = x; b = 1; break;
    case 4: r = x; b = 1; break;
    default: r = 1; b = x; break;
  }
  std_msgs::msg::dds_::ColorRGBA_ c;
  c.r(static_cast<float>(r));
  c.g(static_cast<float>(g));
  c.b(static_cast<float>(b));
  c.a(alpha);
  return c;
}

}  // namespace

CameraFrameIds CameraFramesOf(const std::string& robot_id) {
  CameraFrameIds ids;
  ids.link = robot_id + "/camera_link";
  ids.optical = robot_id + "/camera_color_optical_frame";
  return ids;
}

Eigen::Isometry3d LinkToOptical() {
  // The optical axes in the link frame: x right = -y, y down = -z, z forward = x.
  Eigen::Matrix3d r;
  r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  return t;
}

RosTime ToRos(const msg::Time& t) {
  RosTime r;
  r.sec(static_cast<int32_t>(t.sec()));
  r.nanosec(t.nanosec());
  return r;
}

msg::Time FromRos(const RosTime& t) {
  msg::Time m;
  m.sec(t.sec());
  m.nanosec(t.nanosec());
  return m;
}

int64_t Nanoseconds(const RosTime& t) { return static_cast<int64_t>(t.sec()) * 1000000000LL + t.nanosec(); }

void ColorImage(const msg::Frame& f, const std::string& frame_id, RosImage* out) {
  const auto& k = f.intrinsics();
  out->header(Header(f.stamp(), frame_id));
  out->height(k.height());
  out->width(k.width());
  out->encoding("rgb8");
  out->is_bigendian(0);
  out->step(3 * k.width());
  out->data().assign(f.color().begin(), f.color().end());
}

void DepthImage(const msg::Frame& f, const std::string& frame_id, RosImage* out) {
  const auto& k = f.intrinsics();
  out->header(Header(f.stamp(), frame_id));
  out->height(k.height());
  out->width(k.width());
  out->encoding("16UC1");
  out->is_bigendian(0);
  out->step(2 * k.width());
  auto& data = out->data();
  data.assign(f.depth().begin(), f.depth().end());
  const double to_mm = k.depth_scale() * 1000.0;
  if (std::fabs(to_mm - 1.0) > 1e-9) {
    // Not millimetres already: rescale each little-endian uint16 (0 stays invalid).
    for (size_t i = 0; i + 1 < data.size(); i += 2) {
      uint16_t v;
      std::memcpy(&v, &data[i], 2);
      const double mm = std::min(65535.0, std::round(v * to_mm));
      v = static_cast<uint16_t>(mm);
      std::memcpy(&data[i], &v, 2);
    }
  }
}

void CameraInfo(const msg::Frame& f, const std::string& frame_id, RosCameraInfo* out) {
  const auto& k = f.intrinsics();
  out->header(Header(f.stamp(), frame_id));
  out->height(k.height());
  out->width(k.width());
  out->distortion_model("plumb_bob");
  out->d().assign(5, 0.0);
  out->k() = {k.fx(), 0, k.cx(), 0, k.fy(), k.cy(), 0, 0, 1};
  out->r() = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  out->p() = {k.fx(), 0, k.cx(), 0, 0, k.fy(), k.cy(), 0, 0, 0, 1, 0};
  out->binning_x(0);
  out->binning_y(0);
}

void CameraTransform(const msg::Frame& f, const CameraFrameIds& ids, RosTfMessage* out) {
  RosTransform t;
  t.header(Header(f.stamp(), ids.map));
  t.child_frame_id(ids.link);
  // map_T_link = map_T_optical * optical_T_link.
  SetTransform(FromMsg(f.world_T_camera()) * LinkToOptical().inverse(), &t.transform());
  out->transforms().assign(1, t);
}

void StaticCameraTransform(const CameraFrameIds& ids, RosTfMessage* out) {
  RosTransform t;
  t.header(Header(msg::Time(), ids.link));  // static: time 0, valid at any time
  t.child_frame_id(ids.optical);
  SetTransform(LinkToOptical(), &t.transform());
  out->transforms().assign(1, t);
}

void FrameDetections(const msg::Frame& f, const std::string& frame_id, RosDetections* out) {
  out->header(Header(f.stamp(), frame_id));
  out->detections().clear();
  int index = 0;
  for (const auto& d : f.detections()) {
    out->detections().push_back(Detection(d.label().to_string(), d.score(), d.u_min(), d.v_min(), d.u_max(), d.v_max(),
                                          std::to_string(index++), out->header()));
  }
}

void DetectorDetections(const msg::Detections& d, const std::string& frame_id, RosDetections* out) {
  out->header(Header(d.stamp(), frame_id));
  out->detections().clear();
  int index = 0;
  for (const auto& x : d.detections()) {
    out->detections().push_back(Detection(x.label().to_string(), x.score(), x.u_min(), x.v_min(), x.u_max(), x.v_max(),
                                          std::to_string(index++), out->header()));
  }
}

void MemoryMarkers(const msg::MemoryState& s, RosMarkers* out) {
  using visualization_msgs::msg::dds_::Marker_;
  namespace mk = visualization_msgs::msg::dds_::Marker_Constants;
  const Header_ header = Header(s.stamp(), "map");
  const std::string entities_ns = s.robot_id() + "/entities", labels_ns = s.robot_id() + "/labels";
  auto& markers = out->markers();
  markers.clear();
  for (const std::string& ns : {entities_ns, labels_ns}) {
    Marker_ clear;
    clear.header(header);
    clear.ns(ns);
    clear.action(mk::DELETEALL);
    markers.push_back(clear);
  }
  for (const auto& e : s.entities()) {
    Marker_ m;
    m.header(header);
    m.ns(entities_ns);
    m.id(static_cast<int32_t>(e.id()));
    m.type(e.is_static() ? mk::CUBE : mk::SPHERE);
    m.action(mk::ADD);
    m.pose().position().x(e.centroid().x());
    m.pose().position().y(e.centroid().y());
    m.pose().position().z(e.centroid().z());
    m.pose().orientation().w(1.0);
    // Metres: furniture is shown by a fixed box (the memory keeps centroids, not extents).
    const double size = e.is_static() ? 0.3 : 0.12;
    m.scale().x(size);
    m.scale().y(size);
    m.scale().z(size);
    m.color(CategoryColor(e.category(), e.is_static() ? 0.5f : 0.9f));
    markers.push_back(m);
    Marker_ t = m;
    t.ns(labels_ns);
    t.type(mk::TEXT_VIEW_FACING);
    t.pose().position().z(e.centroid().z() + size / 2 + 0.1);
    t.scale().x(0);
    t.scale().y(0);
    t.scale().z(0.1);  // text height, metres
    t.color().r(1);
    t.color().g(1);
    t.color().b(1);
    t.color().a(1);
    t.text(e.state().empty() ? e.name() : e.name() + " (" + e.state() + ")");
    markers.push_back(t);
  }
}

void HealthDiagnostics(const msg::Health& h, RosDiagnostics* out) {
  namespace ds = diagnostic_msgs::msg::dds_::DiagnosticStatus_Constants;
  out->header(Header(h.stamp(), ""));
  diagnostic_msgs::msg::dds_::DiagnosticStatus_ st;
  switch (h.state()) {
    case msg::SERVICE_RUNNING: st.level(ds::OK); break;
    case msg::SERVICE_STARTING:
    case msg::SERVICE_DEGRADED: st.level(ds::WARN); break;
    case msg::SERVICE_STOPPING: st.level(ds::STALE); break;
  }
  static const char* kStates[] = {"starting", "running", "degraded", "stopping"};
  const char* state = static_cast<size_t>(h.state()) < 4 ? kStates[h.state()] : "unknown";
  st.name("mnemo/" + h.service());
  st.message(h.last_error().empty() ? state : std::string(state) + ": " + h.last_error());
  st.hardware_id(h.instance());
  auto add = [&](const std::string& key, const std::string& value) {
    diagnostic_msgs::msg::dds_::KeyValue_ kv;
    kv.key(key);
    kv.value(value);
    st.values().push_back(kv);
  };
  add("version", h.version());
  add("uptime_s", std::to_string(h.uptime_s()));
  if (!h.robot_id().empty()) add("robot_id", h.robot_id());
  for (const auto& c : h.counters()) add(c.name(), std::to_string(c.value()));
  out->status().assign(1, st);
}

}  // namespace mnemo::ros2
