#pragma once
// The simulated robot side of camera_source, without DDS: a World in a generated home, rendering
// a frame at every view a skill passes through, judging steps and tasks. The node feeds it
// actions/tasks/assignments and publishes what it returns.
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/failure_cause.h"

#include "world/detector.h"
#include "world/renderer.h"
#include "world/tasks.h"
#include "world/world.h"

namespace mnemo::camera_source {

struct SimOptions {
  uint64_t home_seed = 0;
  world::HomeOptions home;
  world::WorldOptions world;
  int width = 320, height = 240;
  world::DetectorOptions detector;  ///< faults = false: the ground-truth detector
  world::NoiseOptions noise;
  bool depth_noise = true;
  /// Localisation error (world.localisation) on frames and robot state; off: perfect poses.
  bool pose_noise = true;
};

/// One rendered frame with what the robot believes (noisy pose) and, for evaluation, the truth.
struct SimFrame {
  uint64_t seq = 0;
  int64_t stamp_ns = 0;                    ///< when it was taken, ns since the epoch; 0: when published
  Eigen::Isometry3d world_T_camera;        ///< the localisation estimate (what the robot believes)
  Eigen::Isometry3d true_world_T_camera;
  world::CameraModel camera;
  world::RenderedFrame image;              ///< rgb, depth (noisy), instance (truth)
  std::vector<uint16_t> mask;              ///< detector label image
  std::vector<world::Detection> detections;
  std::vector<int> visible_objects;        ///< truth: objects with enough pixels in view
};

struct StepReport {
  bool success = false;
  uint32_t calls_executed = 0;
  FailureCause cause = FailureCause::kNone;
  std::string failure_reason;
  std::string seen_instead;  ///< a failed pick: what the close look (world::CloseLook) labels the object at the spot
  double travel_m = 0;
  std::vector<Eigen::Vector2d> route;  ///< the floor path driven by the step's calls (world frame, m)
  bool target_reached = false;  ///< step-level feedback: target state (or, without one, success)
  std::string target_reason;
  bool episode_done = false;    ///< a Done[] call ran
};

struct TaskReport {
  bool known = false;           ///< a task was given for this episode
  world::Evaluation evaluation;
  uint32_t planning_cycles = 0;
  uint32_t rearrangements = 0;
  uint32_t extraneous = 0;
  uint32_t sim_steps = 0;
  double travel_m = 0;
};

class SimSource {
 public:
  using FrameSink = std::function<void(const SimFrame&)>;

  /// `sink` receives every frame, synchronously, on the caller's thread.
  SimSource(const SimOptions& options, FrameSink sink);

  /// New episode in home `seed` (the configured seed when nullopt), optionally from a snapshot.
  /// False with `error` when the snapshot does not fit the home.
  bool Reset(std::optional<uint64_t> seed, const std::string& episode_id, const world::WorldState* snapshot,
             std::string* error);
  /// The task whose goals judge this episode.
  void SetTask(const world::Task& task);

  /// Renders and emits the current view (e.g. on start).
  void EmitCurrentView();
  /// Executes a step (its calls in order, stopping at the first failure), emitting frames along
  /// the way, and judges it against `target` (may be empty).
  StepReport ExecuteStep(const std::vector<world::SkillCall>& calls, const std::vector<world::Predicate>& target);
  TaskReport JudgeTask() const;

  const world::World& world() const { return *world_; }
  const world::Home& home() const { return world_->home(); }
  const std::string& episode_id() const { return episode_id_; }
  const std::set<int>& observed_objects() const { return observed_; }
  const std::vector<int>& last_visible() const { return last_visible_; }
  uint64_t frames_emitted() const { return seq_; }

 private:
  void Emit(const world::RobotPose& view);

  SimOptions options_;
  FrameSink sink_;
  std::unique_ptr<world::World> world_;
  std::unique_ptr<world::Renderer> renderer_;
  world::Rng rng_;
  SimFrame frame_;  // reused buffers
  uint64_t seq_ = 0;
  std::string episode_id_;
  std::optional<world::Task> task_;
  std::set<int> observed_;
  std::vector<int> last_visible_;
  world::DetectorOptions detector_;  // options_.detector, seeded for the current home
  std::set<int> in_view_;      // seen from in_view_xy_ (the base position of the latest views)
  Eigen::Vector2d in_view_xy_;
  uint32_t planning_cycles_ = 0, rearrangements_ = 0, extraneous_ = 0;
  double travel_m_ = 0;
};

}  // namespace mnemo::camera_source
