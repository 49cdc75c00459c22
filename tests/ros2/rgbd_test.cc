// The ROS 2 camera input without DDS (common/ros2/tf_buffer.h, rgbd_assembler.h) and the mirror
// conversions (convert.h): frames, times, encodings and the rejections of bad input.
#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "ros2/convert.h"
#include "ros2/rgbd_assembler.h"
#include "ros2/tf_buffer.h"

namespace mnemo::ros2 {
namespace {

using Clock = RgbdAssembler::Clock;
constexpr int64_t kSec = 1000000000LL;

Eigen::Isometry3d Pose(double x, double y, double z, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

bool Near(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double tol = 1e-9) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff() < tol;
}

TEST(TfBuffer, ComposesAChainAndInterpolatesBetweenSamples) {
  TfBuffer tf;
  std::string why;
  ASSERT_TRUE(tf.Add("map", "odom", 0, Pose(1, 0, 0, 0), true, &why)) << why;
  ASSERT_TRUE(tf.Add("odom", "base", 10 * kSec, Pose(0, 0, 0, 0), false, &why)) << why;
  ASSERT_TRUE(tf.Add("odom", "base", 11 * kSec, Pose(2, 0, 0, M_PI / 2), false, &why)) << why;
  ASSERT_TRUE(tf.Add("base", "camera_link", 0, Pose(0, 0, 1, 0), true, &why)) << why;
  ASSERT_TRUE(tf.Add("camera_link", "optical", 0, LinkToOptical(), true, &why)) << why;
  Eigen::Isometry3d t;
  ASSERT_TRUE(tf.Lookup("map", "optical", 11 * kSec, &t, &why)) << why;
  EXPECT_TRUE(Near(t, Pose(1, 0, 0, 0) * Pose(2, 0, 0, M_PI / 2) * Pose(0, 0, 1, 0) * LinkToOptical()));
  // Halfway: half the translation, half the rotation (slerp).
  ASSERT_TRUE(tf.Lookup("map", "optical", 10 * kSec + kSec / 2, &t, &why)) << why;
  EXPECT_TRUE(Near(t, Pose(1, 0, 0, 0) * Pose(1, 0, 0, M_PI / 4) * Pose(0, 0, 1, 0) * LinkToOptical()));
  // The other way round, and between two leaves of one tree.
  Eigen::Isometry3d back;
  ASSERT_TRUE(tf.Lookup("optical", "map", 11 * kSec, &back, &why)) << why;
  ASSERT_TRUE(tf.Lookup("map", "optical", 11 * kSec, &t, &why));
  EXPECT_TRUE(Near(back, t.inverse()));
  ASSERT_TRUE(tf.Lookup("odom", "camera_link", 11 * kSec, &t, &why)) << why;
  EXPECT_TRUE(Near(t, Pose(2, 0, 0, M_PI / 2) * Pose(0, 0, 1, 0)));
}

TEST(TfBuffer, RefusesWhatTf2Refuses) {
  TfBuffer tf;
  std::string why;
  ASSERT_TRUE(tf.Add("map", "base", 10 * kSec, Pose(0, 0, 0, 0), false, &why));
  ASSERT_TRUE(tf.Add("map", "base", 11 * kSec, Pose(1, 0, 0, 0), false, &why));
  Eigen::Isometry3d t;
  EXPECT_FALSE(tf.Lookup("map", "base", 12 * kSec, &t, &why));  // no extrapolation
  EXPECT_NE(why.find("no transform 'map' -> 'base'"), std::string::npos) << why;
  EXPECT_FALSE(tf.Lookup("map", "nowhere", 10 * kSec, &t, &why));
  EXPECT_NE(why.find("unknown frame 'nowhere'"), std::string::npos) << why;
  ASSERT_TRUE(tf.Add("world", "other", 0, Pose(0, 0, 0, 0), true, &why));
  EXPECT_FALSE(tf.Lookup("map", "other", 10 * kSec, &t, &why));
  EXPECT_NE(why.find("not in one tree"), std::string::npos) << why;
  EXPECT_FALSE(tf.Add("base", "map", 10 * kSec, Pose(0, 0, 0, 0), false, &why));
  EXPECT_NE(why.find("loop"), std::string::npos) << why;
  Eigen::Isometry3d bad = Pose(0, 0, 0, 0);
  bad.linear() *= 2;
  EXPECT_FALSE(tf.Add("map", "x", 0, bad, false, &why));
  EXPECT_NE(why.find("unit quaternion"), std::string::npos) << why;
  bad = Pose(NAN, 0, 0, 0);
  EXPECT_FALSE(tf.Add("map", "x", 0, bad, false, &why));
}

RosTime Stamp(int64_t ns) {
  RosTime t;
  t.sec(static_cast<int32_t>(ns / kSec));
  t.nanosec(static_cast<uint32_t>(ns % kSec));
  return t;
}

RosImage Color(int64_t ns, int w, int h, const std::string& encoding = "rgb8") {
  RosImage img;
  img.header().stamp(Stamp(ns));
  img.header().frame_id("camera_color_optical_frame");
  img.width(w);
  img.height(h);
  img.encoding(encoding);
  const int bpp = encoding.size() == 5 ? 4 : 3;  // rgba8, bgra8
  img.step(w * bpp);
  img.data().resize(static_cast<size_t>(w) * h * bpp);
  for (size_t i = 0; i < img.data().size(); ++i) img.data()[i] = static_cast<uint8_t>(i % bpp + 10);  // channels 10, 11, 12
  return img;
}

RosImage Depth16(int64_t ns, int w, int h, uint16_t value) {
  RosImage img;
  img.header().stamp(Stamp(ns));
  img.header().frame_id("camera_color_optical_frame");
  img.width(w);
  img.height(h);
  img.encoding("16UC1");
  img.step(w * 2);
  img.data().resize(static_cast<size_t>(w) * h * 2);
  for (size_t i = 0; i < img.data().size(); i += 2) std::memcpy(&img.data()[i], &value, 2);
  return img;
}

RosCameraInfo Info(int w, int h) {
  RosCameraInfo info;
  info.width(w);
  info.height(h);
  info.k() = {500, 0, w / 2.0, 0, 501, h / 2.0, 0, 0, 1};
  return info;
}

RosTfMessage Tf(const std::string& parent, const std::string& child, int64_t ns, const Eigen::Isometry3d& t) {
  RosTfMessage m;
  RosTransform x;
  x.header().stamp(Stamp(ns));
  x.header().frame_id(parent);
  x.child_frame_id(child);
  const Eigen::Quaterniond q(t.rotation());
  x.transform().translation().x(t.translation().x());
  x.transform().translation().y(t.translation().y());
  x.transform().translation().z(t.translation().z());
  x.transform().rotation().x(q.x());
  x.transform().rotation().y(q.y());
  x.transform().rotation().z(q.z());
  x.transform().rotation().w(q.w());
  m.transforms().push_back(x);
  return m;
}

struct Rejections {
  std::vector<std::string> counters, whys;
  RgbdAssembler::Reject Sink() {
    return [this](const std::string& c, const std::string&, const std::string& why) {
      counters.push_back(c);
      whys.push_back(why);
    };
  }
};

TEST(RgbdAssembler, PairsImagesGivesThemTheirPoseAndConverts) {
  Rejections r;
  RgbdAssembler a({}, r.Sink());
  const auto now = Clock::now();
  const int64_t t0 = 100 * kSec;
  a.AddCameraInfo(Info(4, 2));
  a.AddTf(Tf("camera_link", "camera_color_optical_frame", 0, LinkToOptical()), true);
  a.AddColor(Color(t0, 4, 2, "bgr8"), now);
  // 32FC1 metres, big-endian, one NaN: to millimetres, NaN as 0.
  RosImage d;
  d.header().stamp(Stamp(t0 + 3'000'000));  // 3 ms apart: within the default 10 ms slop
  d.width(4);
  d.height(2);
  d.encoding("32FC1");
  d.is_bigendian(1);
  d.step(16);
  for (int i = 0; i < 8; ++i) {
    float m = i == 5 ? NAN : 1.25f;
    uint32_t bits;
    std::memcpy(&bits, &m, 4);
    bits = __builtin_bswap32(bits);
    const auto* p = reinterpret_cast<const uint8_t*>(&bits);
    d.data().insert(d.data().end(), p, p + 4);
  }
  a.AddDepth(d, now);
  EXPECT_TRUE(a.Take(now).empty());  // no pose yet: it waits
  a.AddTf(Tf("map", "camera_link", t0 - kSec, Pose(1, 2, 0.5, 0.3)), false);
  a.AddTf(Tf("map", "camera_link", t0 + kSec, Pose(1, 2, 0.5, 0.3)), false);
  const auto frames = a.Take(now);
  ASSERT_EQ(frames.size(), 1u) << (r.whys.empty() ? "" : r.whys.back());
  const RgbdFrame& f = frames[0];
  EXPECT_EQ(f.stamp_ns, t0);
  EXPECT_EQ(f.width, 4);
  EXPECT_DOUBLE_EQ(f.fx, 500);
  EXPECT_DOUBLE_EQ(f.fy, 501);
  EXPECT_EQ(f.rgb[0], 12);  // bgr8 -> rgb8: channels swapped
  EXPECT_EQ(f.rgb[2], 10);
  EXPECT_EQ(f.depth_mm[0], 1250);
  EXPECT_EQ(f.depth_mm[5], 0);
  EXPECT_TRUE(Near(f.world_T_camera, Pose(1, 2, 0.5, 0.3) * LinkToOptical(), 1e-6));
  EXPECT_TRUE(r.counters.empty());
}

TEST(RgbdAssembler, CountsWhatItCannotUse) {
  Rejections r;
  RgbdAssembler::Options o;
  o.tf_timeout = std::chrono::milliseconds(100);
  RgbdAssembler a(o, r.Sink());
  const auto now = Clock::now();
  a.AddColor(Color(0, 800, 600), now);  // larger than a mnemo frame
  RosImage shortstep = Color(0, 4, 2);
  shortstep.step(8);
  a.AddColor(shortstep, now);
  a.AddColor(Color(0, 4, 2, "mono8"), now);
  RosImage truncated = Depth16(0, 4, 2, 1000);
  truncated.data().resize(10);
  a.AddDepth(truncated, now);
  EXPECT_EQ(r.counters, (std::vector<std::string>{"ros2_camera/bad_color", "ros2_camera/bad_color", "ros2_camera/bad_color",
                                                  "ros2_camera/bad_depth"}));
  r.counters.clear();
  // A colour whose depth comes 20 ms later (slop 10 ms) has no partner; the next pair has.
  a.AddColor(Color(1 * kSec, 4, 2), now);
  a.AddDepth(Depth16(1 * kSec + 20'000'000, 4, 2, 1000), now);
  a.AddColor(Color(1 * kSec + 20'000'000, 4, 2), now);
  EXPECT_EQ(r.counters, (std::vector<std::string>{"ros2_camera/unpaired_color"}));
  // Paired but no camera info and no pose: rejected once overdue, never silently kept.
  EXPECT_TRUE(a.Take(now).empty());
  EXPECT_TRUE(a.Take(now + std::chrono::milliseconds(200)).empty());
  EXPECT_EQ(r.counters.back(), "ros2_camera/no_camera_info");
  a.AddCameraInfo(Info(4, 2));
  a.AddColor(Color(2 * kSec, 4, 2), now);
  a.AddDepth(Depth16(2 * kSec, 4, 2, 1000), now);
  EXPECT_TRUE(a.Take(now + std::chrono::milliseconds(200)).empty());
  EXPECT_EQ(r.counters.back(), "ros2_camera/no_pose");
  EXPECT_NE(r.whys.back().find("unknown frame"), std::string::npos) << r.whys.back();
  // Depth not aligned to colour.
  a.AddColor(Color(3 * kSec, 4, 2), now);
  a.AddDepth(Depth16(3 * kSec, 2, 2, 1000), now);
  EXPECT_TRUE(a.Take(now).empty());
  EXPECT_EQ(r.counters.back(), "ros2_camera/size_mismatch");
}

msg::Frame TestFrame() {
  msg::Frame f;
  f.robot_id("robot_0");
  f.seq(7);
  msg::Time t;
  t.sec(1700000000);
  t.nanosec(5);
  f.stamp(t);
  auto& k = f.intrinsics();
  k.width(2);
  k.height(1);
  k.fx(500);
  k.fy(500);
  k.cx(1);
  k.cy(0.5);
  k.depth_scale(0.0001);  // a tenth of a millimetre: the mirror still says millimetres
  f.color().assign(6, 7);
  const uint16_t d[2] = {12345, 0};
  const auto* p = reinterpret_cast<const uint8_t*>(d);
  f.depth().assign(p, p + 4);
  f.world_T_camera().position().x(3);
  f.world_T_camera().orientation().w(1);
  msg::Detection det;
  det.label("Mug");
  det.score(0.75f);
  det.u_min(10);
  det.v_min(20);
  det.u_max(19);
  det.v_max(39);
  f.detections().push_back(det);
  return f;
}

TEST(Ros2Convert, FramesAsRos2SeesThem) {
  const msg::Frame f = TestFrame();
  const CameraFrameIds ids = CameraFramesOf("robot_0");
  RosImage img;
  ColorImage(f, ids.optical, &img);
  EXPECT_EQ(img.encoding(), "rgb8");
  EXPECT_EQ(img.step(), 6u);
  EXPECT_EQ(img.header().stamp().sec(), 1700000000);
  EXPECT_EQ(img.header().frame_id(), "robot_0/camera_color_optical_frame");
  DepthImage(f, ids.optical, &img);
  EXPECT_EQ(img.encoding(), "16UC1");
  uint16_t mm;
  std::memcpy(&mm, img.data().data(), 2);
  EXPECT_EQ(mm, 1235);  // 12345 tenths of a millimetre
  RosCameraInfo info;
  CameraInfo(f, ids.optical, &info);
  EXPECT_EQ(info.k()[0], 500);
  EXPECT_EQ(info.k()[2], 1);
  EXPECT_EQ(info.p()[10], 1);
  RosTfMessage tf;
  CameraTransform(f, ids, &tf);
  ASSERT_EQ(tf.transforms().size(), 1u);
  EXPECT_EQ(tf.transforms()[0].header().frame_id(), "map");
  EXPECT_EQ(tf.transforms()[0].child_frame_id(), "robot_0/camera_link");
  // map_T_link * link_T_optical is the frame's pose again.
  std::string why;
  RgbdAssembler check({}, nullptr);
  check.AddTf(tf, false);
  RosTfMessage st;
  StaticCameraTransform(ids, &st);
  check.AddTf(st, true);
  Eigen::Isometry3d t;
  ASSERT_TRUE(check.tf().Lookup("map", ids.optical, 1700000000LL * kSec + 5, &t, &why)) << why;
  EXPECT_TRUE(Near(t, Pose(3, 0, 0, 0), 1e-9));
  RosDetections dets;
  FrameDetections(f, ids.optical, &dets);
  ASSERT_EQ(dets.detections().size(), 1u);
  const auto& d = dets.detections()[0];
  EXPECT_EQ(d.results()[0].hypothesis().class_id(), "Mug");
  EXPECT_DOUBLE_EQ(d.results()[0].hypothesis().score(), 0.75);
  EXPECT_DOUBLE_EQ(d.bbox().center().position().x(), 14.5);
  EXPECT_DOUBLE_EQ(d.bbox().size_x(), 10);
  EXPECT_DOUBLE_EQ(d.bbox().size_y(), 20);
}

TEST(Ros2Convert, ADetectorsDetectionsAsVisionMsgs) {
  msg::Detections d;
  d.robot_id("robot_0");
  d.stamp().sec(1700000001);
  msg::Detection2D x;
  x.label("chair");
  x.class_id(62);
  x.score(0.5f);
  x.u_min(0);
  x.v_min(0);
  x.u_max(639);
  x.v_max(479);
  d.detections().push_back(x);
  RosDetections out;
  DetectorDetections(d, "robot_0/camera_color_optical_frame", &out);
  ASSERT_EQ(out.detections().size(), 1u);
  EXPECT_EQ(out.header().stamp().sec(), 1700000001);
  EXPECT_EQ(out.detections()[0].results()[0].hypothesis().class_id(), "chair");
  EXPECT_DOUBLE_EQ(out.detections()[0].bbox().size_x(), 640);
  EXPECT_DOUBLE_EQ(out.detections()[0].bbox().center().position().y(), 239.5);
}

TEST(Ros2Convert, MemoryAndHealthAsRos2SeesThem) {
  msg::MemoryState s;
  s.robot_id("robot_0");
  msg::Entity mug, table;
  mug.id(7);
  mug.name("mug_7");
  mug.category("mug");
  mug.centroid().x(1);
  table.id(2);
  table.name("table_2");
  table.category("table");
  table.is_static(true);
  table.state("open");
  s.entities().push_back(mug);
  s.entities().push_back(table);
  RosMarkers m;
  MemoryMarkers(s, &m);
  namespace mk = visualization_msgs::msg::dds_::Marker_Constants;
  ASSERT_EQ(m.markers().size(), 2u + 4u);
  EXPECT_EQ(m.markers()[0].action(), mk::DELETEALL);
  EXPECT_EQ(m.markers()[2].type(), mk::SPHERE);
  EXPECT_EQ(m.markers()[2].header().frame_id(), "map");
  EXPECT_EQ(m.markers()[2].id(), 7);
  EXPECT_DOUBLE_EQ(m.markers()[2].pose().position().x(), 1);
  EXPECT_EQ(m.markers()[3].type(), mk::TEXT_VIEW_FACING);
  EXPECT_EQ(m.markers()[3].text(), "mug_7");
  EXPECT_EQ(m.markers()[4].type(), mk::CUBE);
  EXPECT_EQ(m.markers()[5].text(), "table_2 (open)");

  msg::Health h;
  h.service("memory");
  h.instance("memory@vm:1");
  h.state(msg::SERVICE_DEGRADED);
  h.last_error("frame 3: bad pose");
  msg::Counter c;
  c.name("frames");
  c.value(12);
  h.counters().push_back(c);
  RosDiagnostics diag;
  HealthDiagnostics(h, &diag);
  ASSERT_EQ(diag.status().size(), 1u);
  const auto& st = diag.status()[0];
  EXPECT_EQ(st.level(), diagnostic_msgs::msg::dds_::DiagnosticStatus_Constants::WARN);
  EXPECT_EQ(st.name(), "mnemo/memory");
  EXPECT_EQ(st.message(), "degraded: frame 3: bad pose");
  EXPECT_EQ(st.hardware_id(), "memory@vm:1");
  EXPECT_EQ(st.values().back().key(), "frames");
  EXPECT_EQ(st.values().back().value(), "12");
}

}  // namespace
}  // namespace mnemo::ros2
