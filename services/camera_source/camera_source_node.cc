#include "camera_source_node.h"

#include <chrono>
#include <cmath>
#include <thread>
#include <tuple>

#include "camera_source_msg.h"
#include "core/ids.h"
#include "core/shutdown.h"
#include "dds/convert.h"
#include "dds/skills.h"
#include "dds/world_msg.h"
#include "frame_codec.h"

namespace mnemo::camera_source {

bool ValidateServiceConfig(const config::CameraSourceConfig& c, const ConfigLoader& loader, ConfigError* error) {
  if (!ValidateConfig(c, loader, error)) return false;
  return c.backend() != config::CameraSourceConfig::ROS2 || ValidateRos2Backend(c, loader, error);
}

CameraSourceNode::CameraSourceNode(const config::CameraSourceConfig& config, ServiceRuntime& runtime)
    : config_(config), rt_(runtime) {}

std::unique_ptr<CameraSourceNode> CameraSourceNode::Create(const config::CameraSourceConfig& config,
                                                           ServiceRuntime& runtime, std::string* error) {
  std::unique_ptr<CameraSourceNode> n(new CameraSourceNode(config, runtime));
  if (!n->Init(error)) return nullptr;
  return n;
}

CameraSourceNode::~CameraSourceNode() {
  // Readers first: no callback may push into a queue that is going away.
  actions_.reset();
  tasks_.reset();
  assignments_.reset();
  memory_acks_.reset();
}

bool CameraSourceNode::Init(std::string* error) {
  auto& p = rt_.participant();
  using namespace dds::topics;
  if (config_.publish_raw() && !(frames_ = dds::Writer<msg::FramePubSubType>::Create(p, kFrames, error))) return false;
  if (config_.publish_compressed() &&
      !(compressed_ = dds::Writer<msg::CompressedFramePubSubType>::Create(p, kCompressedFrames, error))) {
    return false;
  }
  if (!(robot_state_ = dds::Writer<msg::RobotStatePubSubType>::Create(p, kRobotState, error))) return false;
  // Every backend announces its episode with a static map (an empty one without a prior layout).
  if (!(static_map_ = dds::Writer<msg::StaticMapPubSubType>::Create(p, kStaticMap, error))) return false;
  const bool ros2_camera = config_.backend() == config::CameraSourceConfig::ROS2;
  if (p.ros2() &&
      !(frame_mirror_ = ros2::FrameMirror::Create(p, config_.robot_id(), {!ros2_camera}, &rt_.counters(), error))) {
    return false;
  }
  if (ros2_camera) return InitRos2(error);
  if (config_.backend() == config::CameraSourceConfig::REPLAY) {
    return !config_.replay().backpressure() || !frames_ || SubscribeMemoryAcks(error);
  }
  // The simulated robot takes episode assignments: it is a rollout worker, and its health says
  // which robot it is so the trainer can find it.
  rt_.health().SetRobotId(config_.robot_id());

  if (!(results_ = dds::Writer<msg::ActionResultPubSubType>::Create(p, kActionResults, error)) ||
      !(step_feedback_ = dds::Writer<msg::StepFeedbackPubSubType>::Create(p, kStepFeedback, error)) ||
      !(task_feedback_ = dds::Writer<msg::TaskFeedbackPubSubType>::Create(p, kTaskFeedback, error))) {
    return false;
  }
  if (config_.sim().publish_ground_truth() &&
      !(ground_truth_ = dds::Writer<msg::GroundTruthPubSubType>::Create(p, kGroundTruth, error))) {
    return false;
  }
  sim_ = std::make_unique<SimSource>(SimOptionsFrom(config_), [this](const SimFrame& f) { PublishFrame(f); });
  const std::string me = config_.robot_id();
  auto& counters = rt_.counters();
  // Actions are validated here rather than by Subscribe: one that names this robot and has a
  // usable action_id but is otherwise malformed is answered with a failed result (its sender
  // must not wait for it); one that cannot be addressed is only counted and logged.
  actions_ = dds::Reader<msg::ActionPubSubType>::Create(
      p, kActions,
      [this, me, &counters](const msg::Action& a) {
        std::string why;
        if (!ValidRobotId(a.robot_id(), &why) || !ValidId(a.action_id(), &why)) {
          rt_.Reject("rejected/mnemo/planner/actions/id", "action", "robot_id or action_id " + why);
          return;
        }
        if (a.robot_id() != me) return;  // another robot's
        counters.Add("actions_received");
        Push({Input::kAction, a, {}, {}});
      },
      error);
  tasks_ = rt_.Subscribe<msg::TaskPubSubType>(kTasks,
      [this, me](const msg::Task& t) {
        if (t.robot_id() == me) Push({Input::kTask, {}, t, {}});
      },
      error);
  assignments_ = rt_.Subscribe<msg::EpisodeAssignmentPubSubType>(kAssignments,
      [this, me](const msg::EpisodeAssignment& a) {
        if (a.robot_id() != me) return;
        {
          // A new episode is waiting: the step in flight (a stale one, if this robot hung) stops
          // waiting for the memory, so the assignment is not held up behind it.
          std::lock_guard<std::mutex> lock(ack_mutex_);
          ++assignments_waiting_;
        }
        ack_cv_.notify_all();
        Push({Input::kAssignment, {}, {}, a});
      },
      error);
  if (!actions_ || !tasks_ || !assignments_) return false;
  return !config_.sim().backpressure() || !frames_ || SubscribeMemoryAcks(error);
}

bool CameraSourceNode::SubscribeMemoryAcks(std::string* error) {
  using namespace dds::topics;
  const std::string me = config_.robot_id();
  // The memory's state is its acknowledgment: which episode it has and which frame it consumed.
  memory_acks_ = rt_.SubscribeWithMeta<msg::MemoryStatePubSubType>(kMemoryState,
      [this, me](const msg::MemoryState& m, const dds::SampleMeta& meta) {
        if (m.robot_id() != me) return;
        // Only the memory that serves this robot acknowledges its frames.
        if (!rt_.Owns(ack_owners_, ack_reader_, kMemoryState.name, me, meta.writer)) return;
        rt_.counters().Add("memory_acks");
        {
          std::lock_guard<std::mutex> lock(ack_mutex_);
          ack_episode_ = m.episode_id();
          ack_frame_ = m.frame_seq();
          ++acks_heard_;
        }
        ack_cv_.notify_all();
      },
      error);
  if (!memory_acks_) return false;
  ack_reader_ = memory_acks_.get();
  return true;
}

bool CameraSourceNode::WaitForMemory(uint64_t frame_seq, bool any_frame) {
  if (!memory_acks_ || memory_acks_->matched() == 0) return true;  // no memory serves this robot
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(config_.sim().memory_ack_timeout_s() * 1000));
  std::unique_lock<std::mutex> lock(ack_mutex_);
  const uint64_t acks_before = acks_heard_;
  const bool ok = ack_cv_.wait_for(lock, timeout, [&] {
    return ShutdownRequested() || assignments_waiting_ > 0 ||
           (ack_episode_ == episode_id_ && (any_frame || ack_frame_ >= frame_seq));
  });
  if (ok && assignments_waiting_ > 0) {
    rt_.counters().Add("memory_waits_cut_by_assignment");
    return false;
  }
  if (!ok) {
    rt_.counters().Add("memory_ack_timeouts");
    ack_log_.Warn(rt_.log(), "memory did not consume frame " + std::to_string(frame_seq) + " of " + episode_id_ +
                                 " within " + std::to_string(config_.sim().memory_ack_timeout_s()) + " s; going on");
    silent_waits_ = acks_heard_ == acks_before ? silent_waits_ + 1 : 0;
  } else {
    silent_waits_ = 0;
  }
  if (silent_waits_ >= 2 && frames_ && frames_->matched() > 0) {
    silent_waits_ = 0;
    lock.unlock();
    ResetFramesWriter("the memory was silent through two waits of " + std::to_string(config_.sim().memory_ack_timeout_s()) + " s");
  }
  return ok;
}

bool CameraSourceNode::ResetFramesWriter(const std::string& why) {
  // Fast DDS 2.9.1's data-sharing writer can stop delivering for good after a reader's process
  // was SIGKILLed: writes fail (why inside Fast DDS is not isolated) or reach nobody
  // (docs/known-issues.md, "Restarts after SIGKILL"). A new writer is a new pool; the readers
  // match it as a new endpoint.
  const size_t readers = frames_ ? frames_->matched() : 0;
  rt_.counters().Add("frame_writer_resets");
  rt_.log().warn("re-creating the frames writer ({} reader(s) matched): {}", readers, why);
  frames_.reset();
  std::string error;
  frames_ = dds::Writer<msg::FramePubSubType>::Create(rt_.participant(), dds::topics::kFrames, &error);
  if (!frames_) {
    rt_.counters().Add("frame_writer_failures");
    rt_.log().error("re-creating the frames writer: {}", error);
    return false;
  }
  // The readers had the old writer; a frame written before they match the new one is lost.
  if (readers > 0) frames_->WaitForMatched(readers, std::chrono::seconds(5));
  return true;
}

void CameraSourceNode::Push(Input in) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(in));
  }
  cv_.notify_one();
}

void CameraSourceNode::Reject(const std::string& what, const std::string& why) { rt_.Reject("inputs_rejected", what, why); }

void CameraSourceNode::PublishFrame(const SimFrame& f) {
  if (memory_acks_) {
    // Back-pressure: at most frames_in_flight frames the memory has not consumed yet. The first
    // frames of an episode need only the memory to have the episode's map (M^0).
    const uint64_t k = static_cast<uint64_t>(config_.sim().frames_in_flight());
    const bool first = f.seq < episode_first_seq_ + k;
    WaitForMemory(first ? 0 : f.seq - k, first);
  }
  if (config_.backend() == config::CameraSourceConfig::SIM && config_.sim().frame_rate_hz() > 0) {
    // Pace like a camera: at most frame_rate_hz while a skill executes.
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / config_.sim().frame_rate_hz()));
    const auto now = std::chrono::steady_clock::now();
    if (next_frame_ > now) std::this_thread::sleep_until(next_frame_);
    next_frame_ = std::max(now, next_frame_) + period;
  }
  rt_.counters().Add("frames");
  // A frame written while no reader is matched reaches nobody; it is not lost between camera
  // and memory (there is no memory yet, e.g. the view at start-up), but it is counted.
  if (frames_ && frames_->matched() == 0) rt_.counters().Add("frames_without_reader");
  last_frame_seq_ = f.seq;
  const msg::CameraIntrinsics k = IntrinsicsOf(f);
  const msg::Time stamp = StampOf(f);
  if (frames_ || (frame_mirror_ && frame_mirror_->AnyReader())) {
    auto& m = frame_msg_;  // kept: its buffers are reused frame after frame
    FillFrame(f, config_.robot_id(), episode_id_.substr(0, 63), stamp, k, &m);
    if (frames_ && !frames_->Write(m)) {
      rt_.counters().Add("frames_not_written");
      if (ResetFramesWriter("writing frame " + std::to_string(f.seq) + " failed") && !frames_->Write(m)) {
        rt_.counters().Add("frames_not_written_after_reset");
      }
    }
    if (frame_mirror_) frame_mirror_->OnFrame(m);  // after the memory's frame: it must not wait for them
  }
  if (compressed_) {
    msg::CompressedFrame c;
    std::string error;
    if (!CompressFrame(f, config_.robot_id(), episode_id_, stamp, k, config_.jpeg_quality(), &c, &error)) {
      Reject("frame " + std::to_string(f.seq), error);
    } else {
      compressed_->Write(c);
    }
  }
}

void CameraSourceNode::PublishRobotState() {
  robot_state_->Write(RobotStateOf(sim_->world(), config_.robot_id(), episode_id_, last_frame_seq_));
}

void CameraSourceNode::PublishGroundTruth() {
  if (ground_truth_) ground_truth_->Write(GroundTruthOf(*sim_, config_.robot_id(), episode_id_, last_frame_seq_));
}

void CameraSourceNode::PublishWorld() {
  static_map_->Write(StaticMapOf(sim_->world(), config_.robot_id(), episode_id_));
}

void CameraSourceNode::StartEpisodeView() {
  // The map (M^0) is out; the first view follows, and the robot state that names it goes out
  // once the memory has consumed it, so a planner that waits for it plans on the same memory
  // every run.
  episode_first_seq_ = sim_->frames_emitted();
  sim_->EmitCurrentView();
  WaitForMemory(last_frame_seq_, false);
  PublishRobotState();
  PublishGroundTruth();
}

void CameraSourceNode::HandleAction(const msg::Action& a) {
  // The answer belongs to the action's episode: a stale action (one sent to an episode this robot
  // has left, e.g. while it hung) is refused under its own episode, never counted in the new one.
  const std::string answered = a.episode_id().empty() ? episode_id_ : a.episode_id();
  msg::ActionResult res;
  res.robot_id(config_.robot_id());
  res.episode_id(answered);
  res.action_id(a.action_id());
  std::vector<world::SkillCall> calls;
  std::string malformed;
  malformed = dds::Check(a);
  for (const auto& c : a.calls()) {
    world::Skill s;
    if (!ToWorld(c.skill(), &s)) {
      malformed = "unknown skill value " + std::to_string(static_cast<int>(c.skill()));
      break;
    }
    world::SkillCall call{s, c.args(), std::nullopt};
    if (c.has_target_position()) {
      const auto& tp = c.target_position();
      if (!std::isfinite(tp.x()) || !std::isfinite(tp.y()) || !std::isfinite(tp.z())) {
        malformed = "non-finite target position";
        break;
      }
      call.target_position = dds::FromMsg(tp);
    }
    calls.push_back(call);
  }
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
    rt_.counters().Add(r.success ? "steps_succeeded" : "steps_failed");
    WaitForMemory(last_frame_seq_, false);  // the result follows the step's last frame
  }
  res.success(r.success);
  res.calls_executed(r.calls_executed);
  res.failure_reason(r.failure_reason);
  res.cause(dds::ToMsg(r.cause));
  res.seen_instead(r.seen_instead);
  res.sim_steps(sim_->world().state().steps);
  res.travel_m(r.travel_m);
  res.last_frame_seq(last_frame_seq_);
  res.stamp(dds::NowTime());
  PublishRobotState();
  PublishGroundTruth();
  results_->Write(res);
  msg::StepFeedback fb;
  fb.robot_id(config_.robot_id());
  fb.episode_id(answered);
  fb.action_id(a.action_id());
  fb.target_reached(r.target_reached);
  fb.reason(r.target_reason);
  fb.stamp(dds::NowTime());
  step_feedback_->Write(fb);
  if (r.episode_done) {
    const auto t = sim_->JudgeTask();
    msg::TaskFeedback tf;
    tf.robot_id(config_.robot_id());
    tf.episode_id(episode_id_);
    tf.task_id(task_id_);
    tf.success(t.known && t.evaluation.success);
    tf.percent_complete(t.evaluation.percent_complete);
    tf.sim_steps(t.sim_steps);
    tf.planning_cycles(t.planning_cycles);
    tf.rearrangements(t.rearrangements);
    tf.extraneous_actions(t.extraneous);
    tf.travel_m(t.travel_m);
    tf.stamp(dds::NowTime());
    task_feedback_->Write(tf);
    rt_.log().info("episode {} done: success={} percent_complete={:.2f}", episode_id_, tf.success(), tf.percent_complete());
  }
}

void CameraSourceNode::Handle(Input& in) {
  switch (in.kind) {
    case Input::kAction:
      HandleAction(in.action);
      break;
    case Input::kTask: {
      world::Task t;
      t.id = in.task.task_id();
      t.instruction = in.task.instruction();
      t.goals = dds::GoalsToWorld(in.task.goals());
      if (t.goals.empty()) {
        Reject("task '" + t.id + "'", "no goal predicates");
        break;
      }
      if (!in.task.episode_id().empty() && in.task.episode_id() != episode_id_) {
        // A task for a new episode on the same home: start it fresh.
        std::string error;
        sim_->Reset(sim_->home().seed, in.task.episode_id(), nullptr, &error);
        episode_id_ = in.task.episode_id();
        PublishWorld();
        StartEpisodeView();
      }
      task_id_ = t.id;
      sim_->SetTask(t);
      rt_.log().info("task {}: {}", t.id, t.instruction);
      break;
    }
    case Input::kAssignment: {
      {
        std::lock_guard<std::mutex> lock(ack_mutex_);
        --assignments_waiting_;
      }
      const auto& a = in.assignment;
      if (!a.snapshot().empty()) {
        // Snapshots cross DDS as world.proto records; restoring from them lands with the trainer.
        Reject("assignment '" + a.assignment_id() + "'", "snapshot restore over DDS is not supported yet");
        break;
      }
      std::string error;
      if (!sim_->Reset(a.home_seed(), a.episode_id(), nullptr, &error)) {
        Reject("assignment '" + a.assignment_id() + "'", error);
        break;
      }
      episode_id_ = a.episode_id();
      if (!a.task().goals().empty()) {
        world::Task t;
        t.id = a.task().task_id();
        t.instruction = a.task().instruction();
        t.goals = dds::GoalsToWorld(a.task().goals());
        task_id_ = t.id;
        sim_->SetTask(t);
      }
      rt_.log().info("episode {} in home {}", episode_id_, a.home_seed());
      PublishWorld();
      StartEpisodeView();
      break;
    }
  }
}

namespace {

// A recording has camera poses only: the base is taken to stand on the floor (z = 0) under the
// camera, heading where the optical axis points.
Eigen::Isometry3d BaseUnder(const Eigen::Isometry3d& world_T_camera) {
  const Eigen::Vector3d forward = world_T_camera.linear().col(2);  // optical z
  const double yaw = std::atan2(forward.y(), forward.x());
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(world_T_camera.translation().x(), world_T_camera.translation().y(), 0);
  base.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return base;
}

}  // namespace

int CameraSourceNode::RunReplay() {
  TumSequence seq;
  std::string error;
  if (!LoadTumSequence(config_.replay().path(), config_.replay().max_association_dt_s(), &seq, &error)) {
    rt_.log().error("replay: {}", error);
    std::fprintf(stderr, "camera_source: replay: %s\n", error.c_str());
    return kExitConfigError;
  }
  rt_.log().info("replay: {} frames from {}", seq.entries.size(), config_.replay().path());
  // The camera: a field set in the config wins, then the folder's camera.json, then the defaults.
  const auto& r = config_.replay();
  const bool own = seq.camera.has_value();
  const double fx = r.has_fx() || !own ? r.fx() : seq.camera->fx, fy = r.has_fy() || !own ? r.fy() : seq.camera->fy;
  const double cx = r.has_cx() || !own ? r.cx() : seq.camera->cx, cy = r.has_cy() || !own ? r.cy() : seq.camera->cy;
  const double depth_units_per_m = r.has_depth_units_per_m() || !own ? r.depth_units_per_m() : seq.camera->depth_units_per_m;
  rt_.log().info("replay: camera fx {} fy {} cx {} cy {}, {} depth units per metre{}", fx, fy, cx, cy, depth_units_per_m,
                 own ? " (camera.json)" : "");
  episode_id_ = config_.replay().episode_id();
  if (episode_id_.empty()) {
    std::string folder = config_.replay().path();
    while (folder.size() > 1 && folder.back() == '/') folder.pop_back();
    episode_id_ = "replay-" + folder.substr(folder.rfind('/') + 1);
  }
  episode_id_ = episode_id_.substr(0, 63);
  rt_.AnnounceReady();
  if (memory_acks_) {
    // Back-pressure: every frame is for the memory, so it waits for one (a frame written before
    // a reader matched reaches nobody).
    const size_t readers = static_cast<size_t>(config_.replay().frame_readers());
    if (!frames_->WaitForMatched(readers, std::chrono::seconds(30))) {
      rt_.log().warn("replay: {} of {} frame readers matched within 30 s; replaying anyway", frames_->matched(), readers);
    }
  }
  PublishReplayMap();
  episode_first_seq_ = 0;
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / config_.replay().rate_hz()));
  auto next = std::chrono::steady_clock::now();
  uint64_t n = 0;
  TumImages img;
  auto backoff = std::chrono::seconds(1);
  do {
    uint64_t good = 0;
    for (const auto& e : seq.entries) {
      if (ShutdownRequested()) return kExitOk;
      if (!LoadTumImages(e, &img, &error)) {
        rt_.Reject("replay_frames_unreadable", "replay frame", error);
        std::this_thread::sleep_until(next += period);  // a bad frame takes its slot, no more
        continue;
      }
      ++good;
      SimFrame f;
      f.seq = n++;
      f.world_T_camera = e.world_T_camera;
      f.camera.width = img.width;
      f.camera.height = img.height;
      f.camera.fx = fx;
      f.camera.fy = fy;
      f.camera.cx = cx;
      f.camera.cy = cy;
      f.image.width = img.width;
      f.image.height = img.height;
      f.image.rgb = std::move(img.rgb);
      // Depth to millimetres, the unit of every mnemo frame.
      f.image.depth_mm.resize(img.depth.size());
      const double to_mm = 1000.0 / depth_units_per_m;
      for (size_t i = 0; i < img.depth.size(); ++i) {
        f.image.depth_mm[i] = static_cast<uint16_t>(std::min(65535.0, img.depth[i] * to_mm + 0.5));
      }
      PublishFrame(f);
      rt_.counters().Add("replay_frames");
      msg::RobotState s;
      s.robot_id(config_.robot_id());
      s.episode_id(episode_id_);
      s.stamp(dds::NowTime());
      s.world_T_camera(dds::ToMsg(e.world_T_camera));
      s.world_T_base(dds::ToMsg(BaseUnder(e.world_T_camera)));
      robot_state_->Write(s);
      std::this_thread::sleep_until(next += period);  // the recording's frame clock
    }
    if (good == 0 && config_.replay().loop()) {
      // Nothing readable in a whole pass: try again later, each time later (at most a minute).
      rt_.log().error("replay: no readable frame in {}; retrying in {} s", config_.replay().path(), backoff.count());
      for (auto until = std::chrono::steady_clock::now() + backoff; std::chrono::steady_clock::now() < until;) {
        if (ShutdownRequested()) return kExitOk;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      backoff = std::min(backoff * 2, std::chrono::seconds(60));
      next = std::chrono::steady_clock::now();
    } else {
      backoff = std::chrono::seconds(1);
    }
    rt_.counters().Add("replay_passes");  // the CLI waits for this and the memory's last ack
  } while (config_.replay().loop());
  rt_.log().info("replay finished after {} frames", n);
  WaitForShutdown();
  return kExitOk;
}

void CameraSourceNode::PublishReplayMap() {
  msg::StaticMap m;
  m.robot_id(config_.robot_id());
  m.episode_id(episode_id_);
  m.home_id(config_.replay().path());
  m.grid().resolution_m(0.05);
  static_map_->Write(m);
  // The memory acknowledges the map before the first frame, as in simulation.
  WaitForMemory(0, true);
}

int CameraSourceNode::Run() {
  if (config_.backend() == config::CameraSourceConfig::REPLAY) return RunReplay();
  if (config_.backend() == config::CameraSourceConfig::ROS2) return RunRos2();
  PublishWorld();
  StartEpisodeView();
  rt_.AnnounceReady();
  while (!ShutdownRequested()) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, std::chrono::milliseconds(100), [this] { return !queue_.empty(); });
    if (queue_.empty()) continue;
    Input in = std::move(queue_.front());
    queue_.pop_front();
    lock.unlock();
    try {
      Handle(in);
    } catch (const std::exception& e) {
      // Never take the robot down for one bad input.
      Reject("input", e.what());
    }
  }
  return kExitOk;
}

}  // namespace mnemo::camera_source
