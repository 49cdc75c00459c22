#include "dds/validate.h"

#include <cmath>

#include "core/ids.h"

namespace mnemo::dds {
namespace {

bool Finite(double v) { return std::isfinite(v) && std::fabs(v) <= Limits::kMaxCoordinate; }

std::string CheckVec(const msg::Vector3& v, const char* field) {
  return Finite(v.x()) && Finite(v.y()) && Finite(v.z()) ? "" : std::string(field) + " is not finite or out of range";
}

std::string CheckText(const std::string& s, size_t max, const char* field) {
  return s.size() <= max ? "" : std::string(field) + " is " + std::to_string(s.size()) + " bytes (at most " + std::to_string(max) + ")";
}

std::string CheckId(const std::string& id, const char* field, bool required) {
  if (id.empty() && !required) return "";
  std::string why;
  return ValidId(id, &why) ? "" : std::string(field) + " " + why;
}

std::string CheckGoals(const std::vector<msg::GoalPredicate>& goals, const char* field) {
  if (goals.size() > Limits::kMaxGoals) return std::string(field) + ": more than " + std::to_string(Limits::kMaxGoals) + " goals";
  for (const auto& g : goals) {
    for (const auto* s : {&g.predicate(), &g.subject(), &g.target()}) {
      if (auto e = CheckText(*s, Limits::kMaxName, field); !e.empty()) return e;
    }
  }
  return "";
}

#define MNEMO_TRY(expr)            \
  do {                             \
    std::string e_ = (expr);       \
    if (!e_.empty()) return e_;    \
  } while (0)

}  // namespace

std::string CheckPose(const msg::Pose& p, const char* field) {
  MNEMO_TRY(CheckVec(p.position(), field));
  const auto& q = p.orientation();
  const double n = std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w());
  if (!(std::fabs(n - 1) < 1e-3)) return std::string(field) + " orientation is not a unit quaternion";
  return "";
}

std::string CheckRobotAndEpisode(const std::string& robot, const std::string& episode, bool episode_required) {
  std::string why;
  if (!ValidRobotId(robot, &why)) return "robot_id " + why;
  return CheckId(episode, "episode_id", episode_required);
}

std::string Check(const msg::Frame& f) {
  MNEMO_TRY(CheckRobotAndEpisode(f.robot_id().to_string(), f.episode_id().to_string(), false));
  const auto& k = f.intrinsics();
  const size_t n = static_cast<size_t>(k.width()) * k.height();
  if (k.width() == 0 || k.height() == 0 || k.width() > 640 || k.height() > 480) return "image size must be in [1, 640] x [1, 480]";
  if (f.depth().size() != n * 2) return "depth is not width*height*2 bytes";
  if (!f.mask().empty() && f.mask().size() != n * 2) return "mask is not width*height*2 bytes";
  if (!f.color().empty() && f.color().size() != n * 3) return "color is not width*height*3 bytes";
  if (!(std::isfinite(k.fx()) && std::isfinite(k.fy()) && k.fx() > 0 && k.fy() > 0)) return "intrinsics fx, fy must be finite and > 0";
  // The principal point lies on the image (NaN fails both comparisons).
  if (!(k.cx() >= 0 && k.cx() <= k.width() && k.cy() >= 0 && k.cy() <= k.height())) return "principal point cx, cy must lie on the image";
  if (!(std::isfinite(k.depth_scale()) && k.depth_scale() > 0 && k.depth_scale() < 1)) return "depth_scale must be in (0, 1) metres per unit";
  MNEMO_TRY(CheckPose(f.world_T_camera(), "world_T_camera"));
  for (const auto& d : f.detections()) {
    if (d.u_min() > d.u_max() || d.v_min() > d.v_max() || d.u_max() >= k.width() || d.v_max() >= k.height()) {
      return "detection box off the image or inverted";
    }
    if (!std::isfinite(d.score())) return "detection score is not finite";
  }
  return "";
}

std::string Check(const msg::Detections& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id().to_string(), m.episode_id().to_string(), false));
  if (m.width() == 0 || m.height() == 0 || m.width() > 640 || m.height() > 480) return "image size must be in [1, 640] x [1, 480]";
  if (!std::isfinite(m.inference_ms()) || m.inference_ms() < 0) return "inference_ms must be finite and >= 0";
  for (const auto& d : m.detections()) {
    if (d.u_min() > d.u_max() || d.v_min() > d.v_max() || d.u_max() >= m.width() || d.v_max() >= m.height()) {
      return "detection box off the image or inverted";
    }
    if (!(std::isfinite(d.score()) && d.score() >= 0 && d.score() <= 1)) return "detection score must be in [0, 1]";
    if (d.label().to_string().empty()) return "detection label is empty";
    // The runs cover the box exactly: a mask that says more or less than its box is no mask.
    if (!d.mask_rle().empty()) {
      const uint64_t area = uint64_t(d.u_max() - d.u_min() + 1) * (d.v_max() - d.v_min() + 1);
      uint64_t sum = 0;
      for (uint32_t c : d.mask_rle()) sum += c;
      if (sum != area) return "detection mask_rle runs sum to " + std::to_string(sum) + ", not the box's " + std::to_string(area) + " pixels";
    }
  }
  return "";
}

std::string Check(const msg::RobotState& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id(), m.episode_id(), false));
  MNEMO_TRY(CheckPose(m.world_T_base(), "world_T_base"));
  MNEMO_TRY(CheckPose(m.world_T_camera(), "world_T_camera"));
  MNEMO_TRY(CheckText(m.held_object(), Limits::kMaxName, "held_object"));
  MNEMO_TRY(CheckText(m.room_id(), Limits::kMaxName, "room_id"));
  if (!(std::isfinite(m.odometry_m()) && m.odometry_m() >= 0)) return "odometry_m must be finite and >= 0";
  return "";
}

std::string Check(const msg::GroundTruth& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id(), m.episode_id(), false));
  MNEMO_TRY(CheckPose(m.true_world_T_base(), "true_world_T_base"));
  if (m.objects().size() > Limits::kMaxEntities) return "more than " + std::to_string(Limits::kMaxEntities) + " objects";
  for (const auto& o : m.objects()) {
    MNEMO_TRY(CheckText(o.id(), Limits::kMaxName, "object id"));
    MNEMO_TRY(CheckText(o.type(), Limits::kMaxName, "object type"));
    MNEMO_TRY(CheckText(o.parent_id(), Limits::kMaxName, "object parent_id"));
  }
  return "";
}

std::string Check(const msg::StaticMap& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id(), m.episode_id(), true));
  if (m.rooms().size() > Limits::kMaxRooms) return "more than " + std::to_string(Limits::kMaxRooms) + " rooms";
  if (m.furniture().size() > Limits::kMaxFurniture) return "more than " + std::to_string(Limits::kMaxFurniture) + " furniture";
  const auto& g = m.grid();
  if (!(std::isfinite(g.resolution_m()) && g.resolution_m() >= Limits::kMinGridResolution && g.resolution_m() <= 1)) {
    return "grid resolution_m must be in [0.01, 1]";
  }
  if (static_cast<uint64_t>(g.width()) * g.height() > Limits::kMaxGridCells) return "grid has more than 4e6 cells";
  if (g.cells().size() != static_cast<size_t>(g.width()) * g.height()) return "grid cells do not match width*height";
  if (!Finite(g.origin().x()) || !Finite(g.origin().y())) return "grid origin is not finite";
  for (const auto& r : m.rooms()) {
    MNEMO_TRY(CheckText(r.id(), Limits::kMaxName, "room id"));
    if (!Finite(r.min().x()) || !Finite(r.min().y()) || !Finite(r.max().x()) || !Finite(r.max().y())) return "room " + r.id() + " bounds are not finite";
    if (static_cast<int>(r.type()) < 0 || r.type() > msg::ROOM_OTHER) return "room " + r.id() + " type out of range";
  }
  for (const auto& f : m.furniture()) {
    MNEMO_TRY(CheckText(f.id(), Limits::kMaxName, "furniture id"));
    MNEMO_TRY(CheckText(f.type(), Limits::kMaxName, "furniture type"));
    MNEMO_TRY(CheckVec(f.center(), "furniture center"));
    const auto& s = f.size();
    if (!(s.x() >= 0 && s.y() >= 0 && s.z() >= 0 && s.x() <= Limits::kMaxFurnitureSize && s.y() <= Limits::kMaxFurnitureSize &&
          s.z() <= Limits::kMaxFurnitureSize)) {
      return "furniture " + f.id() + " size must be in [0, 50] m";
    }
    if (!std::isfinite(f.yaw())) return "furniture " + f.id() + " yaw is not finite";
  }
  return "";
}

std::string Check(const msg::Task& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id(), m.episode_id(), true));
  MNEMO_TRY(CheckId(m.task_id(), "task_id", true));
  MNEMO_TRY(CheckText(m.instruction(), Limits::kMaxText, "instruction"));
  if (m.goals().empty()) return "no goal predicates";
  return CheckGoals(m.goals(), "goals");
}

std::string Check(const msg::Action& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id(), m.episode_id(), false));
  MNEMO_TRY(CheckId(m.action_id(), "action_id", true));
  MNEMO_TRY(CheckId(m.task_id(), "task_id", false));
  MNEMO_TRY(CheckText(m.program(), Limits::kMaxText, "program"));
  if (!(m.planned_distance_m() >= -1 && m.planned_distance_m() <= 1e5)) return "planned_distance_m not in [-1, 1e5] metres";
  if (m.calls().empty()) return "no skill calls";
  if (m.calls().size() > Limits::kMaxCalls) return "more than " + std::to_string(Limits::kMaxCalls) + " skill calls";
  for (const auto& c : m.calls()) {
    if (static_cast<int>(c.skill()) < 0 || c.skill() > msg::SKILL_DONE) return "skill value out of range";
    if (c.args().size() > Limits::kMaxArgs) return "a call has more than 8 arguments";
    for (const auto& a : c.args()) MNEMO_TRY(CheckText(a, Limits::kMaxName, "call argument"));
    if (c.has_target_position()) MNEMO_TRY(CheckVec(c.target_position(), "target_position"));
  }
  return CheckGoals(m.target_state(), "target_state");
}

std::string Check(const msg::ActionResult& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id(), m.episode_id(), false));
  MNEMO_TRY(CheckId(m.action_id(), "action_id", true));
  MNEMO_TRY(CheckText(m.failure_reason(), Limits::kMaxText, "failure_reason"));
  MNEMO_TRY(CheckText(m.seen_instead(), Limits::kMaxName, "seen_instead"));
  if (!m.seen_instead().empty() && m.success()) return "seen_instead is for failed steps only";
  if (!(std::isfinite(m.travel_m()) && m.travel_m() >= 0)) return "travel_m must be finite and >= 0";
  if (static_cast<int>(m.cause()) < 0 || m.cause() > msg::CAUSE_EPISODE_DONE) return "cause out of range";
  if (m.success() != (m.cause() == msg::CAUSE_NONE)) return "cause must be CAUSE_NONE exactly when the step succeeded";
  return "";
}

std::string Check(const msg::MemoryState& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id(), m.episode_id(), false));
  MNEMO_TRY(CheckId(m.last_action_id(), "last_action_id", false));
  if (m.entities().size() > Limits::kMaxEntities) return "more than 10000 entities";
  for (const auto& e : m.entities()) {
    MNEMO_TRY(CheckText(e.name(), Limits::kMaxName, "entity name"));
    MNEMO_TRY(CheckText(e.category(), Limits::kMaxName, "entity category"));
    MNEMO_TRY(CheckText(e.state(), Limits::kMaxName, "entity state"));
    MNEMO_TRY(CheckVec(e.centroid(), "entity centroid"));
    if (e.relations().size() > Limits::kMaxArgs) return "an entity has more than 8 relations";
  }
  return "";
}

std::string Check(const msg::MemoryUpdate& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id(), m.episode_id(), false));
  MNEMO_TRY(CheckText(m.text(), 1 << 20, "text"));
  if (m.ops().size() > Limits::kMaxEntities) return "more than 10000 ops";
  return "";
}

std::string Check(const msg::EpisodeAssignment& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id(), m.episode_id(), true));
  MNEMO_TRY(CheckId(m.assignment_id(), "assignment_id", true));
  MNEMO_TRY(CheckId(m.retry_of(), "retry_of", false));
  if (m.retry_of() == m.episode_id()) return "an episode cannot replace itself (retry_of)";
  if (m.home_seed() > (1ull << 62)) return "home_seed above 2^62";
  if (m.snapshot().size() > Limits::kMaxPayload) return "snapshot larger than 16 MB";
  if (!m.task().goals().empty()) {
    MNEMO_TRY(Check(m.task()));
    if (m.task().robot_id() != m.robot_id() || m.task().episode_id() != m.episode_id()) {
      return "the task names another robot or episode than the assignment";
    }
  }
  return "";
}

std::string Check(const msg::PolicyUpdate& m) {
  MNEMO_TRY(CheckId(m.model(), "model", true));
  MNEMO_TRY(CheckText(m.format(), Limits::kMaxName, "format"));
  if (m.payload().size() > Limits::kMaxPayload) return "payload larger than 16 MB";
  return "";
}

std::string Check(const msg::StepFeedback& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id(), m.episode_id(), false));
  MNEMO_TRY(CheckId(m.action_id(), "action_id", true));
  return CheckText(m.reason(), Limits::kMaxText, "reason");
}

std::string Check(const msg::EpisodeRecord& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id(), m.episode_id(), true));
  if (m.nodes().size() > 100000) return "nodes more than 100000";
  if (m.record().size() > Limits::kMaxPayload) return "record larger than 16 MB";
  return "";
}

std::string Check(const msg::TaskFeedback& m) {
  MNEMO_TRY(CheckRobotAndEpisode(m.robot_id(), m.episode_id(), false));
  MNEMO_TRY(CheckId(m.task_id(), "task_id", false));
  if (!(m.percent_complete() >= 0 && m.percent_complete() <= 1)) return "percent_complete must be in [0, 1]";
  if (!(std::isfinite(m.travel_m()) && m.travel_m() >= 0)) return "travel_m must be finite and >= 0";
  return "";
}

}  // namespace mnemo::dds
