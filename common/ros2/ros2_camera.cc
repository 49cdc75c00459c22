#include "ros2/ros2_camera.h"

#include <cmath>

namespace mnemo::ros2 {
namespace {

using namespace dds::topics;

bool RosName(const std::string& s) { return s.size() > 1 && s[0] == '/' && s.find(' ') == std::string::npos; }

// `spec` under the configured ROS 2 name, and best effort when asked.
dds::TopicSpec Configured(dds::Participant& p, const dds::TopicSpec& spec, const std::string& ros_name, bool best_effort) {
  if ("rt" + ros_name != spec.name) p.Remap(spec.name, "rt" + ros_name);
  dds::TopicSpec s = spec;
  if (best_effort && s.qos == dds::QosClass::kRosInput) s.qos = dds::QosClass::kSensorData;
  return s;
}

}  // namespace

bool ValidateRos2Camera(const config::Ros2CameraConfig& c, std::string* field, std::string* why) {
  for (const auto& [name, value] : std::initializer_list<std::pair<const char*, const std::string*>>{
           {"color_topic", &c.color_topic()}, {"depth_topic", &c.depth_topic()},
           {"camera_info_topic", &c.camera_info_topic()}, {"tf_topic", &c.tf_topic()},
           {"tf_static_topic", &c.tf_static_topic()}}) {
    if (!RosName(*value)) {
      *field = std::string("ros2.") + name;
      *why = "must be a ROS 2 topic name starting with '/', got '" + *value + "'";
      return false;
    }
  }
  if (c.map_frame().empty()) {
    *field = "ros2.map_frame";
    *why = "must name the fixed frame (\"map\")";
    return false;
  }
  if (!(c.sync_slop_s() >= 0 && c.sync_slop_s() <= 1)) {
    *field = "ros2.sync_slop_s";
    *why = "must be in [0, 1] seconds";
    return false;
  }
  if (!(c.tf_timeout_s() > 0 && c.tf_timeout_s() <= 10)) {
    *field = "ros2.tf_timeout_s";
    *why = "must be in (0, 10] seconds";
    return false;
  }
  if (!(c.depth_units_per_m() > 0 && std::isfinite(c.depth_units_per_m()))) {
    *field = "ros2.depth_units_per_m";
    *why = "must be > 0";
    return false;
  }
  if (c.episode_id().size() > 63) {
    *field = "ros2.episode_id";
    *why = "must be at most 63 characters";
    return false;
  }
  return true;
}

std::unique_ptr<Ros2Camera> Ros2Camera::Create(dds::Participant& participant, const config::Ros2CameraConfig& config,
                                               Counters* counters, RgbdAssembler::Reject reject, std::string* error) {
  if (!participant.ros2()) {
    *error = "the ROS2 backend needs ROS 2 naming (service.dds.ros2: true, or mnemo --ros2)";
    return nullptr;
  }
  RgbdAssembler::Options o;
  o.map_frame = config.map_frame();
  o.camera_frame = config.camera_frame();
  o.sync_slop_ns = static_cast<int64_t>(std::llround(config.sync_slop_s() * 1e9));
  o.tf_timeout = std::chrono::duration_cast<RgbdAssembler::Clock::duration>(std::chrono::duration<double>(config.tf_timeout_s()));
  o.depth_units_per_m = config.depth_units_per_m();
  std::unique_ptr<Ros2Camera> c(new Ros2Camera(o, std::move(reject)));
  c->counters_ = counters;
  auto& p = participant;
  const bool be = config.best_effort();
  auto* cam = c.get();
  c->tf_static_ = dds::Reader<tf2_msgs::msg::dds_::TFMessage_PubSubType>::Create(
      p, Configured(p, kRosTfStatic, config.tf_static_topic(), false),
      [cam](const RosTfMessage& m) {
        std::lock_guard<std::mutex> lock(cam->mutex_);
        cam->counters_->Add("ros2_camera/tf_static");
        cam->assembler_.AddTf(m, true);
        cam->Collect();
      },
      error);
  c->tf_ = dds::Reader<tf2_msgs::msg::dds_::TFMessage_PubSubType>::Create(
      p, Configured(p, kRosTf, config.tf_topic(), false),
      [cam](const RosTfMessage& m) {
        std::lock_guard<std::mutex> lock(cam->mutex_);
        cam->counters_->Add("ros2_camera/tf");
        cam->assembler_.AddTf(m, false);
        cam->Collect();
      },
      error);
  if (!c->tf_static_ || !c->tf_) return nullptr;
  c->info_ = dds::Reader<sensor_msgs::msg::dds_::CameraInfo_PubSubType>::Create(
      p, Configured(p, kRosCameraInfo, config.camera_info_topic(), be),
      [cam](const RosCameraInfo& m) {
        std::lock_guard<std::mutex> lock(cam->mutex_);
        cam->counters_->Add("ros2_camera/camera_info");
        cam->assembler_.AddCameraInfo(m);
        cam->Collect();
      },
      error);
  c->depth_ = dds::Reader<sensor_msgs::msg::dds_::Image_PubSubType>::Create(
      p, Configured(p, kRosCameraDepth, config.depth_topic(), be),
      [cam](const RosImage& m) {
        const auto now = RgbdAssembler::Clock::now();
        std::lock_guard<std::mutex> lock(cam->mutex_);
        cam->counters_->Add("ros2_camera/depth");
        cam->assembler_.AddDepth(m, now);
        cam->Collect();
      },
      error);
  c->color_ = dds::Reader<sensor_msgs::msg::dds_::Image_PubSubType>::Create(
      p, Configured(p, kRosCameraColor, config.color_topic(), be),
      [cam](const RosImage& m) {
        const auto now = RgbdAssembler::Clock::now();
        std::lock_guard<std::mutex> lock(cam->mutex_);
        cam->counters_->Add("ros2_camera/color");
        cam->assembler_.AddColor(m, now);
        cam->Collect();
      },
      error);
  if (!c->info_ || !c->depth_ || !c->color_) return nullptr;
  return c;
}

Ros2Camera::~Ros2Camera() {
  // Readers first: no callback may touch the assembler while it goes.
  color_.reset();
  depth_.reset();
  info_.reset();
  tf_.reset();
  tf_static_.reset();
}

void Ros2Camera::Collect() {
  auto frames = assembler_.Take(RgbdAssembler::Clock::now());
  if (frames.empty()) return;
  for (auto& f : frames) ready_.push_back(std::move(f));
  cv_.notify_one();
}

bool Ros2Camera::Next(RgbdFrame* out, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!cv_.wait_for(lock, timeout, [&] { return !ready_.empty(); })) {
    Collect();  // rejects the pairs whose pose is overdue, and may finish some
    if (ready_.empty()) return false;
  }
  *out = std::move(ready_.front());
  ready_.pop_front();
  return true;
}

size_t Ros2Camera::color_writers() const { return color_ ? color_->matched() : 0; }

}  // namespace mnemo::ros2
