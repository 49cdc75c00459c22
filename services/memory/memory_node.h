#pragma once
// The memory service's DDS edge. Multi-tenant by robot_id: each robot has its own M^t and
// proposer. Subscribes frames, robot state, static map, actions and action results; publishes
// each frame's ops (mnemo/memory/updates) and the entity list (mnemo/memory/state, transient
// local, keyed by robot). A new episode resets the robot's memory to M^0; state is saved to disk
// and restored on start.
//
// Threads: reader callbacks only check and enqueue; one worker applies every input in arrival
// order, so a slow frame never stalls the DDS listener and never reorders a robot's inputs.
// MemoryState doubles as the acknowledgment readers wait on: `frame_seq` is the newest frame
// consumed, `last_action_id` the newest action result applied (a simulated camera paces its
// frames on the first, the planner its next step on both).
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <variant>

#include "core/robot_set.h"
#include "memory_config.h"
#include "core/rate_limited_log.h"
#include "dds/endpoint.h"
#include "detections.h"
#include "geometric_proposer.h"
#include "memory.h"
#include "vlm_proposer.h"
#include "mnemo/config/memory.pb.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/perceptionPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "ros2/mirrors.h"
#include "service/service_runtime.h"

namespace mnemo::memory {


class MemoryNode {
 public:
  static std::unique_ptr<MemoryNode> Create(const config::MemoryConfig& config, ServiceRuntime& runtime, std::string* error);
  ~MemoryNode();
  int Run();

 private:
  struct Tenant {
    Memory memory;
    std::unique_ptr<GeometricProposer> proposer;  // frames (geometric), and always the robot's own actions
    std::unique_ptr<VlmProposer> vlm;             // frames, when proposer is vlm
    std::string episode;
    bool have_map = false;
    uint64_t frame_seq = 0;              // newest frame consumed in this episode (0: none yet)
    bool any_frame = false;
    uint64_t received_seq = 0;           // newest frame received in this episode (consumed or waiting)
    bool any_received = false;
    std::string last_action_id;          // newest action result applied
    int frames_since_save = 0;
    std::map<std::string, msg::Action> actions;          // by action_id, until their result
    std::map<std::string, msg::ActionResult> early;      // results that came before their action
    std::deque<msg::Frame> early_frames;                 // frames that came before their map
    // Frames without detections of their own, waiting for a detector's (mnemo/perception/detections).
    DetectionJoin<msg::Frame, msg::Detections> join;
  };
  static constexpr size_t kMaxEarlyFrames = 8;
  using Input = std::variant<msg::StaticMap, msg::Frame, msg::RobotState, msg::Action, msg::ActionResult, msg::Detections>;

  MemoryNode(const config::MemoryConfig& config, ServiceRuntime& runtime) : config_(config), rt_(runtime) {
    std::string ignored;  // validated with the config: ValidateConfig
    served_.Parse(config_.robots(), &ignored);
  }
  bool Init(std::string* error);
  void Resume();
  void Push(Input in);
  void Handle(Input& in);
  Tenant* TenantFor(const std::string& robot);
  void OnStaticMap(const msg::StaticMap& m);
  void OnFrame(const msg::Frame& f);
  /// Applies `f` with `dets` over `mask` (a label image; nullptr: no detections), or the VLM.
  void ApplyFrame(const std::string& robot, Tenant& t, const msg::Frame& f, std::vector<DetectionView> dets,
                  const uint16_t* mask);
  void OnDetections(const msg::Detections& d);
  /// Applies the frames of `t` whose detections came, or whose wait ran out (consumed only).
  void DrainJoin(const std::string& robot, Tenant& t);
  double SteadySeconds() const;
  void OnFrameVlm(const std::string& robot, Tenant& t, const msg::Frame& f, const FrameView& view,
                  const std::vector<DetectionView>& dets);
  void OnRobotState(const msg::RobotState& s);
  void OnAction(const msg::Action& a);
  void OnResult(const msg::ActionResult& r);
  void ApplyResult(Tenant& t, const msg::Action& a, const msg::ActionResult& r);
  void Publish(const std::string& robot, Tenant& t, const std::vector<Op>& ops, const std::string& text);
  void Save(const std::string& robot, Tenant& t);
  void Reject(const std::string& what, const std::string& why) { rt_.Reject("inputs_rejected", what, why); }
  std::string StatePath(const std::string& robot) const;

  config::MemoryConfig config_;
  RobotSet served_;  // config_.robots(), parsed once (validated with the config)
  ServiceRuntime& rt_;
  std::map<std::string, Tenant> tenants_;  // worker thread only

  std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<Input> queue_;
  size_t queued_frames_ = 0;
  RateLimitedLog drop_log_;
  RateLimitedLog write_log_;
  RateLimitedLog vlm_log_;
  std::shared_ptr<llm::ChatClient> vlm_client_;  // proposer vlm; shared by every robot's VlmProposer
  void WriteFailed(const std::string& robot, std::string_view topic);

  std::unique_ptr<dds::Writer<msg::MemoryUpdatePubSubType>> updates_;
  std::unique_ptr<dds::Writer<msg::MemoryStatePubSubType>> state_;
  std::unique_ptr<ros2::MemoryMirror> markers_;  // ROS 2 mode: the entities as RViz markers
  std::unique_ptr<dds::Reader<msg::StaticMapPubSubType>> maps_;
  std::unique_ptr<dds::Reader<msg::FramePubSubType>> frames_;
  std::unique_ptr<dds::Reader<msg::RobotStatePubSubType>> robot_states_;
  std::unique_ptr<dds::Reader<msg::ActionPubSubType>> actions_;
  std::unique_ptr<dds::Reader<msg::ActionResultPubSubType>> results_;
  std::unique_ptr<dds::Reader<msg::DetectionsPubSubType>> detections_;
  // Each touched only by its reader's callback.
  Ownership map_owners_, state_owners_;
  std::atomic<const dds::ReaderBase*> map_reader_{nullptr}, state_reader_{nullptr};
};

}  // namespace mnemo::memory
