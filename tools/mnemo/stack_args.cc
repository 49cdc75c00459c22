// What the stack starts each service with: the user's --config and --set, the trainer's episode
// source, and the services of a run in their start order.
#include "stack.h"

#include <algorithm>
#include <cstdio>
#include <fstream>

#include <CLI/CLI.hpp>

namespace mnemo::tools {

using namespace std::chrono_literals;

bool ParseServiceSettings(const std::vector<std::string>& configs, const std::vector<std::string>& sets, StackOptions* so,
                          std::string* error) {
  static const char* kServices[] = {"camera_source", "memory", "planner", "feedback", "trainer", "detector"};
  auto known = [](const std::string& s) { return std::find(std::begin(kServices), std::end(kServices), s) != std::end(kServices); };
  for (const auto& c : configs) {
    const size_t eq = c.find('=');
    if (eq == std::string::npos || !known(c.substr(0, eq))) {
      *error = "--config '" + c + "': takes SERVICE=FILE, SERVICE one of camera_source, memory, planner, feedback, trainer, detector";
      return false;
    }
    if (!std::ifstream(c.substr(eq + 1))) {
      *error = "--config '" + c + "': cannot open " + c.substr(eq + 1);
      return false;
    }
    so->service_configs[c.substr(0, eq)] = c.substr(eq + 1);
  }
  for (const auto& s : sets) {
    const size_t dot = s.find('.'), eq = s.find('=');
    if (dot == std::string::npos || eq == std::string::npos || eq < dot || !known(s.substr(0, dot))) {
      *error = "--set '" + s + "': takes SERVICE.field=value, SERVICE one of camera_source, memory, planner, feedback, trainer, detector";
      return false;
    }
    so->service_overrides.push_back(s);
  }
  return true;
}

void AddServiceSettings(CLI::App* cmd, std::vector<std::string>* configs, std::vector<std::string>* sets) {
  cmd->add_option("--config", *configs,
                  "a service's config file, SERVICE=FILE (protobuf text format; deploy/config/ has examples), repeatable");
  cmd->add_option("--set", *sets,
                  "a service's config field, SERVICE.field=value, e.g. planner.likelihood=llm (after --config), repeatable");
}

std::vector<std::string> Stack::TrainerArgs() const {
  std::vector<std::string> args = {"--set", "round_episodes=" + std::to_string(options_.round_episodes)};
  if (options_.trainer_assigns) {
    // The pool's homes drawn by `sampling`, under this run's episode ids; nothing goes out before
    // the camera_source, the feedback collector and the CLI all listen.
    char temperature[32];
    std::snprintf(temperature, sizeof temperature, "%.17g", options_.temperature);
    for (const std::string& kv : {"episodes.first_seed=" + std::to_string(options_.first_seed),
                                  "episodes.last_seed=" + std::to_string(options_.last_seed),
                                  "episodes.sampling=" + options_.sampling, "episodes.temperature=" + std::string(temperature),
                                  "episodes.max_rollouts=" + std::to_string(options_.max_rollouts),
                                  "episodes.rng_seed=" + std::to_string(options_.rng_seed), "episodes.run_id=" + run_id_,
                                  std::string("episodes.wait_for_readers=3"),
                                  "episodes.episode_timeout_s=" + std::to_string(std::chrono::duration<double>(options_.episode_timeout).count())}) {
      args.insert(args.end(), {"--set", kv});
    }
    // A trainer the supervisor restarts resumes this run (trainer_store.h); the file lives as long
    // as the run, and records stored while it was down are looked up in the collector's database.
    if (!TrainerStatePath().empty()) {
      args.insert(args.end(), {"--set", "state_db=" + TrainerStatePath(), "--set", "feedback_database=" + options_.feedback_db});
    }
  }
  return args;
}

std::string Stack::TrainerStatePath() const {
  if (options_.feedback_db.empty() || options_.attach) return "";
  return options_.feedback_db + ".trainer-" + run_id_;
}

bool Stack::StartServices(std::string* error) {
  if (!options_.discovery_server_listen.empty() && !StartDiscoveryServer(error)) return false;
  if (!options_.launch.empty()) {
    for (const auto& p : options_.launch) {
      if (!StartService(p.service, p.args, error)) return false;
    }
    return true;
  }
  // The feedback collector first, so it hears every episode from its first event.
  if (!options_.feedback_db.empty() && !StartService("feedback", {"--set", "database=" + options_.feedback_db}, error)) {
    return false;
  }
  // The memory first: the camera's very first frame then already has its consumer (back-pressure
  // holds it until the memory has the map), so not even that one is lost.
  if (!StartService("memory", {}, error) ||
      !StartService("camera_source", {"--set", "robot_id=" + options_.robot_id, "--set", "sim.detector=" + options_.detector,
                                         "--set", "sim.person_rate=" + std::to_string(options_.person_rate),
                                         "--set", std::string("publish_compressed=") + (options_.compressed ? "true" : "false")},
                       error)) {
    return false;
  }
  // A trainer that hands out episodes starts last, from Start(), once the CLI listens.
  if (options_.planner && options_.learn && !options_.trainer_assigns && !StartService("trainer", TrainerArgs(), error)) {
    return false;
  }
  if (options_.planner) {
    std::vector<std::string> args = {"--set", "strategy=" + options_.strategy};
    if (options_.learn) {
      args.insert(args.end(), {"--set", "likelihood=learned"});  // from the trainer's policy updates
    } else if (!options_.likelihood_file.empty()) {
      args.insert(args.end(), {"--set", "likelihood=learned", "--set", "likelihood_file=" + options_.likelihood_file});
    }
    if (!StartService("planner", args, error)) return false;
  }
  return true;
}

}  // namespace mnemo::tools
