#pragma once
// The memory service's DDS edge: the readers push each input onto one work queue, and its worker
// hands them to the MemoryService in arrival order (a slow frame never stalls the DDS listener and
// never reorders a robot's inputs). The service's messages go out on mnemo/memory/updates and
// mnemo/memory/state (transient local, keyed by robot), and in ROS 2 mode as RViz markers.
#include <atomic>
#include <memory>
#include <string>
#include <variant>

#include "core/rate_limited_log.h"
#include "core/work_queue.h"
#include "dds/endpoint.h"
#include "memory_service.h"
#include "mnemo/config/memory.pb.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/perceptionPubSubTypes.h"
#include "mnemo/msg/plain_framePubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "ros2/mirrors.h"
#include "service/service_runtime.h"

namespace mnemo::memory {

class MemoryNode : private MemoryPort {
 public:
  static std::unique_ptr<MemoryNode> Create(const config::MemoryConfig& config, ServiceRuntime& runtime, std::string* error);
  /// The readers go first (their callbacks use the queue), then the service, which saves.
  ~MemoryNode();
  int Run();

 private:
  struct PolicyInput {
    msg::PolicyUpdate update;
    std::string writer;  // the trainer's writer (SampleMeta::writer)
  };
  using Input =
      std::variant<msg::StaticMap, msg::Frame, msg::RobotState, msg::Action, msg::ActionResult, msg::Detections, PolicyInput>;

  MemoryNode(const config::MemoryConfig& config, ServiceRuntime& runtime) : config_(config), rt_(runtime) {}
  bool Init(std::string* error);
  void Handle(Input& in);
  void PublishUpdate(const msg::MemoryUpdate& u) override;
  void PublishState(const msg::MemoryState& s) override;
  bool DetectorPresent() const override { return detections_ && detections_->matched() > 0; }
  double Now() const override;
  /// Fast DDS refused a sample (its history full past max_blocking_time): readers miss it.
  /// Counted and logged, never silent.
  void WriteFailed(const std::string& robot, std::string_view topic);

  config::MemoryConfig config_;
  ServiceRuntime& rt_;
  std::unique_ptr<MemoryService> service_;  // worker thread only, after Init
  WorkQueue<Input> queue_;
  RateLimitedLog drop_log_, write_log_;

  std::unique_ptr<dds::Writer<msg::MemoryUpdatePubSubType>> updates_;
  std::unique_ptr<dds::Writer<msg::MemoryStatePubSubType>> state_;
  std::unique_ptr<ros2::MemoryMirror> markers_;  // ROS 2 mode: the entities as RViz markers
  // Per robot, the processes its inputs must come from; outlive the readers.
  ServiceRuntime::ProcessOwnership cameras_, planners_, detectors_;
  ServiceRuntime::ProcessOwnership trainers_;  // follow_policy: the one whose policies it follows
  std::unique_ptr<dds::Reader<msg::StaticMapPubSubType>> maps_;
  std::unique_ptr<dds::Reader<msg::FramePubSubType>> frames_;
  // The same frames lent (mnemo/camera/frames_lent, a camera with publish_lent): copied out of
  // the camera's pool into the queue's Frame, colour only for the vlm proposer. Such a camera
  // also sends the copy while another process reads only mnemo/camera/frames; the memory then
  // drops whichever of the two comes second (frames_duplicate).
  std::unique_ptr<dds::LoanReader<msg::PlainFramePubSubType, std::pair<msg::Frame, dds::SampleMeta>>> lent_frames_;
  std::unique_ptr<dds::Reader<msg::RobotStatePubSubType>> robot_states_;
  std::unique_ptr<dds::Reader<msg::ActionPubSubType>> actions_;
  std::unique_ptr<dds::Reader<msg::ActionResultPubSubType>> results_;
  std::unique_ptr<dds::Reader<msg::DetectionsPubSubType>> detections_;
  std::unique_ptr<dds::Reader<msg::PolicyUpdatePubSubType>> policy_;  // follow_policy only
};

}  // namespace mnemo::memory
