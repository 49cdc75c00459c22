#include "planner_msg.h"

#include <map>

#include "dds/convert.h"
#include "dds/skills.h"
#include "geometry/grid.h"
#include "planning/program.h"

namespace mnemo::planner {
namespace {

std::map<std::string, std::string> RoomTypes(const msg::StaticMap& m) {
  std::map<std::string, std::string> room_type;
  for (const auto& r : m.rooms()) room_type[r.id()] = dds::RoomTypeName(r.type());
  return room_type;
}

}  // namespace

bool CheckStaticMap(const msg::StaticMap& m, std::string* why) {
  const auto& g = m.grid();
  if (g.cells().size() != size_t(g.width()) * g.height() || !(g.resolution_m() > 0)) {
    *why = "grid size does not match its cells";
    return false;
  }
  return true;
}

std::unique_ptr<planning::ReceptacleMap> ReceptacleMapOf(const msg::StaticMap& m, const Eigen::Vector2d& robot_xy) {
  const auto& g = m.grid();
  geometry::OccupancyGrid grid(Eigen::Vector2d(g.origin().x(), g.origin().y()), g.resolution_m(), g.width(), g.height());
  for (uint32_t i = 0; i < g.height(); ++i) {
    for (uint32_t j = 0; j < g.width(); ++j) grid.Set(i, j, g.cells()[i * g.width() + j] != 0);
  }
  auto room_type = RoomTypes(m);
  std::vector<planning::ReceptacleInfo> rec;
  for (const auto& f : m.furniture()) {
    const Eigen::Vector3d c = dds::FromMsg(f.center()), s = dds::FromMsg(f.size());
    rec.push_back({f.id(), f.type(), room_type[f.room_id()], Eigen::AlignedBox3d(c - s / 2, c + s / 2), f.openable()});
  }
  return std::make_unique<planning::ReceptacleMap>(grid, rec, robot_xy);
}

std::vector<planning::PromptFurniture> PromptHouseOf(const msg::StaticMap& m) {
  auto room_type = RoomTypes(m);
  std::vector<planning::PromptFurniture> house;
  for (const auto& f : m.furniture()) house.push_back({f.id(), f.room_id(), room_type[f.room_id()]});
  return house;
}

bool GoalsOf(const msg::Task& task, std::vector<Goal>* goals, std::string* why) {
  goals->clear();
  for (const auto& g : task.goals()) {
    if (g.predicate() != "on" && g.predicate() != "within" && g.predicate() != "found") {
      *why = "goal predicate '" + g.predicate() + "' is not supported (on, within, found)";
      return false;
    }
    goals->push_back({g.predicate(), g.subject(), g.target(), g.all()});
  }
  if (goals->empty()) {
    *why = "no goals";
    return false;
  }
  return true;
}

MemoryView MemoryViewOf(const msg::MemoryState& state) {
  MemoryView view;
  for (const auto& e : state.entities()) {
    // The memory writes only the enum's names; any other word says nothing of the entity.
    const EntityState s = ParseEntityState(e.state()).value_or(EntityState::kNone);
    if (e.is_static()) {
      if (s == EntityState::kOpen || s == EntityState::kClosed) view.open[e.name()] = s == EntityState::kOpen;
      continue;
    }
    KnownObject o{e.name(), e.category(), dds::FromMsg(e.centroid()), s, "", "", static_cast<int>(e.observations()),
                  e.confidence()};
    if (!e.relations().empty()) {
      o.relation = e.relations()[0].predicate();
      o.target = e.relations()[0].target();
    }
    view.objects.push_back(o);
  }
  return view;
}

msg::Action ActionOf(const Step& step, const msg::Task& task, const std::string& robot, const std::string& episode,
                     int step_index, uint32_t policy_version) {
  msg::Action a;
  a.robot_id(robot);
  a.episode_id(episode);
  a.task_id(task.task_id());
  a.action_id(task.task_id() + "/" + std::to_string(step_index));
  a.step_index(step_index);
  a.program(planning::FormatCalls(step.calls));
  a.policy_version(policy_version);
  a.planned_distance_m(step.planned_distance_m);
  for (const auto& c : step.calls) {
    msg::SkillCall sc;
    if (!dds::ParseSkill(c.name, &sc.skill())) continue;
    sc.args(c.args);
    if (c.target_position) {
      sc.has_target_position(true);
      sc.target_position(dds::ToMsg(*c.target_position));
    }
    a.calls().push_back(sc);
  }
  for (const auto& p : step.target) {
    msg::GoalPredicate g;
    g.predicate(p.name);
    g.subject(p.args.empty() ? "" : p.args[0]);
    g.target(p.args.size() > 1 ? p.args[1] : "");
    if (p.name == "at") {  // at(receptacle): unary on the target
      g.target(g.subject());
      g.subject("");
    }
    a.target_state().push_back(g);
  }
  return a;
}

}  // namespace mnemo::planner
