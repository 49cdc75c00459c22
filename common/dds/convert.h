#pragma once
// Conversions between mnemo::msg value types and Eigen / std::chrono. Poses are target_T_source
// rigid transforms in metres.
#include <chrono>

#include <Eigen/Geometry>

#include "mnemo/msg/common.h"

namespace mnemo::dds {

/// CLOCK_REALTIME now.
msg::Time NowTime();
msg::Time ToMsgTime(std::chrono::system_clock::time_point t);
std::chrono::system_clock::time_point FromMsgTime(const msg::Time& t);
double ToSeconds(const msg::Time& t);

msg::Vector3 ToMsg(const Eigen::Vector3d& v);
Eigen::Vector3d FromMsg(const msg::Vector3& v);
msg::Pose ToMsg(const Eigen::Isometry3d& pose);
Eigen::Isometry3d FromMsg(const msg::Pose& pose);

}  // namespace mnemo::dds
