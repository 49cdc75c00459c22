#include "sim_source.h"

namespace mnemo::camera_source {

SimSource::SimSource(const SimOptions& options, FrameSink sink)
    : options_(options), sink_(std::move(sink)), rng_(options.home_seed ^ 0x5eedf00dull) {
  std::string error;
  Reset(std::nullopt, "episode_0", nullptr, &error);
}

bool SimSource::Reset(std::optional<uint64_t> seed, const std::string& episode_id, const world::WorldState* snapshot,
                      std::string* error) {
  const uint64_t s = seed.value_or(options_.home_seed);
  auto wopts = options_.world;
  wopts.seed = s ^ 0x9e3779b9ull;
  wopts.localisation.enabled = wopts.localisation.enabled && options_.pose_noise;
  auto w = std::make_unique<world::World>(world::GenerateHome(s, options_.home), wopts);
  if (snapshot && !w->Restore(*snapshot)) {
    *error = "snapshot does not fit home " + std::to_string(s);
    return false;
  }
  world_ = std::move(w);
  // Each episode's noise stream starts from its home: an episode's outcome does not depend on
  // which episodes this process ran before it.
  rng_.Seed(s ^ 0x5eedf00dull);
  detector_ = options_.detector;
  detector_.seed = s;  // faults and phantom sites belong to the home
  renderer_ = std::make_unique<world::Renderer>(world_->home(), world::CameraModel::Kinect(options_.width, options_.height));
  episode_id_ = episode_id;
  task_.reset();
  observed_.clear();
  last_visible_.clear();
  in_view_.clear();
  in_view_xy_ = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  planning_cycles_ = rearrangements_ = extraneous_ = 0;
  travel_m_ = 0;
  return true;
}

void SimSource::SetTask(const world::Task& task) {
  task_ = task;
  planning_cycles_ = rearrangements_ = extraneous_ = 0;
}

void SimSource::Emit(const world::RobotPose& view) {
  frame_.seq = seq_++;
  frame_.camera = renderer_->camera();
  // The localisation error moves on with simulated time; the frame carries the estimate.
  world_->AdvanceLocalisation(world_->options().localisation.seconds_per_view);
  frame_.true_world_T_camera = world_->CameraPose(view);
  frame_.world_T_camera = world_->EstimatedCameraPose(view);
  renderer_->Render(*world_, frame_.true_world_T_camera, &frame_.image);
  // The detector sees the noiseless instance image; depth noise comes after, as on a sensor.
  frame_.detections = world::Detect(*world_, renderer_->ids(), frame_.image, renderer_->camera(), frame_.true_world_T_camera,
                                    detector_, rng_, &frame_.mask);
  if (options_.depth_noise) world::ApplyDepthNoise(options_.noise, rng_, &frame_.image.depth_mm);
  frame_.visible_objects = world::VisibleObjects(*world_, renderer_->ids(), frame_.image, options_.detector.min_pixels);
  observed_.insert(frame_.visible_objects.begin(), frame_.visible_objects.end());
  last_visible_ = frame_.visible_objects;
  // What the camera has seen from where the base stands (a pick needs its object among it).
  if (!((view.xy - in_view_xy_).norm() <= 0.01)) {
    in_view_.clear();
    in_view_xy_ = view.xy;
  }
  in_view_.insert(frame_.visible_objects.begin(), frame_.visible_objects.end());
  sink_(frame_);
}

void SimSource::EmitCurrentView() { Emit(world_->state().robot); }

StepReport SimSource::ExecuteStep(const std::vector<world::SkillCall>& calls, const std::vector<world::Predicate>& target) {
  StepReport r;
  ++planning_cycles_;
  r.success = !calls.empty();
  if (calls.empty()) {
    r.cause = FailureCause::kBadCall;
    r.failure_reason = "the step has no skill calls";
  }
  for (const auto& call : calls) {
    const double before = task_ ? world::Evaluate(*world_, task_->goals).percent_complete : 0.0;
    if ((world_->state().robot.xy - in_view_xy_).norm() <= 0.01) {
      world_->SetInView(std::vector<int>(in_view_.begin(), in_view_.end()));
    } else {
      world_->SetInView(std::vector<int>{});  // nothing seen from here yet
    }
    const auto outcome = world_->Execute(call);
    r.travel_m += outcome.travel_m;
    r.route.insert(r.route.end(), outcome.route.begin(), outcome.route.end());
    for (const auto& v : outcome.views) Emit(v);
    if (!outcome.success) {
      r.success = false;
      r.cause = outcome.cause;
      r.failure_reason = outcome.reason;
      if (outcome.cause == FailureCause::kNotFound) {
        // The robot's close look at the spot is a detector pass of its own, with its errors; the
        // reason says what it saw, a category or nothing, never what is really there.
        r.seen_instead = world::CloseLook(*world_, outcome.seen_object, world_->CameraPose(world_->state().robot), detector_);
        r.failure_reason += "; a close look there saw " + (r.seen_instead.empty() ? std::string("nothing") : "a " + r.seen_instead);
      }
      break;
    }
    ++r.calls_executed;
    if (call.skill == world::Skill::kPlace) {
      ++rearrangements_;
      const double after = task_ ? world::Evaluate(*world_, task_->goals).percent_complete : 0.0;
      if (after <= before) ++extraneous_;
    }
    if (call.skill == world::Skill::kDone) r.episode_done = true;
  }
  travel_m_ += r.travel_m;
  if (target.empty()) {
    r.target_reached = r.success;
    r.target_reason = r.success ? "" : r.failure_reason;
  } else {
    const auto ev = world::Evaluate(*world_, target);
    r.target_reached = ev.success;
    if (!ev.unknown.empty()) {
      r.target_reason = "target names unknown '" + ev.unknown + "'";
    } else if (!ev.success) {
      r.target_reason = std::to_string(ev.satisfied) + " of " + std::to_string(ev.total) + " target predicates hold";
    }
  }
  return r;
}

TaskReport SimSource::JudgeTask() const {
  TaskReport t;
  t.known = task_.has_value();
  if (task_) t.evaluation = world::Evaluate(*world_, task_->goals);
  t.planning_cycles = planning_cycles_;
  t.rearrangements = rearrangements_;
  t.extraneous = extraneous_;
  t.sim_steps = world_->state().steps;
  t.travel_m = travel_m_;
  return t;
}

}  // namespace mnemo::camera_source
