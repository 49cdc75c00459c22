#include "memory_service.h"

#include <dirent.h>

#include <chrono>
#include <set>

#include "core/ids.h"
#include "dds/convert.h"
#include "dds/skills.h"
#include "memory_config.h"
#include "memory_msg.h"
#include "memory_store.h"
#include "mnemo/records/likelihood.pb.h"
#include "planning/likelihood.h"

namespace mnemo::memory {

std::unique_ptr<MemoryService> MemoryService::Create(const config::MemoryConfig& config, ServiceContext& ctx, MemoryPort& port,
                                                     std::string* error) {
  std::unique_ptr<MemoryService> s(new MemoryService(config, ctx, port));
  if (!config.perception_file().empty()) {
    s->labels_ = LoadLabelModel(config.perception_file(), error);
    if (!s->labels_) return nullptr;
    ctx.log().info("label model from {}: {} checks, {} said what an entity was", config.perception_file(),
                   s->labels_->checks(), s->labels_->truths());
  }
  if (config.proposer() == "vlm") {
    llm::ClientOptions o;
    if (!llm::OptionsFromConfig(config.vlm(), &o, error)) return nullptr;
    s->vlm_client_ = llm::ChatClient::Create(o, error);
    if (!s->vlm_client_) return nullptr;
    ctx.log().info("vlm proposer: {} ({}){}", o.endpoint, o.model, o.cache_file.empty() ? "" : ", response cache " + o.cache_file);
  }
  return s;
}

MemoryService::MemoryService(const config::MemoryConfig& config, ServiceContext& ctx, MemoryPort& port)
    : config_(config), ctx_(ctx), port_(port), tenants_(config.robots(), config.max_robots()) {
  // A tenant that never consumed a frame holds only a map (a ghost map, or a robot that went
  // quiet before its first frame): it may make room for a new robot.
  tenants_.EvictWhen([](const Tenant& t) { return !t.any_frame; });
}

MemoryService::~MemoryService() {
  for (auto& [robot, t] : tenants_) Save(robot, t);
}

std::string MemoryService::StatePath(const std::string& robot) const {
  // `robot` passed ValidRobotId: no separator, no dot; it cannot leave state_dir.
  return config_.state_dir() + "/" + robot + ".memory.pb";
}

MemoryService::Tenant* MemoryService::TenantFor(const std::string& robot) {
  bool made = false;
  Tenant* t = tenants_.Get(robot, ctx_, &made, ValidRobotId);
  if (made) {
    t->proposer = std::make_unique<GeometricProposer>(ProposerOptionsFrom(config_));
    t->proposer->SetLabelModel(labels_);
    t->join = DetectionJoin<msg::Frame, msg::Detections>(DetectionJoinOptionsFrom(config_));
    if (vlm_client_) t->vlm = std::make_unique<VlmProposer>(vlm_client_, VlmOptionsFrom(config_));
  }
  return t;
}

void MemoryService::OnPolicy(const msg::PolicyUpdate& u, const std::string& writer) {
  if (u.model() != "likelihood" || u.format() != "mnemo.records.LikelihoodModel") return;
  const std::string what = "policy update v" + std::to_string(u.version());
  std::string why;
  if (!policy_versions_.IsNew(writer, u.version(), &why)) {
    if (!why.empty()) ctx_.Reject("policies_rejected", what, why);
    return;
  }
  records::LikelihoodModel model;
  planning::LearnedLikelihood policy;
  std::string error;
  if (!model.ParseFromArray(u.payload().data(), static_cast<int>(u.payload().size())) || !policy.FromProto(model, &error)) {
    ctx_.Reject("policies_rejected", what, error.empty() ? "payload does not parse" : error);
    return;
  }
  policy_versions_.Adopted(writer, u.version());
  labels_ = std::make_shared<const planning::LabelModel>(policy.labels());
  for (auto& [robot, t] : tenants_) t.proposer->SetLabelModel(labels_);
  ctx_.counters().Get("policy_version") = u.version();
  ctx_.log().info("label model of policy version {}: {} checks, {} said what an entity was", u.version(), labels_->checks(),
                  labels_->truths());
}

void MemoryService::Resume() {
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
      ctx_.counters().Add("state_files_quarantined", n.quarantined ? 1 : 0);
      ctx_.log().warn("saved memory of {}: {}", robot, n.text);
      ctx_.SetLastError("saved memory of " + robot + ": " + n.text);
    }
    if (!ok) {
      tenants_.Erase(robot);
      continue;
    }
    t->episode = meta.episode_id;
    t->frame_seq = meta.frame_seq;
    t->any_frame = meta.frame_seq > 0;
    t->received_seq = t->frame_seq;
    t->any_received = t->any_frame;
    t->have_map = !t->memory.furniture().empty();
    ctx_.log().info("resumed memory of {} (episode {}, {} entities, version {})", robot, t->episode,
                    t->memory.entities().size(), t->memory.version());
    Publish(robot, *t, {}, "");
  }
}

void MemoryService::Save(const std::string& robot, Tenant& t) {
  // A tenant that never consumed a frame has nothing to resume, and a file of it would hold a
  // robot's slot across restarts (max_robots): ghost maps and idle start-ups leave no file.
  if (config_.state_dir().empty() || !t.have_map || !t.any_frame) return;
  std::string error;
  if (!SaveMemory(StatePath(robot), t.memory, {robot, t.episode, t.frame_seq}, &error)) {
    ctx_.counters().Add("save_failures");
    ctx_.log().error("saving memory: {}", error);
  }
  t.frames_since_save = 0;
}

void MemoryService::OnStaticMap(const msg::StaticMap& m) {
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
  ctx_.counters().Add("episodes");
  ctx_.log().info("{}: episode {} with {} receptacles", m.robot_id(), t.episode, furniture.size());
  Publish(m.robot_id(), t, {}, "");
  Save(m.robot_id(), t);
  // Frames of this episode that overtook the map, in their order; others are of no episode now.
  std::deque<msg::Frame> early;
  early.swap(t.early_frames);
  for (const auto& f : early) {
    if (f.episode_id().to_string() == t.episode) OnFrame(f);
  }
}

void MemoryService::OnFrame(const msg::Frame& f) {
  const std::string robot = f.robot_id().to_string();
  Tenant* tp = TenantFor(robot);
  if (!tp) return;
  Tenant& t = *tp;
  if (!t.have_map || f.episode_id().to_string() != t.episode) {
    // M^0 comes first, but a frame may overtake its episode's map (a camera that started before
    // this memory's acks matched it). Hold a few until the map comes; past that the oldest is
    // dropped and counted.
    ctx_.counters().Add("frames_before_map");
    if (t.early_frames.size() >= kMaxEarlyFrames) {
      t.early_frames.pop_front();
      ctx_.counters().Add("frames_dropped");
      drop_log_.Warn(ctx_.log(), robot + ": dropped a frame that came before its episode's map");
    }
    t.early_frames.push_back(f);
    return;
  }
  if (t.any_received && f.seq() <= t.received_seq) {
    // A frame sent again (the camera repeats frames a newly matched memory may have missed, and
    // this one had them): applying it twice would count its views twice.
    ctx_.counters().Add("frames_duplicate");
    return;
  }
  if (t.any_received && f.seq() > t.received_seq + 1) {
    // Sequence numbers are consecutive per camera: a gap is frames lost before they got here.
    ctx_.counters().Add("frames_lost", static_cast<int64_t>(f.seq() - t.received_seq - 1));
    drop_log_.Warn(ctx_.log(), robot + ": frames " + std::to_string(t.received_seq + 1) + " to " + std::to_string(f.seq() - 1) +
                                   " never arrived");
  }
  t.received_seq = std::max(t.received_seq, f.seq());
  t.any_received = true;
  if (f.mask().empty() && !t.vlm) {
    // No detections of its own (a real camera's frame): a detector publishes them on their own
    // topic. With none matched, nothing can come: the frame is consumed, not applied, as one
    // whose detections did not come (an empty detection list would be read as "nothing here").
    if (port_.DetectorPresent() || t.join.waiting_frames() > 0) {
      t.join.AddFrame(f.seq(), f, port_.Now());
      DrainJoin(robot, t);
    } else {
      ctx_.counters().Add("frames_without_detections");
      Consumed(robot, t, f.seq());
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

void MemoryService::Consumed(const std::string& robot, Tenant& t, uint64_t seq) {
  t.frame_seq = seq;
  t.any_frame = true;
  Publish(robot, t, {}, "");
}

void MemoryService::OnDetections(const msg::Detections& d) {
  const std::string robot = d.robot_id().to_string();
  Tenant* tp = tenants_.Find(robot);
  if (!tp || !tp->have_map || d.episode_id().to_string() != tp->episode) {
    ctx_.counters().Add("detections_without_frame");  // no episode of this robot to join them with
    return;
  }
  Tenant& t = *tp;
  t.join.AddDetections(d.frame_seq(), d, port_.Now());
  DrainJoin(robot, t);
}

void MemoryService::Tick() {
  for (auto& [robot, t] : tenants_) {
    if (t.join.waiting_frames() > 0) DrainJoin(robot, t);
  }
}

void MemoryService::DrainJoin(const std::string& robot, Tenant& t) {
  const uint64_t skipped_before = t.join.frames_without_detections(), orphans_before = t.join.detections_without_frame();
  for (auto& p : t.join.Take(port_.Now())) {
    if (!p.detections) {
      Consumed(robot, t, p.frame.seq());  // its detections never came (the detector skipped it or was late)
      continue;
    }
    std::vector<uint16_t> mask;
    std::vector<DetectionView> dets;
    std::string why;
    if (!LabelImageOf(*p.detections, p.frame.intrinsics(), &mask, &dets, &why)) {
      ctx_.Reject("rejected/detections", "detections of frame " + std::to_string(p.frame.seq()) + " of " + robot, why);
      Consumed(robot, t, p.frame.seq());
      continue;
    }
    ctx_.counters().Add("frames_with_joined_detections");
    ApplyFrame(robot, t, p.frame, std::move(dets), mask.data());
  }
  ctx_.counters().Add("frames_without_detections", static_cast<int64_t>(t.join.frames_without_detections() - skipped_before));
  ctx_.counters().Add("detections_without_frame", static_cast<int64_t>(t.join.detections_without_frame() - orphans_before));
}

void MemoryService::ApplyFrame(const std::string& robot, Tenant& t, const msg::Frame& f, std::vector<DetectionView> dets,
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
    ApplyFrameVlm(robot, t, f, view, dets);
    return;
  }
  FrameReport report;
  std::string why;
  const auto t0 = std::chrono::steady_clock::now();
  const bool ok = t.proposer->ProcessFrame(&t.memory, view, dets, mask, &report, &why);
  if (!ok) {
    Reject("ops for frame " + std::to_string(f.seq()), why);
    Consumed(robot, t, f.seq());  // an ack must not wait for a frame that was refused
    return;
  }
  t.frame_seq = f.seq();
  t.any_frame = true;
  ctx_.counters().Add("frames");
  ctx_.counters().Add("update_us", std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count());
  Publish(robot, t, report.ops, FormatOps(report.ops));
  if (++t.frames_since_save >= config_.save_every_frames()) Save(robot, t);
}

void MemoryService::ApplyFrameVlm(const std::string& robot, Tenant& t, const msg::Frame& f, const FrameView& view,
                                  const std::vector<DetectionView>& dets) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool rgb = f.color_encoding() == "rgb8" && f.color().size() == size_t(view.width) * view.height * 3;
  if (!rgb) Reject("frame " + std::to_string(f.seq()) + " of " + robot, "vlm needs rgb8 colour of width*height*3 bytes");
  FrameReport report;
  const VlmResult r = t.vlm->ProcessFrame(&t.memory, view, rgb ? f.color().data() : nullptr, dets, &report);
  t.frame_seq = f.seq();  // consumed either way, as with the geometric proposer
  t.any_frame = true;
  if (r.endpoint_failed) {
    ctx_.counters().Add("vlm_endpoint_failures");
    vlm_log_.Warn(ctx_.log(), robot + ": frame " + std::to_string(f.seq()) + " has no ops: " + r.error);
    ctx_.SetLastError("vlm: " + r.error);
  } else if (r.rejected) {
    // The model's reply changed nothing: counted, logged with the reason and (shortened) reply.
    std::string shown = r.reply.substr(0, 160);
    for (auto& c : shown) {
      if (c == '\n') c = '|';
    }
    ctx_.Reject("vlm_replies_rejected", "vlm reply for frame " + std::to_string(f.seq()) + " of " + robot + " ('" + shown + "')",
                r.error);
  }
  if (r.asked) {
    ctx_.counters().Add("vlm_frames_asked");
    llm::ExportStats(vlm_client_->stats(), "vlm_", &ctx_.counters());  // only what a request changed
  }
  ctx_.counters().Add("frames");
  ctx_.counters().Add("update_us", std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count());
  Publish(robot, t, report.ops, report.ops.empty() ? "" : FormatOps(report.ops));
  if (++t.frames_since_save >= config_.save_every_frames()) Save(robot, t);
}

void MemoryService::OnRobotState(const msg::RobotState& s) {
  Tenant* t = tenants_.Find(s.robot_id());
  if (!t) return;
  const Eigen::Isometry3d base = dds::FromMsg(s.world_T_base());
  if (base.matrix().allFinite()) t->proposer->OnRobotPose(&t->memory, base);
}

void MemoryService::OnAction(const msg::Action& a) {
  Tenant* tp = tenants_.Find(a.robot_id());
  if (!tp) return;  // a robot this memory has no map for
  Tenant& t = *tp;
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

void MemoryService::OnResult(const msg::ActionResult& r) {
  Tenant* tp = tenants_.Find(r.robot_id());
  if (!tp) return;
  Tenant& t = *tp;
  if (r.episode_id() != t.episode) return;
  auto a = t.actions.find(r.action_id());
  if (a == t.actions.end()) {
    // The action may still be on its way.
    if (t.early.size() >= 16) t.early.erase(t.early.begin());
    t.early[r.action_id()] = r;
    return;
  }
  const msg::Action action = a->second;
  t.actions.erase(a);
  ApplyResult(t, action, r);
}

void MemoryService::ApplyResult(Tenant& t, const msg::Action& a, const msg::ActionResult& r) {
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
      ctx_.counters().Add("relabelled_by_pick");
      ctx_.log().info("{}: {} was a {}, by the look at it when picking", r.robot_id(), calls[failed].args()[0], r.seen_instead());
    }
    ops.insert(ops.end(), more.begin(), more.end());
  }
  t.last_action_id = r.action_id();
  Publish(r.robot_id(), t, ops, "");  // always: the state is the result's acknowledgment
  // Each step's end is saved too (not only every save_every_frames frames): a memory restarted
  // mid-episode then resumes from the last step the planner saw acknowledged.
  Save(r.robot_id(), t);
}

void MemoryService::Publish(const std::string& robot, Tenant& t, const std::vector<Op>& ops, const std::string& text) {
  const auto stamp = dds::NowTime();
  if (!ops.empty() || !text.empty()) port_.PublishUpdate(UpdateOf(robot, t.episode, t.frame_seq, t.memory, ops, text));
  port_.PublishState(StateOf(robot, t.episode, t.frame_seq, t.last_action_id, t.memory, stamp));
}

}  // namespace mnemo::memory
