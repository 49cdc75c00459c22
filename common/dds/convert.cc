#include "dds/convert.h"

namespace mnemo::dds {

msg::Time ToMsgTime(std::chrono::system_clock::time_point t) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  msg::Time out;
  out.sec(ns / 1000000000);
  out.nanosec(static_cast<uint32_t>(ns % 1000000000));
  return out;
}

msg::Time NowTime() { return ToMsgTime(std::chrono::system_clock::now()); }

std::chrono::system_clock::time_point FromMsgTime(const msg::Time& t) {
  return std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::nanoseconds(t.sec() * 1000000000 + t.nanosec())));
}

double ToSeconds(const msg::Time& t) { return static_cast<double>(t.sec()) + t.nanosec() * 1e-9; }

msg::Vector3 ToMsg(const Eigen::Vector3d& v) {
  msg::Vector3 out;
  out.x(v.x());
  out.y(v.y());
  out.z(v.z());
  return out;
}

Eigen::Vector3d FromMsg(const msg::Vector3& v) { return {v.x(), v.y(), v.z()}; }

msg::Pose ToMsg(const Eigen::Isometry3d& pose) {
  msg::Pose out;
  out.position(ToMsg(Eigen::Vector3d(pose.translation())));
  const Eigen::Quaterniond q(pose.rotation());
  msg::Quaternion mq;
  mq.x(q.x());
  mq.y(q.y());
  mq.z(q.z());
  mq.w(q.w());
  out.orientation(mq);
  return out;
}

Eigen::Isometry3d FromMsg(const msg::Pose& pose) {
  const auto& q = pose.orientation();
  Eigen::Quaterniond quat(q.w(), q.x(), q.y(), q.z());
  if (quat.squaredNorm() == 0.0) quat = Eigen::Quaterniond::Identity();
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = quat.normalized().toRotationMatrix();
  out.translation() = FromMsg(pose.position());
  return out;
}

}  // namespace mnemo::dds
