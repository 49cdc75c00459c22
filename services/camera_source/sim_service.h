#pragma once
// The simulated robot as a service, without DDS: it takes episode assignments, tasks and the
// planner's actions, executes each step in the simulated world (SimSource), and reports frames,
// its state, the result and the judge's step and task feedback through a SimPort. The world acts
// in truth and judges; what the robot believes of itself (RobotState) is its estimate.
//
// Back-pressure keeps rollouts lossless and deterministic: a frame waits until the memory has
// consumed all but sim.frames_in_flight of the earlier ones, an episode's first view until the
// memory has it, and a step's result until the memory consumed the step's last frame.
#include <chrono>
#include <memory>
#include <string>

#include "core/service_context.h"
#include "mnemo/config/camera_source.pb.h"
#include "mnemo/msg/feedback.h"
#include "mnemo/msg/planning.h"
#include "mnemo/msg/training.h"
#include "mnemo/msg/world.h"
#include "sim_source.h"

namespace mnemo::camera_source {

/// Where the simulated robot's outputs go (the node: DDS writers), and its memory wait.
class SimPort {
 public:
  virtual ~SimPort() = default;
  virtual void PublishFrame(const SimFrame& f, const std::string& episode) = 0;
  /// Until the memory has `episode` and consumed `frame_seq` (with `any_frame`: has the episode);
  /// false when the wait was cut short or timed out (then the robot goes on).
  virtual bool WaitForMemory(const std::string& episode, uint64_t frame_seq, bool any_frame) = 0;
  virtual void PublishRobotState(const msg::RobotState& s) = 0;
  virtual void PublishGroundTruth(const msg::GroundTruth& g) = 0;
  virtual void PublishMap(const msg::StaticMap& m) = 0;
  virtual void PublishResult(const msg::ActionResult& r) = 0;
  virtual void PublishStepFeedback(const msg::StepFeedback& f) = 0;
  virtual void PublishTaskFeedback(const msg::TaskFeedback& f) = 0;
};

class SimService {
 public:
  /// `config` passed ValidateConfig; `ctx` and `port` outlive the service.
  SimService(const config::CameraSourceConfig& config, ServiceContext& ctx, SimPort& port);

  /// The configured home's map and first view: what a robot shows when it is switched on.
  void Start();
  void OnAction(const msg::Action& a);
  void OnTask(const msg::Task& t);
  void OnAssignment(const msg::EpisodeAssignment& a);

  const std::string& episode() const { return episode_id_; }
  uint64_t last_frame_seq() const { return last_frame_seq_; }

 private:
  void OnFrame(const SimFrame& f);
  /// The episode's map, then its first view, then robot state and ground truth once the memory
  /// consumed it (a planner that waits for that state plans on the same memory every run).
  void StartEpisode();
  void PublishState(const std::vector<Eigen::Vector2d>& route = {});  // route: driven since the last state
  void Reject(const std::string& what, const std::string& why) { ctx_.Reject("inputs_rejected", what, why); }

  const config::CameraSourceConfig config_;
  ServiceContext& ctx_;
  SimPort& port_;
  std::unique_ptr<SimSource> sim_;
  std::string episode_id_ = "episode_0";
  std::string task_id_;
  uint64_t last_frame_seq_ = 0;
  uint64_t episode_first_seq_ = 0;
  std::chrono::steady_clock::time_point next_frame_{};  // frame_rate_hz pacing
};

}  // namespace mnemo::camera_source
