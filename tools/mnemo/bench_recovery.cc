// mnemo bench recovery: how long the frame path stops when a service is SIGKILLed mid-batch,
// with the default lease, through the real processes: `mnemo run` over 4 homes, a SIGKILL at the
// third home's hand-out, against a run with no kill. Issue #34: a memory restart stalls frames for
// at most 3 s, and after a restart the memory consumes its next frame within 5 s.
//  - The memory: the longest the run waited for the memory's next update in any episode
//    (`longest_memory_update_wait_s` in its JSON: the CLI's own reader, the user's path).
//  - camera_source: its SIGKILL ends its episode (the world restarts with it), and the trainer
//    hands the home out again. The figure is from the kill to the first memory update of an
//    episode that began after it (`first_memory_update_unix_s` in the run's JSON, against the
//    bench's clock at the kill: one host, one system clock).
#include "bench_recovery.h"

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_util.h"
#include "core/domain_lease.h"
#include "core/paths.h"
#include "core/shutdown.h"
#include "core/subprocess.h"

namespace mnemo::tools {
namespace {

struct Options {
  uint64_t first_seed = 0;
  int repeats = 3;      // batches per arm
  int timeout_s = 300;  // one batch, start to JSON
};

struct Arm {
  bool completed = false;
  std::string error;
  double longest_wait_s = 0;  // for the memory's next update, over every episode
  std::vector<double> per_episode;
  // From the kill to the first memory update of an episode that began after it, s (-1: none came).
  double kill_to_next_episode_update_s = -1;
};

double UnixNow() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

constexpr int kHomes = 4;
constexpr int kKillAtHome = 2;  // at its hand-out: two homes in, two to go

Arm RunArm(const Options& o, const std::string& service, const std::string& scratch) {
  Arm arm;
  std::string error;
  auto lease = DomainLease::Acquire(&error);
  if (!lease) {
    arm.error = error;
    return arm;
  }
  const int domain = lease->domain_id();
  std::error_code ec;
  std::filesystem::create_directories(scratch, ec);
  const std::string db = scratch + "/" + (service.empty() ? "none" : service) + ".db";
  const std::string seeds = std::to_string(o.first_seed) + "-" + std::to_string(o.first_seed + kHomes - 1);
  Subprocess::Options so;
  so.argv = {paths::ExecutablePath(), "run", "--domain", std::to_string(domain), "--seeds", seeds, "--gt-detector",
             "--db", db, "--report", "", "--log-level", "info"};
  auto run = Subprocess::Start(so, &error);
  if (!run) {
    arm.error = error;
    return arm;
  }
  const auto timeout = std::chrono::seconds(o.timeout_s);
  const std::string handout = "/home" + std::to_string(o.first_seed + kKillAtHome) + "_task to robot_0";
  double killed_at = 0;
  if (!run->WaitForLine(handout, timeout)) {
    arm.error = "no hand-out of home " + std::to_string(o.first_seed + kKillAtHome) + " within " + std::to_string(o.timeout_s) + " s";
    return arm;
  }
  if (!service.empty()) {
    const pid_t victim = ChildNamed(run->pid(), service);
    if (victim <= 0) {
      arm.error = "no " + service + " process under mnemo run";
      return arm;
    }
    killed_at = UnixNow();
    kill(victim, SIGKILL);
  }
  const auto rc = run->Wait(timeout);
  if (!rc || *rc != 0) {
    arm.error = rc ? "mnemo run exited " + std::to_string(*rc) : "mnemo run did not end within " + std::to_string(o.timeout_s) + " s";
    return arm;
  }
  // Every home once, in order, as the run's JSON lists them (the lines from "{" to "}", after
  // the progress lines).
  std::string text;
  bool in = false;
  for (const auto& l : run->Lines()) {
    if (l == "{") in = true;
    if (in) text += l + "\n";
    if (l == "}") in = false;
  }
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  arm.completed = j.is_object() && j["episodes"].is_array() && j["episodes"].size() == static_cast<size_t>(kHomes);
  for (int i = 0; arm.completed && i < kHomes; ++i) {
    arm.completed = j["episodes"][i]["home_seed"] == static_cast<int>(o.first_seed) + i;
  }
  if (!arm.completed) arm.error = "the run's JSON does not list homes " + seeds + " once each";
  for (int i = 0; arm.completed && i < kHomes; ++i) {
    const double w = j["episodes"][i].value("longest_memory_update_wait_s", 0.0);
    arm.per_episode.push_back(w);
    arm.longest_wait_s = std::max(arm.longest_wait_s, w);
    const double first = j["episodes"][i].value("first_memory_update_unix_s", 0.0);
    if (killed_at > 0 && first > killed_at &&
        (arm.kill_to_next_episode_update_s < 0 || first - killed_at < arm.kill_to_next_episode_update_s)) {
      arm.kill_to_next_episode_update_s = first - killed_at;
    }
  }
  return arm;
}

int Main(const Options& o) {
  const auto scratch = ScratchDir::Make("recovery");
  if (!scratch) return 1;
  nlohmann::json rows = nlohmann::json::array();
  BenchResults results;
  int incomplete = 0;
  // The worst batch of each arm; one that never completed counts as the whole wait.
  double worst_none = 0, worst_memory = 0, worst_camera = 0;
  for (int k = 0; k < o.repeats; ++k) {
    for (const std::string service : {"", "memory", "camera_source"}) {
      std::fprintf(stderr, "bench recovery: %s, batch %d of %d\n", service.empty() ? "no kill (baseline)" : ("SIGKILL of " + service).c_str(),
                   k + 1, o.repeats);
      const Arm a = RunArm(o, service, scratch->path() + "/" + std::to_string(k));
      if (!a.error.empty()) std::fprintf(stderr, "bench recovery: %s\n", a.error.c_str());
      incomplete += a.completed ? 0 : 1;
      if (service == "camera_source") {
        const bool came = a.completed && a.kill_to_next_episode_update_s >= 0;
        worst_camera = std::max(worst_camera, came ? a.kill_to_next_episode_update_s : o.timeout_s);
      } else {
        double& worst = service.empty() ? worst_none : worst_memory;
        worst = std::max(worst, a.completed ? a.longest_wait_s : o.timeout_s);
      }
      rows.push_back({{"killed", service.empty() ? nlohmann::json(nullptr) : nlohmann::json(service)},
                      {"batch", k},
                      {"completed", a.completed},
                      {"error", a.error},
                      {"longest_memory_update_wait_s", a.longest_wait_s},
                      {"kill_to_next_episode_update_s",
                       a.kill_to_next_episode_update_s < 0 ? nlohmann::json(nullptr) : nlohmann::json(a.kill_to_next_episode_update_s)},
                      {"per_episode", a.per_episode}});
      if (ShutdownRequested()) break;
    }
    if (ShutdownRequested()) break;
  }
  results.Reported("no kill: longest wait for the memory's next update, worst batch", worst_none, {}, " s");
  results.AtMost("memory SIGKILL: longest wait for its next update, worst batch", worst_memory, 3.0, {}, " s");
  results.AtMost("camera_source SIGKILL: kill to the memory's first update of the retried home, worst batch", worst_camera, 5.0,
                 {}, " s");
  results.AtMost("batches not completed with every home once", incomplete, 0);
  const nlohmann::json out = {
      {"benchmark", "recovery"},
      {"config", {{"homes", kHomes}, {"first_seed", o.first_seed}, {"batches_per_arm", o.repeats},
                  {"killed_at", "the hand-out of the third home"}, {"detector", "gt"}, {"lease", "the default (20 s)"},
                  {"measured_by", "mnemo run's own reader: longest_memory_update_wait_s and first_memory_update_unix_s "
                                  "in its JSON (the latter against the bench's clock at the kill)"}}},
      {"baseline", "the same batch with no kill"},
      {"arms", rows}};
  PrintBenchJson(out, results);
  return 0;
}

}  // namespace

void AddRecoveryBench(CLI::App& bench, int* exit_code) {
  auto o = std::make_shared<Options>();
  auto* cmd = bench.add_subcommand("recovery", "frame-path stall when the memory or camera_source is SIGKILLed mid-batch (default lease)");
  cmd->add_option("--first-seed", o->first_seed, "first of the 4 homes")->capture_default_str();
  cmd->add_option("--repeats", o->repeats, "batches per arm (no kill, memory killed, camera_source killed)")->capture_default_str()->check(CLI::Range(1, 100));
  cmd->add_option("--timeout", o->timeout_s, "seconds a batch may take")->capture_default_str()->check(CLI::Range(30, 3600));
  cmd->callback([o, exit_code] { *exit_code = Main(*o); });
}

}  // namespace mnemo::tools
