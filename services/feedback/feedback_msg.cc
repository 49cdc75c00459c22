#include "feedback_msg.h"

#include <map>

#include "core/entity_state.h"
#include "dds/convert.h"
#include "dds/skills.h"

namespace mnemo::feedback {

records::GoalRecord ToRecord(const msg::GoalPredicate& g) {
  records::GoalRecord r;
  r.set_predicate(g.predicate());
  r.set_subject(g.subject());
  r.set_target(g.target());
  r.set_all(g.all());
  return r;
}

msg::GoalPredicate ToMsg(const records::GoalRecord& r) {
  msg::GoalPredicate g;
  g.predicate(r.predicate());
  g.subject(r.subject());
  g.target(r.target());
  g.all(r.all());
  return g;
}

records::StepRecord ToRecord(const msg::Action& a) {
  records::StepRecord s;
  s.set_action_id(a.action_id());
  s.set_program(a.program());
  s.set_policy_version(a.policy_version());
  s.set_planned_distance_m(a.planned_distance_m());
  for (const auto& c : a.calls()) {
    auto* rc = s.add_calls();
    const char* name = dds::SkillName(c.skill());
    rc->set_skill(name ? name : "");
    for (const auto& arg : c.args()) rc->add_args(arg);
    rc->set_has_target_position(c.has_target_position());
    if (c.has_target_position()) {
      rc->set_target_x(c.target_position().x());
      rc->set_target_y(c.target_position().y());
      rc->set_target_z(c.target_position().z());
    }
  }
  for (const auto& g : a.target_state()) *s.add_target_state() = ToRecord(g);
  return s;
}

msg::EpisodeRecord ToMsg(const records::EpisodeRecord& r) {
  msg::EpisodeRecord m;
  m.episode_id(r.episode_id());
  m.robot_id(r.robot_id());
  m.policy_version(r.policy_version());
  m.task().robot_id(r.robot_id());
  m.task().episode_id(r.episode_id());
  m.task().task_id(r.task_id());
  m.task().instruction(r.instruction());
  for (const auto& g : r.goals()) m.task().goals().push_back(ToMsg(g));
  for (const auto& s : r.steps()) {
    msg::StepNode n;
    n.node_id(s.node_id());
    n.parent_node_id(s.parent_node_id());
    auto& a = n.action();
    a.robot_id(r.robot_id());
    a.episode_id(r.episode_id());
    a.task_id(r.task_id());
    a.action_id(s.action_id());
    a.step_index(s.node_id());
    a.program(s.program());
    a.policy_version(s.policy_version());
    for (const auto& c : s.calls()) {
      msg::SkillCall sc;
      msg::Skill skill;
      if (dds::ParseSkill(c.skill(), &skill)) sc.skill(skill);
      for (const auto& arg : c.args()) sc.args().push_back(arg);
      sc.has_target_position(c.has_target_position());
      sc.target_position(dds::ToMsg(Eigen::Vector3d(c.target_x(), c.target_y(), c.target_z())));
      a.calls().push_back(sc);
    }
    for (const auto& g : s.target_state()) a.target_state().push_back(ToMsg(g));
    auto& res = n.result();
    res.robot_id(r.robot_id());
    res.episode_id(r.episode_id());
    res.action_id(s.action_id());
    res.success(s.executed());
    res.calls_executed(s.calls_executed());
    res.failure_reason(s.failure_reason());
    res.sim_steps(s.sim_steps());
    res.travel_m(s.travel_m());
    n.step_value(s.step_value());
    n.task_value(s.task_value());
    m.nodes().push_back(n);
  }
  auto& o = m.outcome();
  o.robot_id(r.robot_id());
  o.episode_id(r.episode_id());
  o.task_id(r.task_id());
  o.success(r.outcome().success());
  o.percent_complete(r.outcome().percent_complete());
  o.sim_steps(r.outcome().sim_steps());
  o.planning_cycles(r.outcome().planning_cycles());
  o.rearrangements(r.outcome().rearrangements());
  o.extraneous_actions(r.outcome().extraneous_actions());
  o.travel_m(r.outcome().travel_m());
  std::string bytes;
  r.SerializeToString(&bytes);
  m.record(std::vector<uint8_t>(bytes.begin(), bytes.end()));
  return m;
}

records::OutcomeRecord ToRecord(const msg::TaskFeedback& f) {
  records::OutcomeRecord o;
  o.set_success(f.success());
  o.set_percent_complete(f.percent_complete());
  o.set_sim_steps(f.sim_steps());
  o.set_planning_cycles(f.planning_cycles());
  o.set_rearrangements(f.rearrangements());
  o.set_extraneous_actions(f.extraneous_actions());
  o.set_travel_m(f.travel_m());
  return o;
}

std::vector<records::FurnitureRecord> FurnitureOf(const msg::StaticMap& m) {
  std::map<std::string, std::string> room_type;
  for (const auto& r : m.rooms()) room_type[r.id()] = dds::RoomTypeName(r.type());
  std::vector<records::FurnitureRecord> furniture;
  for (const auto& f : m.furniture()) {
    records::FurnitureRecord fr;
    fr.set_id(f.id());
    fr.set_type(f.type());
    fr.set_room_id(f.room_id());
    fr.set_room_type(room_type.count(f.room_id()) ? room_type[f.room_id()] : "room");
    furniture.push_back(fr);
  }
  return furniture;
}

std::vector<records::Sighting> SightingsOf(const msg::MemoryState& m) {
  std::vector<records::Sighting> seen;
  for (const auto& e : m.entities()) {
    if (e.is_static()) continue;
    auto sighting = [&] {
      records::Sighting x;
      x.set_category(e.category());
      x.set_name(e.name());
      x.set_state(e.state());
      x.set_observations(e.observations());
      x.set_confidence(e.confidence());
      return x;
    };
    if (e.relations().empty() && ParseEntityState(e.state()) == EntityState::kHeld) seen.push_back(sighting());
    for (const auto& rel : e.relations()) {
      records::Sighting x = sighting();
      x.set_relation(rel.predicate());
      x.set_target(rel.target());
      seen.push_back(x);
    }
  }
  return seen;
}

}  // namespace mnemo::feedback
