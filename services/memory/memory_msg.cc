#include "memory_msg.h"

#include <set>

#include "dds/convert.h"

namespace mnemo::memory {

GraphScores ScoreMemoryState(const msg::MemoryState& ms, const msg::GroundTruth& gt) {
  std::map<uint32_t, Entity> ents;
  for (const auto& e : ms.entities()) {
    Entity x;
    x.id = e.id();
    x.name = e.name();
    x.category = e.category();
    x.centroid = dds::FromMsg(e.centroid());
    x.is_static = e.is_static();
    if (!e.relations().empty()) {
      x.relation = e.relations()[0].predicate();
      x.target = e.relations()[0].target();
    }
    ents[x.id] = x;
  }
  Memory m;
  m.Restore({}, std::move(ents), 0, ms.version());
  const std::set<std::string> seen(gt.observed_ids().begin(), gt.observed_ids().end());
  std::vector<GroundTruthObject> observable;
  for (const auto& o : gt.objects()) {
    if (!seen.count(o.id()) || o.relation() == msg::REL_HELD) continue;
    observable.push_back({o.id(), o.type(), dds::FromMsg(o.position()), o.relation() == msg::REL_IN ? "in" : "on", o.parent_id()});
  }
  return ScoreGraph(m, observable);
}

bool FurnitureOf(const msg::StaticMap& m, std::vector<Furniture>* out, std::string* why) {
  out->clear();
  for (const auto& f : m.furniture()) {
    const Eigen::Vector3d c = dds::FromMsg(f.center()), s = dds::FromMsg(f.size());
    if (!c.allFinite() || !s.allFinite() || (s.array() < 0).any()) {
      *why = "furniture " + f.id() + " has a bad box";
      return false;
    }
    out->push_back({f.id(), f.type(), f.room_id(), Eigen::AlignedBox3d(c - s / 2, c + s / 2), f.openable(), f.is_open()});
  }
  return true;
}

bool LabelImageOf(const msg::Detections& d, const msg::CameraIntrinsics& k, std::vector<uint16_t>* mask,
                  std::vector<DetectionView>* views, std::string* why) {
  if (d.width() != k.width() || d.height() != k.height()) {
    *why = "detections of a " + std::to_string(d.width()) + "x" + std::to_string(d.height()) + " image for a " +
           std::to_string(k.width()) + "x" + std::to_string(k.height()) + " frame";
    return false;
  }
  std::vector<BoxDetection> boxes;
  for (const auto& b : d.detections()) {
    boxes.push_back({b.label().to_string(), b.score(), b.u_min(), b.v_min(), b.u_max(), b.v_max(),
                     std::vector<uint32_t>(b.mask_rle().begin(), b.mask_rle().end())});
  }
  return ToLabelImage(boxes, static_cast<int>(k.width()), static_cast<int>(k.height()), mask, views, why);
}

msg::MemoryUpdate UpdateOf(const std::string& robot, const std::string& episode, uint64_t frame_seq, const Memory& memory,
                           const std::vector<Op>& ops, const std::string& text) {
  msg::MemoryUpdate u;
  u.robot_id(robot);
  u.episode_id(episode);
  u.frame_seq(frame_seq);
  u.version(memory.version());
  u.text(text);
  for (const auto& op : ops) {
    msg::MemoryOp m;
    m.kind(op.kind == OpKind::kAdd      ? msg::OP_ADD
           : op.kind == OpKind::kUpdate ? msg::OP_UPDATE
           : op.kind == OpKind::kRemove ? msg::OP_REMOVE
                                        : msg::OP_NO_UPDATES);
    m.entity_id(op.id);
    m.u(op.u);
    m.v(op.v);
    m.description(op.description);
    if (const Entity* e = memory.Find(op.id)) m.position(dds::ToMsg(e->centroid));
    u.ops().push_back(m);
  }
  return u;
}

msg::MemoryState StateOf(const std::string& robot, const std::string& episode, uint64_t frame_seq,
                         const std::string& last_action_id, const Memory& memory, const msg::Time& stamp) {
  msg::MemoryState s;
  s.robot_id(robot);
  s.episode_id(episode);
  s.version(memory.version());
  s.frame_seq(frame_seq);
  s.last_action_id(last_action_id);
  s.stamp(stamp);
  for (const auto& [id, e] : memory.entities()) {
    msg::Entity me;
    me.id(e.id);
    me.name(e.name);
    me.category(e.category);
    me.centroid(dds::ToMsg(e.centroid));
    me.state(std::string(EntityStateName(e.state)));
    if (!e.relation.empty()) {
      msg::EntityRelation rel;
      rel.predicate(e.relation);
      rel.target(e.target);
      me.relations().push_back(rel);
    }
    me.is_static(e.is_static);
    me.observations(e.observations);
    me.confidence(e.confidence);
    s.entities().push_back(me);
  }
  return s;
}

}  // namespace mnemo::memory
