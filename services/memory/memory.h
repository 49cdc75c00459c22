#pragma once
// The Embodied Perception Memory M^t: a list of entities (id, name, 3D centroid, description).
// M^0 is the static layout from the static map; ops change it atomically per frame. No DDS.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "ops.h"

namespace mnemo::memory {

/// A depth frame as ops see it: pixel (u,v) at depth z unprojects to
/// world_T_camera * ((u - cx) z / fx, (v - cy) z / fy, z).
struct FrameView {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double depth_scale = 0.001;      ///< metres per depth unit
  const uint16_t* depth = nullptr;  ///< row-major, borrowed for the call; 0 = invalid
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
  uint64_t seq = 0;

  /// The world point at a pixel; nullopt (with `error`) off the image or on invalid depth.
  std::optional<Eigen::Vector3d> Unproject(int u, int v, std::string* error = nullptr) const;
  double DepthAt(int u, int v) const { return depth[static_cast<size_t>(v) * width + u] * depth_scale; }
};

/// Furniture of the static map (M^0): world-aligned box, metres.
struct Furniture {
  std::string id;
  std::string type;
  std::string room;
  Eigen::AlignedBox3d box;
  bool openable = false;
  bool open = false;
};

struct Entity {
  uint32_t id = 0;
  std::string name;      ///< unique: static map id for furniture, "<category>_<id>" for objects
  std::string category;  ///< "Mug", "CounterTop"
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< world, metres
  EntityState state = EntityState::kNone;
  std::string relation;  ///< "", "on", "in"
  std::string target;    ///< name of the entity it rests on/in
  bool is_static = false;
  uint32_t observations = 0;
  uint64_t last_seen_frame = 0;
  /// How sure the memory is of the category, in [0, 1]: the detector's scores of the views that
  /// voted for it over all views' votes (1/distance-weighted). A confusion (views split between
  /// look-alikes) or a phantom (low scores) rates low; 1 for furniture and what the robot placed.
  float confidence = 1.0f;
  Description description() const { return {category, state, relation, target}; }
};

class Memory {
 public:
  /// M^0: one static entity per furniture; objects cleared; version reset to 0.
  void Reset(const std::vector<Furniture>& furniture);

  /// Validates every op (ids exist, static entities are not removed, pixels on the image with
  /// valid depth, descriptions well formed, relation targets exist), then applies all of them.
  /// False with `error` and nothing changed on the first invalid one. Add ops get their new id.
  bool Apply(std::vector<Op>* ops, const FrameView& frame, std::string* error);

  /// Changes outside the op vocabulary: refined centroids, and what the robot's own actions
  /// imply (held, placed, opened). Return false for an unknown id.
  bool SetCentroid(uint32_t id, const Eigen::Vector3d& c);
  bool SetDescription(uint32_t id, const Description& d);
  void MarkSeen(uint32_t id, uint64_t frame);
  bool SetConfidence(uint32_t id, float confidence);
  /// The robot opened or closed a container (so its contents become visible or hidden).
  void SetFurnitureOpen(const std::string& id, bool open);
  void BumpVersion() { ++version_; }

  const Entity* Find(uint32_t id) const;
  const Entity* FindByName(const std::string& name) const;
  /// The movable entity an action named, even if the memory renamed it since the planner read it:
  /// a category change keeps the id ("book_61" -> "newspaper_61"), so a name not found is
  /// looked up by its id suffix. Null when neither finds a movable entity.
  const Entity* FindActedOn(const std::string& name) const;
  /// A movable entity's name: "<snake_case category>_<id>" ("TeddyBear", 27 -> "teddy_bear_27").
  static std::string EntityName(const std::string& category, uint32_t id);
  const std::map<uint32_t, Entity>& entities() const { return entities_; }
  const std::vector<Furniture>& furniture() const { return furniture_; }
  const Furniture* FindFurniture(const std::string& id) const;
  uint64_t version() const { return version_; }
  uint32_t next_id() const { return next_id_; }

  /// Restores a saved state (see MemoryStore).
  void Restore(std::vector<Furniture> furniture, std::map<uint32_t, Entity> entities, uint32_t next_id, uint64_t version);

 private:
  /// A movable entity's category changes (a confusion corrected): its name follows, category_id,
  /// since the executor reads the category from the name the planner acts on.
  static void SetCategory(Entity* e, const std::string& category);

  std::vector<Furniture> furniture_;
  std::map<uint32_t, Entity> entities_;
  uint32_t next_id_ = 1;
  uint64_t version_ = 0;
};

}  // namespace mnemo::memory
