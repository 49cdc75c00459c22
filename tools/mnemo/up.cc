// `mnemo up`: the stack on the built-in simulator (or one host's share of a launch description),
// kept running until Ctrl-C, for tasks given one at a time with `mnemo task`.
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "core/shutdown.h"
#include "dds_tools.h"
#include "launch.h"
#include "stack.h"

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

}  // namespace

void AddUpCommand(CLI::App& app, int* exit_code) {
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
}

}  // namespace mnemo::tools
