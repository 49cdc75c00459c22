// camera_source's ROS2 backend: a ROS 2 RGB-D driver (RealSense, any that publishes colour,
// aligned depth, camera info and TF) as the robot's camera. Its frames go to the memory as any
// camera's; there is no simulated world, so no skills, judge or ground truth. The input side is
// common/ros2 (Ros2Camera, RgbdAssembler); this is the node's wiring.
#include "camera_source_node.h"

#include <cmath>

#include "core/shutdown.h"
#include "dds/convert.h"

namespace mnemo::camera_source {

bool ValidateRos2Backend(const config::CameraSourceConfig& c, const ConfigLoader& loader, ConfigError* error) {
  if (!c.service().dds().ros2() && !dds::Ros2FromEnvironment()) {
    *error = loader.ErrorAt(c, "backend", "ROS2 needs ROS 2 naming: service.dds.ros2: true (or mnemo --ros2)");
    return false;
  }
  std::string field, why;
  if (!ros2::ValidateRos2Camera(c.ros2(), &field, &why)) {
    *error = loader.ErrorAt(c, field, why);
    return false;
  }
  return true;
}

namespace {

// A camera alone has no base: its footprint stands in, the camera's position on the floor (z = 0)
// turned to where it looks (its optical z axis in the floor plane), which is what the memory and
// planner take from a base pose.
Eigen::Isometry3d Footprint(const Eigen::Isometry3d& world_T_camera) {
  const Eigen::Vector3d forward = world_T_camera.linear().col(2);
  const double yaw = std::hypot(forward.x(), forward.y()) > 1e-6 ? std::atan2(forward.y(), forward.x()) : 0.0;
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  base.translation() = Eigen::Vector3d(world_T_camera.translation().x(), world_T_camera.translation().y(), 0);
  return base;
}

}  // namespace

bool CameraSourceNode::InitRos2(std::string* error) {
  auto& p = rt_.participant();
  // A live camera has no map of rooms and furniture: an empty one (RunRos2) announces its episode.
  ros2_camera_ = ros2::Ros2Camera::Create(
      p, config_.ros2(), &rt_.counters(),
      [this](const std::string& counter, const std::string& what, const std::string& why) { rt_.Reject(counter, what, why); },
      error);
  return ros2_camera_ != nullptr;
}

int CameraSourceNode::RunRos2() {
  episode_id_ = config_.ros2().episode_id().empty() ? "ros2-" + config_.robot_id() : config_.ros2().episode_id();
  episode_id_ = episode_id_.substr(0, 63);
  msg::StaticMap map;
  map.robot_id(config_.robot_id());
  map.episode_id(episode_id_);
  map.home_id("ros2:" + config_.ros2().color_topic());
  map.grid().resolution_m(0.05);
  static_map_->Write(map);
  // A frame written before the memory matched reaches nobody: give it a moment to match.
  if (frames_ && !frames_->WaitForMatched(1, std::chrono::seconds(10))) {
    rt_.log().warn("ros2: no reader of raw frames matched within 10 s; publishing anyway");
  }
  rt_.AnnounceReady();
  rt_.log().info("ros2: frames from {} + {} (poses {} -> the camera on {})", config_.ros2().color_topic(),
                 config_.ros2().depth_topic(), config_.ros2().map_frame(), config_.ros2().tf_topic());
  uint64_t seq = 0;
  ros2::RgbdFrame in;
  auto& latency = rt_.counters().Get("ros2_camera/latency_us");  // image received -> frame written, summed
  while (!ShutdownRequested()) {
    if (!ros2_camera_->Next(&in, std::chrono::milliseconds(100))) continue;
    SimFrame f;
    f.seq = seq++;
    f.stamp_ns = in.stamp_ns;
    f.world_T_camera = in.world_T_camera;
    f.camera.width = in.width;
    f.camera.height = in.height;
    f.camera.fx = in.fx;
    f.camera.fy = in.fy;
    f.camera.cx = in.cx;
    f.camera.cy = in.cy;
    f.image.width = in.width;
    f.image.height = in.height;
    f.image.rgb = std::move(in.rgb);
    f.image.depth_mm = std::move(in.depth_mm);
    PublishFrame(f);
    msg::RobotState s;
    s.robot_id(config_.robot_id());
    s.episode_id(episode_id_);
    s.stamp(dds::NowTime());
    s.world_T_camera(dds::ToMsg(in.world_T_camera));
    s.world_T_base(dds::ToMsg(Footprint(in.world_T_camera)));
    s.last_frame_seq(f.seq);
    robot_state_->Write(s);
    rt_.counters().Add("ros2_camera/frames");
    latency += std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - in.received).count();
  }
  return kExitOk;
}

}  // namespace mnemo::camera_source
