#include "detector_node.h"

#include "core/shutdown.h"
#include "dds/convert.h"
#include "dds/topics.h"
#include "detector_config.h"

namespace mnemo::detector {

std::unique_ptr<DetectorNode> DetectorNode::Create(const config::DetectorServiceConfig& config, ServiceRuntime& runtime,
                                                   std::string* error) {
  std::unique_ptr<DetectorNode> n(new DetectorNode(config, runtime));
  if (!n->Init(error)) return nullptr;
  return n;
}

DetectorNode::~DetectorNode() { frames_.reset(); }

bool DetectorNode::Init(std::string* error) {
  std::string ignored;  // validated with the config
  served_.Parse(config_.robots(), &ignored);
  auto detector = MakeDetector(config_, error);
  if (!detector) return false;
  rt_.log().info("detector {} is ready", detector->Name());
  DetectorServiceOptions o;
  o.household_labels = config_.labels() == "mnemo";
  o.depth_masks = config_.depth_mask().enabled();
  o.depth_mask = DepthMaskOptionsFrom(config_.depth_mask());
  o.min_score = static_cast<float>(config_.min_score());
  o.max_detections = static_cast<size_t>(config_.max_detections());
  service_ = std::make_unique<DetectorService>(std::move(detector), o);
  detections_ = dds::Writer<msg::DetectionsPubSubType>::Create(rt_.participant(), dds::topics::kDetections, error);
  if (!detections_) return false;
  if (rt_.participant().ros2() && !(mirror_ = ros2::DetectionsMirror::Create(rt_.participant(), &rt_.counters(), error))) {
    return false;
  }
  frames_ = rt_.Subscribe<msg::FramePubSubType>(dds::topics::kFrames, [this](const msg::Frame& f) { OnFrame(f); }, error);
  return frames_ != nullptr;
}

void DetectorNode::OnFrame(const msg::Frame& f) {
  if (!f.mask().empty()) {
    rt_.counters().Add("frames_with_own_detections");  // the simulated camera's: nothing to do
    return;
  }
  const std::string robot = f.robot_id().to_string();
  if (!served_.Serves(robot)) return;
  if (f.color_encoding() != "rgb8" || f.color().size() != size_t(f.intrinsics().width()) * f.intrinsics().height() * 3) {
    rt_.Reject("frames_without_rgb8", "frame " + std::to_string(f.seq()) + " of " + robot, "colour is not rgb8 of width*height*3 bytes");
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& q = waiting_[robot];
    if (q.size() >= kMaxWaitingFrames) {
      q.pop_front();
      rt_.counters().Add("frames_skipped_busy");  // the model is slower than the camera
    }
    q.push_back(f);
  }
  cv_.notify_one();
}

bool DetectorNode::Detect(const msg::Frame& f) {
  const auto& k = f.intrinsics();
  const Image image{static_cast<int>(k.width()), static_cast<int>(k.height()), f.color().data()};
  const DepthImage depth{f.depth().size() == size_t(k.width()) * k.height() * 2 ? reinterpret_cast<const uint16_t*>(f.depth().data())
                                                                                : nullptr,
                         k.depth_scale()};
  std::vector<Detection> found;
  std::string error;
  if (!service_->Process(image, depth, &found, &error)) {
    rt_.counters().Add("model_failures");
    rt_.health().SetLastError("model: " + error);
    rt_.log().error("frame {} of {}: {}", f.seq(), f.robot_id().to_string(), error);
    return false;
  }
  auto& m = out_;
  m.robot_id(f.robot_id());
  m.episode_id(f.episode_id());
  m.frame_seq(f.seq());
  m.stamp(f.stamp());
  m.detector(service_->detector().Name().substr(0, 63));
  m.width(k.width());
  m.height(k.height());
  m.inference_ms(static_cast<float>(service_->last_inference_ms()));
  m.detections().clear();
  for (const auto& d : found) {
    msg::Detection2D md;
    md.label(d.label.substr(0, 47));
    md.class_id(d.class_id);
    md.score(d.score);
    md.u_min(static_cast<uint16_t>(d.u_min));
    md.v_min(static_cast<uint16_t>(d.v_min));
    md.u_max(static_cast<uint16_t>(d.u_max));
    md.v_max(static_cast<uint16_t>(d.v_max));
    md.mask_rle(d.mask_rle);
    m.detections().push_back(std::move(md));
  }
  rt_.counters().Add("frames_detected");
  rt_.counters().Add("detections", static_cast<int64_t>(found.size()));
  rt_.counters().Add("inference_us", static_cast<int64_t>(service_->last_inference_ms() * 1000));
  rt_.counters().Get("dropped_not_household") = static_cast<int64_t>(service_->dropped_not_household());
  if (!detections_->Write(m)) {
    rt_.counters().Add("writes_failed/" + std::string(dds::topics::kDetections.name));
    rt_.log().warn("DDS refused the detections of frame {}", f.seq());
  }
  if (mirror_) mirror_->OnDetections(m);
  return true;
}

int DetectorNode::Run() {
  rt_.AnnounceReady();
  while (!ShutdownRequested()) {
    msg::Frame f;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_for(lock, std::chrono::milliseconds(100), [this] { return !waiting_.empty(); });
      if (waiting_.empty()) continue;
      // The robot whose next frame waited longest (by source stamp), so that no robot starves.
      auto next = waiting_.begin();
      for (auto it = waiting_.begin(); it != waiting_.end(); ++it) {
        const auto& a = it->second.front().stamp();
        const auto& b = next->second.front().stamp();
        if (a.sec() < b.sec() || (a.sec() == b.sec() && a.nanosec() < b.nanosec())) next = it;
      }
      f = std::move(next->second.front());
      next->second.pop_front();
      if (next->second.empty()) waiting_.erase(next);
    }
    if (!Detect(f)) return kExitFailure;
  }
  return kExitOk;
}

}  // namespace mnemo::detector
