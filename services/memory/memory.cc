#include "memory.h"

#include <set>

#include "core/text.h"

namespace mnemo::memory {

std::optional<Eigen::Vector3d> FrameView::Unproject(int u, int v, std::string* error) const {
  if (u < 0 || v < 0 || u >= width || v >= height) {
    if (error) *error = "pixel (" + std::to_string(u) + "," + std::to_string(v) + ") is off the " + std::to_string(width) + "x" + std::to_string(height) + " image";
    return std::nullopt;
  }
  if (!depth || depth[static_cast<size_t>(v) * width + u] == 0) {
    if (error) *error = "pixel (" + std::to_string(u) + "," + std::to_string(v) + ") has no valid depth";
    return std::nullopt;
  }
  const double z = DepthAt(u, v);
  return world_T_camera * Eigen::Vector3d((u - cx) * z / fx, (v - cy) * z / fy, z);
}

void Memory::Reset(const std::vector<Furniture>& furniture) {
  furniture_ = furniture;
  entities_.clear();
  next_id_ = 1;
  version_ = 0;
  for (const auto& f : furniture_) {
    Entity e;
    e.id = next_id_++;
    e.name = f.id;
    e.category = f.type;
    e.centroid = f.box.center();
    e.state = f.openable ? (f.open ? EntityState::kOpen : EntityState::kClosed) : EntityState::kNone;
    e.is_static = true;
    entities_[e.id] = e;
  }
}

const Entity* Memory::Find(uint32_t id) const {
  auto it = entities_.find(id);
  return it == entities_.end() ? nullptr : &it->second;
}

const Entity* Memory::FindByName(const std::string& name) const {
  for (const auto& [id, e] : entities_) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

const Entity* Memory::FindActedOn(const std::string& name) const {
  if (const Entity* e = FindByName(name)) return e->is_static ? nullptr : e;
  const size_t us = name.rfind('_');
  if (us == std::string::npos || us + 1 >= name.size()) return nullptr;
  uint32_t id = 0;
  for (size_t k = us + 1; k < name.size(); ++k) {
    if (name[k] < '0' || name[k] > '9' || id > 100000000u) return nullptr;
    id = id * 10 + static_cast<uint32_t>(name[k] - '0');
  }
  const Entity* e = Find(id);
  return e && !e->is_static ? e : nullptr;
}

const Furniture* Memory::FindFurniture(const std::string& id) const {
  for (const auto& f : furniture_) {
    if (f.id == id) return &f;
  }
  return nullptr;
}

bool Memory::Apply(std::vector<Op>* ops, const FrameView& frame, std::string* error) {
  struct Planned {
    Eigen::Vector3d position;
    Description description;
  };
  std::vector<Planned> planned(ops->size());
  std::set<uint32_t> removed;
  // Validate everything first: a rejected batch changes nothing.
  for (size_t i = 0; i < ops->size(); ++i) {
    const Op& op = (*ops)[i];
    const std::string where = "op " + std::to_string(i + 1) + " (" + FormatOp(op).substr(0, 60) + "): ";
    if (op.kind == OpKind::kNoUpdates) continue;
    const Entity* e = nullptr;
    if (op.kind != OpKind::kAdd) {
      e = Find(op.id);
      if (!e || removed.count(op.id)) {
        *error = where + "no entity " + std::to_string(op.id);
        return false;
      }
    }
    if (op.kind == OpKind::kRemove) {
      if (e->is_static) {
        *error = where + "entity " + std::to_string(op.id) + " is part of the static map";
        return false;
      }
      removed.insert(op.id);
      continue;
    }
    std::string why;
    const auto p = frame.Unproject(op.u, op.v, &why);
    if (!p) {
      *error = where + why;
      return false;
    }
    if (!ParseDescription(op.description, &planned[i].description, &why)) {
      *error = where + why;
      return false;
    }
    const auto& d = planned[i].description;
    if (!d.target.empty() && !FindByName(d.target)) {
      *error = where + "relation target '" + d.target + "' is not in memory";
      return false;
    }
    if (e && e->is_static && d.category != e->category) {
      *error = where + "static entity " + e->name + " cannot become a '" + d.category + "'";
      return false;
    }
    planned[i].position = *p;
  }
  bool changed = false;
  for (size_t i = 0; i < ops->size(); ++i) {
    Op& op = (*ops)[i];
    switch (op.kind) {
      case OpKind::kNoUpdates:
        break;
      case OpKind::kRemove:
        entities_.erase(op.id);
        changed = true;
        break;
      case OpKind::kAdd: {
        Entity e;
        e.id = next_id_++;
        SetCategory(&e, planned[i].description.category);
        e.state = planned[i].description.state;
        e.relation = planned[i].description.relation;
        e.target = planned[i].description.target;
        e.centroid = planned[i].position;
        e.observations = 1;
        e.last_seen_frame = frame.seq;
        op.id = e.id;
        entities_[e.id] = e;
        changed = true;
        break;
      }
      case OpKind::kUpdate: {
        Entity& e = entities_[op.id];
        const auto& d = planned[i].description;
        if (!e.is_static) {
          SetCategory(&e, d.category);
          e.centroid = planned[i].position;
        }
        e.state = d.state;
        e.relation = d.relation;
        e.target = d.target;
        ++e.observations;
        e.last_seen_frame = frame.seq;
        changed = true;
        break;
      }
    }
  }
  if (changed) ++version_;
  return true;
}

bool Memory::SetCentroid(uint32_t id, const Eigen::Vector3d& c) {
  auto it = entities_.find(id);
  if (it == entities_.end() || !c.allFinite()) return false;
  it->second.centroid = c;
  return true;
}

bool Memory::SetConfidence(uint32_t id, float confidence) {
  auto it = entities_.find(id);
  if (it == entities_.end() || !(confidence >= 0 && confidence <= 1)) return false;
  it->second.confidence = confidence;
  return true;
}

bool Memory::SetDescription(uint32_t id, const Description& d) {
  auto it = entities_.find(id);
  if (it == entities_.end()) return false;
  it->second.state = d.state;
  it->second.relation = d.relation;
  it->second.target = d.target;
  if (!it->second.is_static) SetCategory(&it->second, d.category);
  return true;
}

void Memory::SetCategory(Entity* e, const std::string& category) {
  if (e->category == category && !e->name.empty()) return;
  e->category = category;
  e->name = EntityName(category, e->id);
}

std::string Memory::EntityName(const std::string& category, uint32_t id) {
  std::string name = SnakeCase(category) + "_" + std::to_string(id);
  for (auto& c : name) {
    if (c == ' ') c = '_';
  }
  return name;
}

void Memory::MarkSeen(uint32_t id, uint64_t frame) {
  auto it = entities_.find(id);
  if (it == entities_.end()) return;
  ++it->second.observations;
  it->second.last_seen_frame = frame;
}

void Memory::SetFurnitureOpen(const std::string& id, bool open) {
  for (auto& f : furniture_) {
    if (f.id == id) f.open = open;
  }
}

void Memory::Restore(std::vector<Furniture> furniture, std::map<uint32_t, Entity> entities, uint32_t next_id,
                     uint64_t version) {
  furniture_ = std::move(furniture);
  entities_ = std::move(entities);
  next_id_ = next_id;
  version_ = version;
}

}  // namespace mnemo::memory
