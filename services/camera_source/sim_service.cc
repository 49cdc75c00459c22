#include "sim_service.h"

#include <thread>

#include "camera_source_config.h"
#include "camera_source_msg.h"
#include "dds/validate.h"
#include "dds/world_msg.h"
#include "memory_ack_wait.h"

namespace mnemo::camera_source {

SimService::SimService(const config::CameraSourceConfig& config, ServiceContext& ctx, SimPort& port)
    : config_(config), ctx_(ctx), port_(port) {
  sim_ = std::make_unique<SimSource>(SimOptionsFrom(config_), [this](const SimFrame& f) { OnFrame(f); });
}

void SimService::OnFrame(const SimFrame& f) {
  const FrameSlot slot = SlotFor(f.seq, episode_first_seq_, static_cast<uint64_t>(config_.sim().frames_in_flight()));
  port_.WaitForMemory(episode_id_, slot.frame_seq, slot.any_frame);
  if (config_.sim().frame_rate_hz() > 0) {
    // Pace like a camera: at most frame_rate_hz while a skill executes.
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / config_.sim().frame_rate_hz()));
    const auto now = std::chrono::steady_clock::now();
    if (next_frame_ > now) std::this_thread::sleep_until(next_frame_);
    next_frame_ = std::max(now, next_frame_) + period;
  }
  last_frame_seq_ = f.seq;
  port_.PublishFrame(f, episode_id_);
}

void SimService::PublishState(const std::vector<Eigen::Vector2d>& route) {
  port_.PublishRobotState(RobotStateOf(sim_->world(), config_.robot_id(), episode_id_, last_frame_seq_));
  if (config_.sim().publish_ground_truth()) {
    port_.PublishGroundTruth(GroundTruthOf(*sim_, config_.robot_id(), episode_id_, last_frame_seq_, route));
  }
}

void SimService::Start() { StartEpisode(); }

void SimService::StartEpisode() {
  port_.PublishMap(StaticMapOf(sim_->world(), config_.robot_id(), episode_id_));
  episode_first_seq_ = sim_->frames_emitted();
  sim_->EmitCurrentView();
  port_.WaitForMemory(episode_id_, last_frame_seq_, false);
  PublishState();
}

void SimService::OnAction(const msg::Action& a) {
  // The answer belongs to the action's episode: a stale action (one sent to an episode this robot
  // has left, e.g. while it hung) is refused under its own episode, never counted in the new one.
  const std::string answered = a.episode_id().empty() ? episode_id_ : a.episode_id();
  std::vector<world::SkillCall> calls;
  std::string malformed = dds::Check(a);
  CallsOf(a, &calls, &malformed);
  if (!a.episode_id().empty() && a.episode_id() != episode_id_) {
    malformed = "episode " + a.episode_id() + " is not the current one (" + episode_id_ + ")";
  }
  StepReport r;
  if (!malformed.empty()) {
    Reject("action '" + a.action_id() + "'", malformed);
    r.cause = FailureCause::kBadCall;
    r.failure_reason = "malformed action: " + malformed;
    r.target_reason = r.failure_reason;
  } else {
    r = sim_->ExecuteStep(calls, dds::GoalsToWorld(a.target_state()));
    ctx_.counters().Add(r.success ? "steps_succeeded" : "steps_failed");
    port_.WaitForMemory(episode_id_, last_frame_seq_, false);  // the result follows the step's last frame
  }
  const msg::ActionResult res =
      ResultOf(r, config_.robot_id(), answered, a.action_id(), sim_->world().state().steps, last_frame_seq_);
  PublishState(r.route);
  port_.PublishResult(res);
  port_.PublishStepFeedback(StepFeedbackOf(r, config_.robot_id(), answered, a.action_id()));
  if (r.episode_done) {
    const msg::TaskFeedback tf = TaskFeedbackOf(sim_->JudgeTask(), config_.robot_id(), episode_id_, task_id_);
    port_.PublishTaskFeedback(tf);
    ctx_.log().info("episode {} done: success={} percent_complete={:.2f}", episode_id_, tf.success(), tf.percent_complete());
  }
}

void SimService::OnTask(const msg::Task& task) {
  const world::Task t = TaskOf(task);
  if (t.goals.empty()) {
    Reject("task '" + t.id + "'", "no goal predicates");
    return;
  }
  if (!task.episode_id().empty() && task.episode_id() != episode_id_) {
    // A task for a new episode on the same home: start it fresh.
    std::string error;
    sim_->Reset(sim_->home().seed, task.episode_id(), nullptr, &error);
    episode_id_ = task.episode_id();
    StartEpisode();
  }
  task_id_ = t.id;
  sim_->SetTask(t);
  ctx_.log().info("task {}: {}", t.id, t.instruction);
}

void SimService::OnAssignment(const msg::EpisodeAssignment& a) {
  if (!a.snapshot().empty()) {
    // Snapshots cross DDS as world.proto records; restoring from them lands with the trainer.
    Reject("assignment '" + a.assignment_id() + "'", "snapshot restore over DDS is not supported yet");
    return;
  }
  std::string error;
  if (!sim_->Reset(a.home_seed(), a.episode_id(), nullptr, &error)) {
    Reject("assignment '" + a.assignment_id() + "'", error);
    return;
  }
  episode_id_ = a.episode_id();
  if (!a.task().goals().empty()) {
    const world::Task t = TaskOf(a.task());
    task_id_ = t.id;
    sim_->SetTask(t);
  }
  ctx_.log().info("episode {} in home {}", episode_id_, a.home_seed());
  StartEpisode();
}

}  // namespace mnemo::camera_source
