#include "ros2_backend.h"

#include "camera_source_config.h"
#include "camera_source_msg.h"
#include "core/shutdown.h"
#include "dds/participant.h"

namespace mnemo::camera_source {

bool ValidateServiceConfig(const config::CameraSourceConfig& c, const ConfigLoader& loader, ConfigError* error) {
  if (!ValidateConfig(c, loader, error)) return false;
  if (c.backend() != config::CameraSourceConfig::ROS2) return true;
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

std::unique_ptr<Ros2CameraNode> Ros2CameraNode::Create(const config::CameraSourceConfig& config, ServiceRuntime& runtime,
                                                       std::string* error) {
  std::unique_ptr<Ros2CameraNode> n(new Ros2CameraNode(config, runtime));
  n->edge_ = CameraEdge::Create(n->config_, runtime, /*backpressure=*/false, error);
  if (!n->edge_) return nullptr;
  // A live camera has no map of rooms and furniture: an empty one (Run) announces its episode.
  n->camera_ = ros2::Ros2Camera::Create(
      runtime.participant(), n->config_.ros2(), &runtime.counters(),
      [&runtime](const std::string& counter, const std::string& what, const std::string& why) { runtime.Reject(counter, what, why); },
      error);
  if (!n->camera_) return nullptr;
  return n;
}

int Ros2CameraNode::Run() {
  std::string episode = config_.ros2().episode_id().empty() ? "ros2-" + config_.robot_id() : config_.ros2().episode_id();
  episode = episode.substr(0, 63);
  msg::StaticMap map;
  map.robot_id(config_.robot_id());
  map.episode_id(episode);
  map.home_id("ros2:" + config_.ros2().color_topic());
  map.grid().resolution_m(0.05);
  edge_->PublishMap(map);
  // A frame written before the memory matched reaches nobody: give it a moment to match.
  if (edge_->publishes_raw() && !edge_->WaitForFrameReaders(1, std::chrono::seconds(10))) {
    rt_.log().warn("ros2: no reader of raw frames matched within 10 s; publishing anyway");
  }
  rt_.AnnounceReady();
  rt_.log().info("ros2: frames from {} + {} (poses {} -> the camera on {})", config_.ros2().color_topic(),
                 config_.ros2().depth_topic(), config_.ros2().map_frame(), config_.ros2().tf_topic());
  uint64_t seq = 0;
  ros2::RgbdFrame in;
  auto& latency = rt_.counters().Get("ros2_camera/latency_us");  // image received -> frame written, summed
  while (!ShutdownRequested()) {
    if (!camera_->Next(&in, std::chrono::milliseconds(100))) continue;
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
    edge_->PublishFrame(f, episode);
    edge_->PublishRobotState(CameraRobotStateOf(in.world_T_camera, config_.robot_id(), episode, f.seq));
    rt_.counters().Add("ros2_camera/frames");
    latency += std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - in.received).count();
  }
  return kExitOk;
}

}  // namespace mnemo::camera_source
