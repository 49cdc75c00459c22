// `mnemo task "instruction"`: gives a running stack (one `mnemo up` started, or services started
// by hand or across hosts) a task and waits for the judge's verdict.
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "dds_tools.h"
#include "stack.h"
#include "world/home.h"
#include "world/tasks.h"

namespace mnemo::tools {
namespace {

struct TaskOptions {
  std::string instruction;
  int domain = 0;
  uint64_t home = 0;
  std::string robot_id = "robot_0";
  std::string participant_profile;
  int timeout_s = 180;
};

int GiveTask(const TaskOptions& o) {
  // The simulated home is the world the judge acts in; its types are what an instruction can name.
  const world::Home home = world::GenerateHome(o.home);
  world::Task task;
  std::string error;
  if (!world::ParseInstruction(home, o.instruction, &task, &error)) {
    std::fprintf(stderr, "mnemo task: %s\n", error.c_str());
    return 2;
  }
  StackOptions so;
  so.attach = true;
  so.domain = o.domain;
  so.robot_id = o.robot_id;
  so.participant_profile = o.participant_profile;
  so.episode_timeout = std::chrono::seconds(o.timeout_s);
  auto stack = Stack::Start(so, &error);
  if (!stack) {
    std::fprintf(stderr, "mnemo task: no stack answers on domain %d (is `mnemo up --domain %d` running?): %s\n",
                 o.domain, o.domain, error.c_str());
    return 1;
  }
  const std::string episode = stack->EpisodeId("home" + std::to_string(o.home) + "_cli");
  std::fprintf(stderr, "mnemo task: %s -> %s in home %llu\n", o.instruction.c_str(), world::FormatPredicate(task.goals[0]).c_str(),
               static_cast<unsigned long long>(o.home));
  const auto r = stack->RunTask(o.home, episode, task, PrintStepLine);
  if (!r.finished) {
    std::fprintf(stderr, "mnemo task: %s\n", r.error.c_str());
    return 1;
  }
  const auto& fb = r.outcome;
  nlohmann::json out = {{"job", "task"}, {"episode", episode}, {"instruction", o.instruction},
                        {"goal", world::FormatPredicate(task.goals[0])}, {"home_seed", o.home},
                        {"success", fb.success()}, {"percent_complete", fb.percent_complete()},
                        {"sim_steps", fb.sim_steps()}, {"planning_cycles", fb.planning_cycles()},
                        {"travel_m", fb.travel_m()}, {"planner_status", r.planner_belief}, {"seconds", r.seconds}};
  std::cout << out.dump(2) << std::endl;
  return 0;  // the judge answered; "success" says how
}

}  // namespace

void AddTaskCommand(CLI::App& app, int* exit_code) {
  auto t = std::make_shared<TaskOptions>();
  auto* task = app.add_subcommand("task", "give a running stack a task and wait for the judge's verdict (JSON)");
  task->add_option("instruction", t->instruction,
                   "\"Find a <object>.\" | \"Move the <object> to the <receptacle>.\" | "
                   "\"Put all the <objects> on|in the <receptacle>.\"")
      ->required();
  task->add_option("--home", t->home, "the simulated home (seed) the task is in")->capture_default_str();
  task->add_option("--domain", t->domain, "the stack's DDS domain")->capture_default_str()->check(CLI::Range(0, 232));
  task->add_option("--robot", t->robot_id, "robot id")->capture_default_str();
  task->add_option("--participant-profile", t->participant_profile, "Fast DDS participant profile");
  AddRos2Flag(*task);
  task->add_option("--timeout", t->timeout_s, "seconds to wait for the verdict")->capture_default_str()->check(
      CLI::Range(1, 3600));
  task->callback([t, exit_code] { *exit_code = GiveTask(*t); });
}

}  // namespace mnemo::tools
