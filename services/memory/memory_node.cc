#include "memory_node.h"

#include <dirent.h>
#include <sys/stat.h>

#include <cmath>
#include <set>

#include "core/ids.h"
#include "core/shutdown.h"
#include "dds/convert.h"
#include "dds/skills.h"
#include "memory_msg.h"
#include "memory_store.h"

namespace mnemo::memory {

std::unique_ptr<MemoryNode> MemoryNode::Create(const config::MemoryConfig& config, ServiceRuntime& runtime, std::string* error) {
  std::unique_ptr<MemoryNode> n(new MemoryNode(config, runtime));
  if (!n->Init(error)) return nullptr;
  return n;
}

MemoryNode::~MemoryNode() {
  detections_.reset();
  maps_.reset();
  frames_.reset();
  robot_states_.reset();
  actions_.reset();
  results_.reset();
  for (auto& [robot, t] : tenants_) Save(robot, t);
}

std::string MemoryNode::StatePath(const std::string& robot) const {
  // `robot` passed ValidRobotId: no separator, no dot; it cannot leave state_dir.
  return config_.state_dir() + "/" + robot + ".memory.pb";
}

MemoryNode::Tenant* MemoryNode::TenantFor(const std::string& robot) {
  auto it = tenants_.find(robot);
  if (it != tenants_.end()) return &it->second;
  if (!served_.Serves(robot)) {
    rt_.counters().Add("other_robots_skipped");  // another worker's robot: its own memory/planner serve it
    return nullptr;
  }
  std::string why;
  if (!ValidRobotId(robot, &why)) {
    Reject("input", "robot_id " + why);
    return nullptr;
  }
  if (tenants_.size() >= static_cast<size_t>(config_.max_robots())) {
    rt_.Reject("robots_refused", "robot " + robot, "already serving max_robots=" + std::to_string(config_.max_robots()));
    return nullptr;
  }
  Tenant& t = tenants_[robot];
  t.proposer = std::make_unique<GeometricProposer>(ProposerOptionsFrom(config_));
  t.join = DetectionJoin<msg::Frame, msg::Detections>(DetectionJoinOptionsFrom(config_));
  if (vlm_client_) t.vlm = std::make_unique<VlmProposer>(vlm_client_, VlmOptionsFrom(config_));
  return &t;
}

void MemoryNode::Resume() {
  if (config_.state_dir().empty()) return;
  DIR* d = opendir(config_.state_dir().c_str());
  if (!d) return;
  std::set<std::string> robots;
  while (dirent* e = readdir(d)) {
    std::string name = e->d_name;
    // <robot>.memory.pb, or only its last good copy <robot>.memory.pb.prev
    for (const std::string suffix : {".memory.pb", ".memory.pb.prev"}) {
      if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
        robots.insert(name.substr(0, name.size() - suffix.size()));
      }
    }
  }
  closedir(d);
  for (const auto& robot : robots) {
    std::string why;
    if (!ValidRobotId(robot, &why)) {
      Reject("saved memory '" + robot + "'", "robot_id " + why);
      continue;
    }
    Tenant* t = TenantFor(robot);
    if (!t) continue;
    StoredMemory meta;
    std::vector<RecoveryNote> notes;
    const bool ok = LoadOrRecover(StatePath(robot), robot, &t->memory, &meta, &notes);
    for (const auto& n : notes) {
      rt_.counters().Add("state_files_quarantined", n.quarantined ? 1 : 0);
      rt_.log().warn("saved memory of {}: {}", robot, n.text);
      rt_.health().SetLastError("saved memory of " + robot + ": " + n.text);
    }
    if (!ok) {
      tenants_.erase(robot);
      continue;
    }
    t->episode = meta.episode_id;
    t->frame_seq = meta.frame_seq;
    t->any_frame = meta.frame_seq > 0;
    t->received_seq = t->frame_seq;
    t->any_received = t->any_frame;
    t->have_map = !t->memory.furniture().empty();
    rt_.log().info("resumed memory of {} (episode {}, {} entities, version {})", robot, t->episode,
                   t->memory.entities().size(), t->memory.version());
    Publish(robot, *t, {}, "");
  }
}

bool MemoryNode::Init(std::string* error) {
  if (config_.proposer() == "vlm") {
    llm::ClientOptions o;
    if (!llm::OptionsFromConfig(config_.vlm(), &o, error)) return false;
    vlm_client_ = llm::ChatClient::Create(o, error);
    if (!vlm_client_) return false;
    rt_.log().info("vlm proposer: {} ({}){}", o.endpoint, o.model, o.cache_file.empty() ? "" : ", response cache " + o.cache_file);
  }
  auto& p = rt_.participant();
  using namespace dds::topics;
  updates_ = dds::Writer<msg::MemoryUpdatePubSubType>::Create(p, kMemoryUpdates, error);
  state_ = dds::Writer<msg::MemoryStatePubSubType>::Create(p, kMemoryState, error);
  if (!updates_ || !state_) return false;
  if (p.ros2() && !(markers_ = ros2::MemoryMirror::Create(p, &rt_.counters(), error))) return false;
  Resume();
  // A robot's map and pose are its camera_source's: a foreign map must not reset its memory.
  maps_ = rt_.SubscribeWithMeta<msg::StaticMapPubSubType>(kStaticMap, [this](const auto& m, const dds::SampleMeta& meta) {
    if (rt_.Owns(map_owners_, map_reader_, kStaticMap.name, m.robot_id(), meta.writer)) Push(m);
  }, error);
  map_reader_ = maps_.get();
  frames_ = rt_.Subscribe<msg::FramePubSubType>(kFrames, [this](const msg::Frame& f) { Push(f); }, error);
  robot_states_ = rt_.SubscribeWithMeta<msg::RobotStatePubSubType>(kRobotState, [this](const auto& s, const dds::SampleMeta& meta) {
    if (rt_.Owns(state_owners_, state_reader_, kRobotState.name, s.robot_id(), meta.writer)) Push(s);
  }, error);
  state_reader_ = robot_states_.get();
  actions_ = rt_.Subscribe<msg::ActionPubSubType>(kActions, [this](const auto& a) { Push(a); }, error);
  results_ = rt_.Subscribe<msg::ActionResultPubSubType>(kActionResults, [this](const auto& r) { Push(r); }, error);
  detections_ = rt_.Subscribe<msg::DetectionsPubSubType>(kDetections, [this](const auto& d) { Push(d); }, error);
  return maps_ && frames_ && robot_states_ && actions_ && results_ && detections_;
}

void MemoryNode::Push(Input in) {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    if (std::holds_alternative<msg::Frame>(in)) {
      if (queued_frames_ >= static_cast<size_t>(config_.max_queued_frames())) {
        // A live source outruns the worker: keep the newest frames, count and log the drop.
        for (auto it = queue_.begin(); it != queue_.end(); ++it) {
          if (std::holds_alternative<msg::Frame>(*it)) {
            const auto& old = std::get<msg::Frame>(*it);
            rt_.counters().Add("frames_dropped");
            drop_log_.Warn(rt_.log(), "dropped frame " + std::to_string(old.seq()) + " of " + old.robot_id().to_string() +
                                          ": more than max_queued_frames=" + std::to_string(config_.max_queued_frames()) +
                                          " waiting (the source is faster than the memory)");
            queue_.erase(it);
            --queued_frames_;
            break;
          }
        }
      }
      ++queued_frames_;
    }
    queue_.push_back(std::move(in));
  }
  queue_cv_.notify_one();
}

void MemoryNode::Handle(Input& in) {
  std::visit(
      [this](auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, msg::StaticMap>) OnStaticMap(m);
        if constexpr (std::is_same_v<T, msg::Frame>) OnFrame(m);
        if constexpr (std::is_same_v<T, msg::RobotState>) OnRobotState(m);
        if constexpr (std::is_same_v<T, msg::Action>) OnAction(m);
        if constexpr (std::is_same_v<T, msg::ActionResult>) OnResult(m);
        if constexpr (std::is_same_v<T, msg::Detections>) OnDetections(m);
      },
      in);
}

void MemoryNode::Save(const std::string& robot, Tenant& t) {
  // A tenant that never consumed a frame has nothing to resume, and a file of it would hold a
  // robot's slot across restarts (max_robots): ghost maps and idle start-ups leave no file.
  if (config_.state_dir().empty() || !t.have_map || !t.any_frame) return;
  std::string error;
  if (!SaveMemory(StatePath(robot), t.memory, {robot, t.episode, t.frame_seq}, &error)) {
    rt_.counters().Add("save_failures");
    rt_.log().error("saving memory: {}", error);
  }
  t.frames_since_save = 0;
}

void MemoryNode::OnStaticMap(const msg::StaticMap& m) {
  Tenant* tp = TenantFor(m.robot_id());
  if (!tp) return;
  Tenant& t = *tp;
  if (t.have_map && t.episode == m.episode_id()) {
    Publish(m.robot_id(), t, {}, "");  // a re-send: acknowledge again, change nothing
    return;
  }
  std::vector<Furniture> furniture;
  if (std::string why; !FurnitureOf(m, &furniture, &why)) {
    Reject("static map of " + m.robot_id(), why);
    return;
  }
  t.memory.Reset(furniture);
  t.proposer->Reset();
  t.episode = m.episode_id();
  t.have_map = true;
  t.frame_seq = 0;
  t.any_frame = false;
  t.last_action_id.clear();
  t.actions.clear();
  t.early.clear();
  t.join.Reset();
  t.received_seq = 0;
  t.any_received = false;
  rt_.counters().Add("episodes");
  rt_.log().info("{}: episode {} with {} receptacles", m.robot_id(), t.episode, furniture.size());
  Publish(m.robot_id(), t, {}, "");
  Save(m.robot_id(), t);
  // Frames of this episode that overtook the map, in their order; others are of no episode now.
  std::deque<msg::Frame> early;
  early.swap(t.early_frames);
  for (const auto& f : early) {
    if (f.episode_id().to_string() == t.episode) OnFrame(f);
  }
}

void MemoryNode::OnFrame(const msg::Frame& f) {
  const std::string robot = f.robot_id().to_string();
  Tenant* tp = TenantFor(robot);
  if (!tp) return;
  Tenant& t = *tp;
  if (!t.have_map || f.episode_id().to_string() != t.episode) {
    // M^0 comes first, but topics are not ordered with each other: a frame may overtake its
    // episode's map (a camera that started before this memory's acks matched it). Hold a few
    // until the map comes; past that the oldest is dropped and counted.
    rt_.counters().Add("frames_before_map");
    if (t.early_frames.size() >= kMaxEarlyFrames) {
      t.early_frames.pop_front();
      rt_.counters().Add("frames_dropped");
      drop_log_.Warn(rt_.log(), robot + ": dropped a frame that came before its episode's map");
    }
    t.early_frames.push_back(f);
    return;
  }
  if (t.any_received && f.seq() > t.received_seq + 1) {
    // Sequence numbers are consecutive per camera: a gap is frames lost before they got here.
    rt_.counters().Add("frames_lost", static_cast<int64_t>(f.seq() - t.received_seq - 1));
    drop_log_.Warn(rt_.log(), robot + ": frames " + std::to_string(t.received_seq + 1) + " to " + std::to_string(f.seq() - 1) +
                                  " never arrived");
  }
  t.received_seq = std::max(t.received_seq, f.seq());
  t.any_received = true;
  if (f.mask().empty() && !t.vlm) {
    // No detections of its own (a real camera's frame): a detector publishes them on their own
    // topic. With none matched, nothing can come: the frame is consumed, not applied, as one
    // whose detections did not come (an empty detection list would be read as "nothing here").
    if (detections_ && (detections_->matched() > 0 || t.join.waiting_frames() > 0)) {
      t.join.AddFrame(f.seq(), f, SteadySeconds());
      DrainJoin(robot, t);
    } else {
      rt_.counters().Add("frames_without_detections");
      t.frame_seq = f.seq();
      t.any_frame = true;
      Publish(robot, t, {}, "");
    }
    return;
  }
  std::vector<DetectionView> dets;
  for (const auto& d : f.detections()) {
    dets.push_back({d.label().to_string(), d.score(), d.u_min(), d.v_min(), d.u_max(), d.v_max(), d.mask_value()});
  }
  const uint16_t* mask = f.mask().empty() ? nullptr : reinterpret_cast<const uint16_t*>(f.mask().data());
  if (!mask) dets.clear();  // without a mask a box is no segment
  ApplyFrame(robot, t, f, std::move(dets), mask);
}

double MemoryNode::SteadySeconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void MemoryNode::OnDetections(const msg::Detections& d) {
  const std::string robot = d.robot_id().to_string();
  auto it = tenants_.find(robot);
  if (it == tenants_.end() || !it->second.have_map || d.episode_id().to_string() != it->second.episode) {
    rt_.counters().Add("detections_without_frame");  // no episode of this robot to join them with
    return;
  }
  Tenant& t = it->second;
  t.join.AddDetections(d.frame_seq(), d, SteadySeconds());
  DrainJoin(robot, t);
}

void MemoryNode::DrainJoin(const std::string& robot, Tenant& t) {
  const uint64_t skipped_before = t.join.frames_without_detections(), orphans_before = t.join.detections_without_frame();
  for (auto& p : t.join.Take(SteadySeconds())) {
    if (!p.detections) {
      // Consumed, not applied: its detections never came (the detector skipped it or was late).
      t.frame_seq = p.frame.seq();
      t.any_frame = true;
      Publish(robot, t, {}, "");
      continue;
    }
    std::vector<uint16_t> mask;
    std::vector<DetectionView> dets;
    std::string why;
    if (!LabelImageOf(*p.detections, p.frame.intrinsics(), &mask, &dets, &why)) {
      rt_.Reject("rejected/detections", "detections of frame " + std::to_string(p.frame.seq()) + " of " + robot, why);
      t.frame_seq = p.frame.seq();
      t.any_frame = true;
      Publish(robot, t, {}, "");
      continue;
    }
    rt_.counters().Add("frames_with_joined_detections");
    ApplyFrame(robot, t, p.frame, std::move(dets), mask.data());
  }
  rt_.counters().Add("frames_without_detections", static_cast<int64_t>(t.join.frames_without_detections() - skipped_before));
  rt_.counters().Add("detections_without_frame", static_cast<int64_t>(t.join.detections_without_frame() - orphans_before));
}

void MemoryNode::ApplyFrame(const std::string& robot, Tenant& t, const msg::Frame& f, std::vector<DetectionView> dets,
                            const uint16_t* mask) {
  const auto& k = f.intrinsics();
  FrameView view;
  view.width = static_cast<int>(k.width());
  view.height = static_cast<int>(k.height());
  view.fx = k.fx();
  view.fy = k.fy();
  view.cx = k.cx();
  view.cy = k.cy();
  view.depth_scale = k.depth_scale();
  // Little-endian uint16 in the byte sequence (x86, arm64); vector storage is suitably aligned.
  view.depth = reinterpret_cast<const uint16_t*>(f.depth().data());
  view.world_T_camera = dds::FromMsg(f.world_T_camera());
  view.seq = f.seq();
  if (t.vlm) {
    OnFrameVlm(robot, t, f, view, dets);
    return;
  }
  FrameReport report;
  std::string why;
  const auto t0 = std::chrono::steady_clock::now();
  const bool ok = t.proposer->ProcessFrame(&t.memory, view, dets, mask, &report, &why);
  t.frame_seq = f.seq();  // consumed either way: an ack must not wait for a frame that was refused
  t.any_frame = true;
  if (!ok) {
    Reject("ops for frame " + std::to_string(f.seq()), why);
    Publish(robot, t, {}, "");
    return;
  }
  rt_.counters().Add("frames");
  rt_.counters().Add("update_us", std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count());
  Publish(robot, t, report.ops, FormatOps(report.ops));
  if (++t.frames_since_save >= config_.save_every_frames()) Save(robot, t);
}

void MemoryNode::OnFrameVlm(const std::string& robot, Tenant& t, const msg::Frame& f, const FrameView& view,
                            const std::vector<DetectionView>& dets) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool rgb = f.color_encoding() == "rgb8" && f.color().size() == size_t(view.width) * view.height * 3;
  if (!rgb) Reject("frame " + std::to_string(f.seq()) + " of " + robot, "vlm needs rgb8 colour of width*height*3 bytes");
  FrameReport report;
  const VlmResult r = t.vlm->ProcessFrame(&t.memory, view, rgb ? f.color().data() : nullptr, dets, &report);
  t.frame_seq = f.seq();  // consumed either way, as with the geometric proposer
  t.any_frame = true;
  if (r.endpoint_failed) {
    rt_.counters().Add("vlm_endpoint_failures");
    vlm_log_.Warn(rt_.log(), robot + ": frame " + std::to_string(f.seq()) + " has no ops: " + r.error);
    rt_.health().SetLastError("vlm: " + r.error);
  } else if (r.rejected) {
    // The model's reply changed nothing: counted, logged with the reason and (shortened) reply.
    std::string shown = r.reply.substr(0, 160);
    for (auto& c : shown) {
      if (c == '\n') c = '|';
    }
    rt_.Reject("vlm_replies_rejected", "vlm reply for frame " + std::to_string(f.seq()) + " of " + robot + " ('" + shown + "')",
               r.error);
  }
  if (r.asked) {
    rt_.counters().Add("vlm_frames_asked");
    llm::ExportStats(vlm_client_->stats(), "vlm_", &rt_.counters());  // only what a request changed
  }
  rt_.counters().Add("frames");
  rt_.counters().Add("update_us", std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count());
  Publish(robot, t, report.ops, report.ops.empty() ? "" : FormatOps(report.ops));
  if (++t.frames_since_save >= config_.save_every_frames()) Save(robot, t);
}

void MemoryNode::OnRobotState(const msg::RobotState& s) {
  auto it = tenants_.find(s.robot_id());
  if (it == tenants_.end()) return;
  const Eigen::Isometry3d base = dds::FromMsg(s.world_T_base());
  if (base.matrix().allFinite()) it->second.proposer->OnRobotPose(&it->second.memory, base);
}

void MemoryNode::OnAction(const msg::Action& a) {
  auto it = tenants_.find(a.robot_id());
  if (it == tenants_.end()) return;  // a robot this memory has no map for
  Tenant& t = it->second;
  if (a.episode_id() != t.episode) return;
  auto early = t.early.find(a.action_id());
  if (early != t.early.end()) {
    const msg::ActionResult r = early->second;
    t.early.erase(early);
    ApplyResult(t, a, r);
    return;
  }
  if (t.actions.size() >= 64) t.actions.erase(t.actions.begin());  // results lost long ago
  t.actions[a.action_id()] = a;
  for (const auto& c : a.calls()) {
    if (c.skill() == msg::SKILL_PICK && !c.args().empty()) t.proposer->ActingOn(t.memory, c.args()[0]);
  }
}

void MemoryNode::OnResult(const msg::ActionResult& r) {
  auto it = tenants_.find(r.robot_id());
  if (it == tenants_.end()) return;
  Tenant& t = it->second;
  if (r.episode_id() != t.episode) return;
  auto a = t.actions.find(r.action_id());
  if (a == t.actions.end()) {
    // Topics are not ordered with each other: the action may still be on its way.
    if (t.early.size() >= 16) t.early.erase(t.early.begin());
    t.early[r.action_id()] = r;
    return;
  }
  const msg::Action action = a->second;
  t.actions.erase(a);
  ApplyResult(t, action, r);
}

void MemoryNode::ApplyResult(Tenant& t, const msg::Action& a, const msg::ActionResult& r) {
  t.proposer->ActionDone();
  std::vector<Op> ops;
  const auto& calls = a.calls();
  for (size_t k = 0; k < calls.size() && k < r.calls_executed(); ++k) {
    const char* skill = dds::SkillName(calls[k].skill());
    if (!skill) continue;
    auto more = t.proposer->ApplyAction(&t.memory, skill, calls[k].args());
    ops.insert(ops.end(), more.begin(), more.end());
  }
  // The call that failed was a pick, and the look at the spot saw something else there.
  const size_t failed = r.calls_executed();
  if (!r.success() && !r.seen_instead().empty() && failed < calls.size() && calls[failed].skill() == msg::SKILL_PICK &&
      !calls[failed].args().empty()) {
    auto more = t.proposer->ApplyFailedPick(&t.memory, calls[failed].args()[0], r.seen_instead());
    if (!more.empty()) {
      rt_.counters().Add("relabelled_by_pick");
      rt_.log().info("{}: {} was a {}, by the look at it when picking", r.robot_id(), calls[failed].args()[0], r.seen_instead());
    }
    ops.insert(ops.end(), more.begin(), more.end());
  }
  t.last_action_id = r.action_id();
  Publish(r.robot_id(), t, ops, "");  // always: the state is the result's acknowledgment
  // Each step's end is saved too (not only every save_every_frames frames): a memory restarted
  // mid-episode then resumes from the last step the planner saw acknowledged.
  Save(r.robot_id(), t);
}

void MemoryNode::Publish(const std::string& robot, Tenant& t, const std::vector<Op>& ops, const std::string& text) {
  const auto stamp = dds::NowTime();
  if ((!ops.empty() || !text.empty()) && !updates_->Write(UpdateOf(robot, t.episode, t.frame_seq, t.memory, ops, text))) {
    WriteFailed(robot, dds::topics::kMemoryUpdates.name);
  }
  const msg::MemoryState s = StateOf(robot, t.episode, t.frame_seq, t.last_action_id, t.memory, stamp);
  if (!state_->Write(s)) WriteFailed(robot, dds::topics::kMemoryState.name);
  if (markers_) markers_->OnState(s);
}

void MemoryNode::WriteFailed(const std::string& robot, std::string_view topic) {
  // Fast DDS refused the sample (its history full past max_blocking_time): readers miss it.
  // Counted and logged, never silent.
  rt_.counters().Add("writes_failed/" + std::string(topic));
  write_log_.Warn(rt_.log(), robot + ": DDS refused a sample on " + std::string(topic));
}

int MemoryNode::Run() {
  rt_.AnnounceReady();
  while (!ShutdownRequested()) {
    std::unique_lock<std::mutex> lock(queue_mutex_);
    queue_cv_.wait_for(lock, std::chrono::milliseconds(100), [this] { return !queue_.empty(); });
    if (queue_.empty()) {
      lock.unlock();
      // Frames whose detections did not come within detections_wait_s go out on the next wake.
      for (auto& [robot, t] : tenants_) {
        if (t.join.waiting_frames() > 0) DrainJoin(robot, t);
      }
      continue;
    }
    Input in = std::move(queue_.front());
    queue_.pop_front();
    if (std::holds_alternative<msg::Frame>(in)) --queued_frames_;
    lock.unlock();
    try {
      Handle(in);
    } catch (const std::exception& e) {
      Reject("input", e.what());  // one bad input never takes the memory down
    }
  }
  return kExitOk;
}

}  // namespace mnemo::memory
