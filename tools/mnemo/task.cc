// `mnemo up`: the stack on the built-in simulator, kept running until Ctrl-C, for tasks given one
// at a time. `mnemo task "instruction"`: gives a running stack (one `mnemo up` started, or
// services started by hand or across hosts) a task and waits for the judge's verdict.
#include "task.h"

#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "core/shutdown.h"
#include "introspect.h"
#include "launch.h"
#include "stack.h"
#include "world/home.h"
#include "world/tasks.h"

namespace mnemo::tools {
namespace {

struct UpOptions {
  int domain = -1;
  std::string detector = "faulty";
  std::string db = "mnemo-feedback.db";
  std::string strategy = "lsp";
  std::string participant_profile;
  std::string log_level = "warn";
  bool compressed = false, statistics = false;
  std::vector<std::string> service_configs, service_sets;
  LaunchRequest launch;  // --launch: one host's share of a launch description
  bool dry_run = false;
};

int UpLaunch(const UpOptions& o) {
  StackOptions so;
  so.log_level = o.log_level;
  so.statistics = o.statistics;
  LaunchRequest r = o.launch;
  r.domain = o.domain;
  std::string error;
  if (!ParseServiceSettings(o.service_configs, o.service_sets, &so, &error) || !LoadLaunch(r, &so, &error)) {
    std::fprintf(stderr, "mnemo up: %s\n", error.c_str());
    return 2;
  }
  if (o.dry_run) {
    std::cout << DescribeLaunch(r, so).dump(2) << std::endl;
    return 0;
  }
  auto stack = Stack::Start(so, &error);
  if (!stack) {
    std::fprintf(stderr, "mnemo up: %s\n", error.c_str());
    return 1;
  }
  std::printf("mnemo-ready launch host=%s domain=%d\n", r.host.empty() ? "*" : r.host.c_str(), stack->domain());
  std::fflush(stdout);
  std::fprintf(stderr, "mnemo up: %zu processes of %s%s run on domain %d; Ctrl-C stops them.\n", so.launch.size(), r.path.c_str(),
               r.host.empty() ? "" : (" for host " + r.host).c_str(), stack->domain());
  WaitForShutdown();
  return stack->Stop() == 0 ? 0 : 1;
}

int Up(const UpOptions& o) {
  if (!o.launch.path.empty()) return UpLaunch(o);
  StackOptions so;
  so.domain = o.domain;
  so.detector = o.detector;
  so.feedback_db = o.db;
  so.strategy = o.strategy;
  so.participant_profile = o.participant_profile;
  so.log_level = o.log_level;
  so.compressed = o.compressed;
  so.statistics = o.statistics;
  std::string error;
  if (!ParseServiceSettings(o.service_configs, o.service_sets, &so, &error)) {
    std::fprintf(stderr, "mnemo up: %s\n", error.c_str());
    return 2;
  }
  auto stack = Stack::Start(so, &error);
  if (!stack) {
    std::fprintf(stderr, "mnemo up: %s\n", error.c_str());
    return 1;
  }
  std::printf("mnemo-ready stack domain=%d\n", stack->domain());
  std::fflush(stdout);
  std::fprintf(stderr, "mnemo up: the stack runs on domain %d; give it tasks with\n  mnemo task \"Move the ... to the ....\" "
                       "--home SEED --domain %d\nCtrl-C stops it.\n", stack->domain(), stack->domain());
  WaitForShutdown();
  return stack->Stop() == 0 ? 0 : 1;
}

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

void AddTaskCommands(CLI::App& app, int* exit_code) {
  auto u = std::make_shared<UpOptions>();
  auto* up = app.add_subcommand("up", "start the stack on the built-in simulator and keep it running (Ctrl-C stops it)");
  up->add_option("--domain", u->domain, "DDS domain (default: a free one, printed)")->check(CLI::Range(0, 232));
  up->add_option("--detector", u->detector, "simulated detector: gt | faulty | hard")
      ->capture_default_str()
      ->check(CLI::IsMember({"gt", "faulty", "hard"}));
  up->add_option("--db", u->db, "the feedback service's SQLite database; \"\": no feedback service")->capture_default_str();
  up->add_option("--strategy", u->strategy, "planner search: lsp | myopic-optimistic | myopic-learned")
      ->capture_default_str()
      ->check(CLI::IsMember({"lsp", "myopic-optimistic", "myopic-learned"}));
  up->add_option("--participant-profile", u->participant_profile, "every process's Fast DDS participant profile");
  up->add_option("--log-level", u->log_level, "services' log level")->capture_default_str();
  up->add_flag("--compressed", u->compressed, "camera_source also publishes compressed frames");
  up->add_flag("--statistics", u->statistics, "Fast DDS statistics for Fast DDS Monitor");
  AddRos2Flag(*up);
  AddServiceSettings(up, &u->service_configs, &u->service_sets);
  up->add_option("--launch", u->launch.path,
                 "a launch description (deploy/launch/*.pbtxt): start the processes it puts on --host")
      ->check(CLI::ExistingFile);
  up->add_option("--host", u->launch.host, "with --launch: this host's name in the description (default: every process)");
  up->add_option("--discovery-server", u->launch.discovery_server, "with --launch: override its discovery_server, ip:port");
  up->add_option("--initial-peers", u->launch.initial_peers,
                 "with --launch: override its initial_peers, ip[:port],... (unicast discovery, no server)");
  up->add_flag("--dry-run", u->dry_run, "with --launch: print what would start on this host (JSON) and exit");
  up->callback([u, exit_code] { *exit_code = Up(*u); });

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
