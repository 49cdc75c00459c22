#include "dds/world_msg.h"

namespace mnemo::dds {

msg::Task TaskToMsg(const world::Task& task, const std::string& robot, const std::string& episode) {
  msg::Task t;
  t.robot_id(robot);
  t.episode_id(episode);
  t.task_id(episode);
  t.instruction(task.instruction);
  for (const auto& g : task.goals) {
    msg::GoalPredicate mg;
    mg.predicate(g.predicate);
    mg.subject(g.subject);
    mg.target(g.target);
    mg.all(g.all);
    t.goals().push_back(mg);
  }
  return t;
}

std::vector<world::Predicate> GoalsToWorld(const std::vector<msg::GoalPredicate>& goals) {
  std::vector<world::Predicate> out;
  for (const auto& g : goals) out.push_back({g.predicate(), g.subject(), g.target(), g.all()});
  return out;
}

}  // namespace mnemo::dds
