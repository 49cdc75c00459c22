#pragma once
// The memory service without DDS: per robot (a tenant) M^t, its proposer and its episode, fed the
// inputs a memory node receives, in their arrival order, on one thread. Its outputs go to a
// MemoryPort: each frame's ops (mnemo/memory/updates) and the entity list (mnemo/memory/state).
//
// MemoryState doubles as the acknowledgment readers wait on: `frame_seq` is the newest frame
// consumed, `last_action_id` the newest action result applied (a simulated camera paces its frames
// on the first, the planner its next step on both). So every input that consumes a frame or a
// result publishes a state, even when it changed nothing.
//
// Topics are not ordered with each other: a frame may overtake its episode's map, a result its
// action, detections their frame. Each is held (bounded) until its partner comes.
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/policy_versions.h"
#include "core/service_context.h"
#include "core/tenants.h"
#include "detections.h"
#include "geometric_proposer.h"
#include "memory.h"
#include "mnemo/config/memory.pb.h"
#include "mnemo/msg/memory.h"
#include "mnemo/msg/perception.h"
#include "mnemo/msg/planning.h"
#include "mnemo/msg/sensor.h"
#include "mnemo/msg/training.h"
#include "mnemo/msg/world.h"
#include "vlm_proposer.h"

namespace mnemo::memory {

/// What the service needs of its node: where its messages go, and two facts of the node's world.
class MemoryPort {
 public:
  virtual ~MemoryPort() = default;
  virtual void PublishUpdate(const msg::MemoryUpdate& u) = 0;
  virtual void PublishState(const msg::MemoryState& s) = 0;
  /// A detector is matched on mnemo/perception/detections: a frame without detections of its own
  /// waits for the detector's (else it is consumed without ops: none can come).
  virtual bool DetectorPresent() const = 0;
  /// Seconds of a monotonic clock (the detection join's waits).
  virtual double Now() const = 0;
};

class MemoryService {
 public:
  /// `config` passed ValidateConfig. nullptr with `error` when the VLM client cannot be made.
  /// `ctx` and `port` outlive the service.
  static std::unique_ptr<MemoryService> Create(const config::MemoryConfig& config, ServiceContext& ctx, MemoryPort& port,
                                               std::string* error);
  /// Saves every robot's memory (state_dir), as a stop must.
  ~MemoryService();

  /// The memories saved in state_dir, each published once (a restarted memory acknowledges where
  /// it stopped).
  void Resume();

  void OnStaticMap(const msg::StaticMap& m);
  void OnFrame(const msg::Frame& f);
  void OnDetections(const msg::Detections& d);
  void OnRobotState(const msg::RobotState& s);
  void OnAction(const msg::Action& a);
  void OnResult(const msg::ActionResult& r);
  /// A policy from the trainer this memory follows (follow_policy; `writer` its DDS writer): its
  /// perception model's labels replace the ones every robot's proposer uses, from the next frame
  /// on. An older version from the same writer is refused as a replay, one that does not parse
  /// is refused; both counted (policies_rejected) and the last good model kept.
  void OnPolicy(const msg::PolicyUpdate& u, const std::string& writer);
  /// Frames whose detections did not come within detections_wait_s are consumed.
  void Tick();

  /// Robots with a memory here.
  size_t robots() const { return tenants_.size(); }

  /// Frames that came before their map, held per robot until it comes; past that the oldest goes.
  static constexpr size_t kMaxEarlyFrames = 8;

 private:
  struct Tenant {
    Memory memory;
    std::unique_ptr<GeometricProposer> proposer;  // frames (geometric), and always the robot's own actions
    std::unique_ptr<VlmProposer> vlm;             // frames, when proposer is vlm
    std::string episode;
    bool have_map = false;
    uint64_t frame_seq = 0;     // newest frame consumed in this episode (0: none yet)
    bool any_frame = false;
    uint64_t received_seq = 0;  // newest frame received in this episode (consumed or waiting)
    bool any_received = false;
    std::string last_action_id;  // newest action result applied
    int frames_since_save = 0;
    std::map<std::string, msg::Action> actions;      // by action_id, until their result
    std::map<std::string, msg::ActionResult> early;  // results that came before their action
    std::deque<msg::Frame> early_frames;             // frames that came before their map
    // Frames without detections of their own, waiting for a detector's (mnemo/perception/detections).
    DetectionJoin<msg::Frame, msg::Detections> join;
  };

  MemoryService(const config::MemoryConfig& config, ServiceContext& ctx, MemoryPort& port);
  Tenant* TenantFor(const std::string& robot);
  /// Applies `f` with `dets` over `mask` (a label image; nullptr: no detections), or the VLM.
  void ApplyFrame(const std::string& robot, Tenant& t, const msg::Frame& f, std::vector<DetectionView> dets,
                  const uint16_t* mask);
  void ApplyFrameVlm(const std::string& robot, Tenant& t, const msg::Frame& f, const FrameView& view,
                     const std::vector<DetectionView>& dets);
  /// Frame `seq` consumed without ops (refused, or its detections never came): acknowledged.
  void Consumed(const std::string& robot, Tenant& t, uint64_t seq);
  /// Applies the frames of `t` whose detections came, or whose wait ran out (consumed only).
  void DrainJoin(const std::string& robot, Tenant& t);
  void ApplyResult(Tenant& t, const msg::Action& a, const msg::ActionResult& r);
  void Publish(const std::string& robot, Tenant& t, const std::vector<Op>& ops, const std::string& text);
  void Save(const std::string& robot, Tenant& t);
  std::string StatePath(const std::string& robot) const;
  void Reject(const std::string& what, const std::string& why) { ctx_.Reject("inputs_rejected", what, why); }

  config::MemoryConfig config_;
  ServiceContext& ctx_;
  MemoryPort& port_;
  Tenants<Tenant> tenants_;
  std::shared_ptr<llm::ChatClient> vlm_client_;  // proposer vlm; shared by every robot's VlmProposer
  // perception_file's, then the newest followed policy's; shared by every robot's proposer.
  std::shared_ptr<const planning::LabelModel> labels_;
  PolicyVersions policy_versions_;
  RateLimitedLog drop_log_;
  RateLimitedLog vlm_log_;
};

}  // namespace mnemo::memory
