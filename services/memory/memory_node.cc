#include "memory_node.h"

#include <dirent.h>
#include <sys/stat.h>

#include <cmath>

#include "core/shutdown.h"
#include "dds/convert.h"
#include "dds/skills.h"
#include "memory_store.h"

namespace mnemo::memory {

bool ValidateConfig(const config::MemoryConfig& c, const ConfigLoader& loader, ConfigError* error) {
  auto fail = [&](const std::string& f, const std::string& why) {
    *error = loader.ErrorAt(c, f, why);
    return false;
  };
  if (c.save_every_frames() < 1) return fail("save_every_frames", "must be >= 1");
  if (c.min_sightings() < 1) return fail("min_sightings", "must be >= 1");
  if (c.remove_after_misses() < 1) return fail("remove_after_misses", "must be >= 1");
  if (!(c.association_gate_m() > 0 && c.association_gate_m() <= 2)) return fail("association_gate_m", "must be in (0, 2] metres");
  if (!c.state_dir().empty()) {
    struct stat st;
    if (stat(c.state_dir().c_str(), &st) != 0 && mkdir(c.state_dir().c_str(), 0755) != 0) {
      return fail("state_dir", "cannot create directory '" + c.state_dir() + "'");
    }
  }
  return true;
}

std::unique_ptr<MemoryNode> MemoryNode::Create(const config::MemoryConfig& config, ServiceRuntime& runtime, std::string* error) {
  std::unique_ptr<MemoryNode> n(new MemoryNode(config, runtime));
  if (!n->Init(error)) return nullptr;
  return n;
}

MemoryNode::~MemoryNode() {
  maps_.reset();
  frames_.reset();
  robot_states_.reset();
  actions_.reset();
  results_.reset();
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& [robot, t] : tenants_) Save(robot, t);
}

std::string MemoryNode::StatePath(const std::string& robot) const { return config_.state_dir() + "/" + robot + ".memory.pb"; }

MemoryNode::Tenant& MemoryNode::TenantFor(const std::string& robot) {
  auto it = tenants_.find(robot);
  if (it != tenants_.end()) return it->second;
  Tenant& t = tenants_[robot];
  ProposerOptions po;
  po.min_sightings = config_.min_sightings();
  po.remove_after_misses = config_.remove_after_misses();
  po.refine = config_.refine_centroids();
  po.same_label_gate_m = config_.association_gate_m();
  t.proposer = std::make_unique<GeometricProposer>(po);
  return t;
}

bool MemoryNode::Init(std::string* error) {
  auto& p = rt_.participant();
  using namespace dds::topics;
  updates_ = dds::Writer<msg::MemoryUpdatePubSubType>::Create(p, kMemoryUpdates, error);
  state_ = dds::Writer<msg::MemoryStatePubSubType>::Create(p, kMemoryState, error);
  if (!updates_ || !state_) return false;
  // Resume: every saved robot memory in state_dir.
  if (!config_.state_dir().empty()) {
    if (DIR* d = opendir(config_.state_dir().c_str())) {
      while (dirent* e = readdir(d)) {
        const std::string name = e->d_name;
        const std::string suffix = ".memory.pb";
        if (name.size() <= suffix.size() || name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) continue;
        const std::string robot = name.substr(0, name.size() - suffix.size());
        Tenant& t = TenantFor(robot);
        StoredMemory meta;
        std::string why;
        if (!LoadMemory(StatePath(robot), &t.memory, &meta, &why)) {
          Reject("saved memory", why);
          tenants_.erase(robot);
          continue;
        }
        t.episode = meta.episode_id;
        t.frame_seq = meta.frame_seq;
        t.have_map = !t.memory.furniture().empty();
        rt_.log().info("resumed memory of {} (episode {}, {} entities, version {})", robot, t.episode,
                       t.memory.entities().size(), t.memory.version());
        Publish(robot, t, {}, "");
      }
      closedir(d);
    }
  }
  maps_ = dds::Reader<msg::StaticMapPubSubType>::Create(p, kStaticMap, [this](const auto& m) { OnStaticMap(m); }, error);
  frames_ = dds::Reader<msg::FramePubSubType>::Create(p, kFrames, [this](const auto& f) { OnFrame(f); }, error);
  robot_states_ = dds::Reader<msg::RobotStatePubSubType>::Create(p, kRobotState, [this](const auto& s) { OnRobotState(s); }, error);
  actions_ = dds::Reader<msg::ActionPubSubType>::Create(p, kActions, [this](const auto& a) { OnAction(a); }, error);
  results_ = dds::Reader<msg::ActionResultPubSubType>::Create(p, kActionResults, [this](const auto& r) { OnResult(r); }, error);
  return maps_ && frames_ && robot_states_ && actions_ && results_;
}

void MemoryNode::Reject(const std::string& what, const std::string& why) {
  rt_.counters().Add("inputs_rejected");
  rt_.health().SetLastError(what + ": " + why);
  rt_.log().warn("rejected {}: {}", what, why);
}

void MemoryNode::Save(const std::string& robot, Tenant& t) {
  if (config_.state_dir().empty() || !t.have_map) return;
  std::string error;
  if (!SaveMemory(StatePath(robot), t.memory, {robot, t.episode, t.frame_seq}, &error)) {
    rt_.counters().Add("save_failures");
    rt_.log().error("saving memory: {}", error);
  }
  t.frames_since_save = 0;
}

void MemoryNode::OnStaticMap(const msg::StaticMap& m) {
  std::lock_guard<std::mutex> lock(mutex_);
  Tenant& t = TenantFor(m.robot_id());
  if (t.have_map && t.episode == m.episode_id()) return;  // the same episode (a resumed memory, or a re-send)
  std::vector<Furniture> furniture;
  std::map<std::string, std::string> room_names;
  for (const auto& f : m.furniture()) {
    const Eigen::Vector3d c = dds::FromMsg(f.center()), s = dds::FromMsg(f.size());
    if (!c.allFinite() || !s.allFinite() || (s.array() < 0).any()) {
      Reject("static map of " + m.robot_id(), "furniture " + f.id() + " has a bad box");
      return;
    }
    furniture.push_back({f.id(), f.type(), f.room_id(), Eigen::AlignedBox3d(c - s / 2, c + s / 2), f.openable(), f.is_open()});
  }
  t.memory.Reset(furniture);
  t.proposer->Reset();
  t.episode = m.episode_id();
  t.have_map = true;
  t.actions.clear();
  rt_.counters().Add("episodes");
  rt_.log().info("{}: episode {} with {} receptacles", m.robot_id(), t.episode, furniture.size());
  Publish(m.robot_id(), t, {}, "");
  Save(m.robot_id(), t);
}

void MemoryNode::OnFrame(const msg::Frame& f) {
  const std::string robot = f.robot_id().to_string();
  const auto& k = f.intrinsics();
  const size_t n = static_cast<size_t>(k.width()) * k.height();
  std::string why;
  const Eigen::Isometry3d pose = dds::FromMsg(f.world_T_camera());
  if (k.width() == 0 || k.height() == 0 || f.depth().size() != n * 2) why = "depth is not width*height*2 bytes";
  else if (!f.mask().empty() && f.mask().size() != n * 2) why = "mask is not width*height*2 bytes";
  else if (!(k.fx() > 0 && k.fy() > 0 && k.depth_scale() > 0)) why = "intrinsics fx, fy and depth_scale must be > 0";
  else if (!pose.matrix().allFinite()) why = "camera pose is not finite";
  if (!why.empty()) {
    Reject("frame " + std::to_string(f.seq()) + " of " + robot, why);
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  Tenant& t = TenantFor(robot);
  if (!t.have_map || f.episode_id().to_string() != t.episode) {
    rt_.counters().Add("frames_before_map");  // M^0 comes first; the map is transient local, so it follows
    return;
  }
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
  view.world_T_camera = pose;
  view.seq = f.seq();
  std::vector<DetectionView> dets;
  for (const auto& d : f.detections()) {
    if (d.u_min() > d.u_max() || d.v_min() > d.v_max()) continue;
    dets.push_back({d.label().to_string(), d.score(), d.u_min(), d.v_min(), d.u_max(), d.v_max(), d.mask_value()});
  }
  const uint16_t* mask = f.mask().empty() ? nullptr : reinterpret_cast<const uint16_t*>(f.mask().data());
  if (!mask) dets.clear();  // without a mask a box is no segment
  FrameReport report;
  const auto t0 = std::chrono::steady_clock::now();
  if (!t.proposer->ProcessFrame(&t.memory, view, dets, mask, &report, &why)) {
    Reject("ops for frame " + std::to_string(f.seq()), why);
    return;
  }
  rt_.counters().Add("frames");
  rt_.counters().Add("update_us", std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count());
  t.frame_seq = f.seq();
  Publish(robot, t, report.ops, FormatOps(report.ops));
  if (++t.frames_since_save >= config_.save_every_frames()) Save(robot, t);
}

void MemoryNode::OnRobotState(const msg::RobotState& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = tenants_.find(s.robot_id());
  if (it == tenants_.end()) return;
  const Eigen::Isometry3d base = dds::FromMsg(s.world_T_base());
  if (base.matrix().allFinite()) it->second.proposer->OnRobotPose(&it->second.memory, base);
}

void MemoryNode::OnAction(const msg::Action& a) {
  std::lock_guard<std::mutex> lock(mutex_);
  Tenant& t = TenantFor(a.robot_id());
  if (t.actions.size() > 1000) t.actions.clear();  // results lost long ago; do not grow forever
  t.actions[a.action_id()] = a;
}

void MemoryNode::OnResult(const msg::ActionResult& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = tenants_.find(r.robot_id());
  if (it == tenants_.end()) return;
  Tenant& t = it->second;
  auto a = t.actions.find(r.action_id());
  if (a == t.actions.end()) return;
  std::vector<Op> ops;
  const auto& calls = a->second.calls();
  for (size_t k = 0; k < calls.size() && k < r.calls_executed(); ++k) {
    const char* skill = dds::SkillName(calls[k].skill());
    if (!skill) continue;
    auto more = t.proposer->ApplyAction(&t.memory, skill, calls[k].args());
    ops.insert(ops.end(), more.begin(), more.end());
  }
  t.actions.erase(a);
  if (!ops.empty()) Publish(r.robot_id(), t, ops, "");
}

void MemoryNode::Publish(const std::string& robot, Tenant& t, const std::vector<Op>& ops, const std::string& text) {
  const auto stamp = dds::NowTime();
  if (!ops.empty() || !text.empty()) {
    msg::MemoryUpdate u;
    u.robot_id(robot);
    u.episode_id(t.episode);
    u.frame_seq(t.frame_seq);
    u.version(t.memory.version());
    u.text(text);
    for (const auto& op : ops) {
      msg::MemoryOp m;
      m.kind(op.kind == OpKind::kAdd ? msg::OP_ADD : op.kind == OpKind::kUpdate ? msg::OP_UPDATE
             : op.kind == OpKind::kRemove ? msg::OP_REMOVE : msg::OP_NO_UPDATES);
      m.entity_id(op.id);
      m.u(op.u);
      m.v(op.v);
      m.description(op.description);
      if (const Entity* e = t.memory.Find(op.id)) m.position(dds::ToMsg(e->centroid));
      u.ops().push_back(m);
    }
    updates_->Write(u);
  }
  msg::MemoryState s;
  s.robot_id(robot);
  s.episode_id(t.episode);
  s.version(t.memory.version());
  s.frame_seq(t.frame_seq);
  s.stamp(stamp);
  for (const auto& [id, e] : t.memory.entities()) {
    msg::Entity me;
    me.id(e.id);
    me.name(e.name);
    me.category(e.category);
    me.centroid(dds::ToMsg(e.centroid));
    me.state(e.state);
    if (!e.relation.empty()) {
      msg::EntityRelation rel;
      rel.predicate(e.relation);
      rel.target(e.target);
      me.relations().push_back(rel);
    }
    me.is_static(e.is_static);
    me.observations(e.observations);
    s.entities().push_back(me);
  }
  state_->Write(s);
}

int MemoryNode::Run() {
  rt_.AnnounceReady();
  WaitForShutdown();
  return kExitOk;
}

}  // namespace mnemo::memory
