// `mnemo bench scale`: rollout throughput against the number of simulated robots. For each worker
// count W it starts the real processes the way a rollout deployment does: W camera_source
// instances (robots robot_0 .. robot_{W-1}), one multi-tenant memory and planner serving them
// all, one feedback collector and one trainer. W drivers (one per robot, each the `mnemo task`
// path) then run episodes at the same time. It reports episodes per minute, each service's CPU
// and memory, and where the CPU went. One worker is the baseline of the same run.
#include "bench_scale.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "bench_util.h"
#include "core/domain_lease.h"
#include "core/shutdown.h"
#include "stack.h"

namespace mnemo::tools {
namespace {

struct Options {
  std::vector<int> workers = {1, 2, 4};
  /// At every worker count, the same homes (first_seed on), shared out among the W robots: the
  /// W rows are paired by home. Per worker, as before, W = 1 ran other homes than W = 2, and with
  /// 4 the figures moved by 10% with the homes drawn (0.94 CPU-s per episode on 400-403, 0.84 on
  /// 400-423).
  int episodes = 24;
  uint64_t first_seed = 400;  // seeds no test uses
  std::string detector = "faulty";
  /// shared: one multi-tenant memory and planner serve every robot (what `mnemo run` scales to);
  /// per-worker: each robot has its own memory and planner, restricted to it with `robots`
  /// (deploy/k8s/rollout-worker.yaml's pods).
  std::string deployment = "shared";
  /// copied: camera_source serialises raw frames on mnemo/camera/frames (the default, what
  /// `mnemo run` does); lent: it lends each to the memory (mnemo/camera/frames_lent, publish_lent).
  std::string frames = "copied";
  bool verbose = false;
};

// One worker count: the stack, W drivers, the figures. False with `error` when the stack or a
// driver could not start.
// The stack a batch of `workers` rollout workers runs: the trainer handing the episodes out, one
// feedback collector into `db`, memory and planner shared or one each, a camera_source per robot.
StackOptions ScaleStack(const Options& o, int workers, const std::string& db) {
  StackOptions so;
  so.echo_services = o.verbose;
  so.log_level = "warn";
  so.launch.push_back({"feedback", {"--set", "database=" + db}});
  // The trainer hands the episodes out, as in a rollout deployment: homes first_seed.. in order,
  // each to the next idle robot, workers x episodes in all, and nothing before every robot, the
  // feedback collector and every driver listen.
  const int total = o.episodes;
  uint64_t last_seed = o.first_seed;  // the pool: the first `total` homes from first_seed with a task
  world::Task task;
  for (int n = 0; n < total; ++last_seed) n += TaskForHome(last_seed, &task);
  --last_seed;
  so.launch.push_back({"trainer", {"--set", "episodes.first_seed=" + std::to_string(o.first_seed),
                                   "--set", "episodes.last_seed=" + std::to_string(last_seed),
                                   "--set", "episodes.sampling=sequential",
                                   "--set", "episodes.max_rollouts=" + std::to_string(total),
                                   "--set", "episodes.wait_for_readers=" + std::to_string(2 * workers + 1)}});
  if (o.deployment == "shared") {
    so.launch.push_back({"memory", {}});
    so.launch.push_back({"planner", {}});
  }
  for (int k = 0; k < workers; ++k) {
    const std::string robot = "robot_" + std::to_string(k);
    if (o.deployment == "per-worker") {
      so.launch.push_back({"memory", {"--set", "robots=" + robot, "--set", "service.instance=" + robot}});
      so.launch.push_back({"planner", {"--set", "robots=" + robot, "--set", "service.instance=" + robot}});
    }
    so.launch.push_back({"camera_source", {"--set", "robot_id=" + robot, "--set", "sim.detector=" + o.detector,
                                           "--set", "service.instance=" + robot, "--set",
                                           std::string("publish_lent=") + (o.frames == "lent" ? "true" : "false")}});
  }
  return so;
}

// The batch as the drivers' threads see it (under m).
struct Batch {
  struct Done {
    std::string episode, retry_of;
    double seconds;
    bool success;
  };
  int total = 0;
  std::mutex m;
  std::vector<Done> done_episodes;  // rollouts as the trainer counts them
  int unfinished = 0;
  size_t max_action_writers = 0;
  // From the first episode's start (a verdict's arrival less the episode's seconds) to the last
  // verdict's arrival.
  std::optional<std::chrono::steady_clock::time_point> first_start, last_done;
};

// Robot k's driver: follows each episode the trainer hands it until the batch is done.
void FollowWorker(Stack& driver, int k, Batch* b) {
  using namespace std::chrono_literals;
  auto idle_since = std::chrono::steady_clock::now();
  while (!ShutdownRequested()) {
    {
      std::lock_guard<std::mutex> lock(b->m);
      if (static_cast<int>(b->done_episodes.size()) + b->unfinished >= b->total) return;
    }
    // Polled each second: which robot gets the batch's last episodes is the trainer's choice.
    auto r = driver.FollowNext(1s);
    if (!r) {
      if (std::chrono::steady_clock::now() - idle_since < 60s) continue;
      std::lock_guard<std::mutex> lock(b->m);
      std::fprintf(stderr, "bench scale: the trainer handed robot_%d nothing for 60 s\n", k);
      ++b->unfinished;
      return;
    }
    idle_since = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(b->m);
    // Counted as the trainer counts (it hands a given-up or incomplete episode out again).
    for (auto it = b->done_episodes.begin(); it != b->done_episodes.end(); ++it) {
      if (RetryReplaces(*r, it->episode, it->retry_of)) {
        b->done_episodes.erase(it);
        break;
      }
    }
    if (std::string why_not; !CountsAsRollout(*r, &why_not)) {
      std::fprintf(stderr, "bench scale: %s does not count: %s\n", r->episode_id.c_str(), why_not.c_str());
      continue;
    }
    if (!r->finished) {
      std::fprintf(stderr, "bench scale: %s did not finish: %s\n", r->episode_id.c_str(), r->error.c_str());
      ++b->unfinished;
      continue;
    }
    b->last_done = std::chrono::steady_clock::now();
    const auto started = *b->last_done - std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                          std::chrono::duration<double>(r->seconds));
    if (!b->first_start || started < *b->first_start) b->first_start = started;
    b->done_episodes.push_back({r->episode_id, r->retry_of, r->seconds, r->outcome.success()});
    b->max_action_writers = std::max(b->max_action_writers, r->action_writers);
  }
}

// CPU and memory per service over the batch (several camera_sources summed under one name),
// the drivers' own beside them; `total_cpu` is set to all of it.
nlohmann::json ServiceUsageOf(const std::vector<Stack::Usage>& before, const std::vector<Stack::Usage>& after, double driver_cpu,
                              double wall_s, size_t done, double* total_cpu_out) {
  std::map<std::string, double> cpu_before;
  for (const auto& u : before) cpu_before[u.service + "#" + std::to_string(u.pid)] = u.cpu_s;
  struct PerService {
    double cpu_s = 0, rss_mb = 0, peak_rss_mb = 0;
    int processes = 0;
  };
  std::map<std::string, PerService> per;
  double total_cpu = driver_cpu;
  for (const auto& u : after) {
    const auto it = cpu_before.find(u.service + "#" + std::to_string(u.pid));
    auto& p = per[u.service];
    const double used = u.cpu_s - (it == cpu_before.end() ? 0.0 : it->second);  // a restarted one: all its own
    p.cpu_s += used;
    p.rss_mb += u.rss_mb;
    p.peak_rss_mb = std::max(p.peak_rss_mb, u.peak_rss_mb);
    ++p.processes;
    total_cpu += used;
  }
  nlohmann::json services = nlohmann::json::object();
  for (const auto& [name, p] : per) {
    services[name] = {{"processes", p.processes},
                      {"cpu_s", p.cpu_s},
                      {"cpu_s_per_episode", done ? p.cpu_s / done : 0.0},
                      {"cpu_share", total_cpu > 0 ? p.cpu_s / total_cpu : 0.0},
                      {"cores_busy", wall_s > 0 ? p.cpu_s / wall_s : 0.0},
                      {"rss_mb", p.rss_mb},
                      {"peak_rss_mb_per_process", p.peak_rss_mb}};
  }
  services["drivers"] = {{"processes", 1}, {"cpu_s", driver_cpu}, {"cpu_s_per_episode", done ? driver_cpu / done : 0.0},
                         {"cpu_share", total_cpu > 0 ? driver_cpu / total_cpu : 0.0},
                         {"cores_busy", wall_s > 0 ? driver_cpu / wall_s : 0.0}};
  *total_cpu_out = total_cpu;
  return services;
}

bool RunCount(const Options& o, int workers, const std::string& db, nlohmann::json* out, std::string* error) {
  const StackOptions so = ScaleStack(o, workers, db);
  const int total = o.episodes;
  auto stack = Stack::Start(so, error);
  if (!stack) return false;
  // The trainer hands the first episodes out as soon as the last driver listens, so the CPU
  // baseline is taken before any driver starts (the services are idle then: health at 1 Hz) and
  // the batch's clock starts with its first episode.
  const auto before = stack->ServiceUsage();
  const double self_before = SelfCpuSeconds();
  std::vector<std::unique_ptr<Stack>> drivers;
  for (int k = 0; k < workers; ++k) {
    StackOptions d;
    d.attach = true;
    d.domain = stack->domain();
    d.robot_id = "robot_" + std::to_string(k);
    d.feedback_db = db;  // attached: only says that a feedback collector is there to wait for
    d.trainer_assigns = true;  // follows the episodes the trainer hands this robot
    d.other_record_readers = 1 + k;  // the trainer and the drivers before this one
    d.echo_services = false;
    auto driver = Stack::Start(d, error);
    if (!driver) {
      *error = "driver of robot_" + std::to_string(k) + ": " + *error;
      return false;
    }
    drivers.push_back(std::move(driver));
  }
  Batch batch;
  batch.total = total;
  std::vector<std::thread> threads;
  for (int k = 0; k < workers; ++k) threads.emplace_back([&, k] { FollowWorker(*drivers[k], k, &batch); });
  for (auto& t : threads) t.join();
  const double wall_s =
      batch.first_start ? std::chrono::duration<double>(*batch.last_done - *batch.first_start).count() : 0.0;
  const double driver_cpu = SelfCpuSeconds() - self_before;
  const auto after = stack->ServiceUsage();
  // The launching stack has no participant; a driver hears every process's health.
  const nlohmann::json pipeline = PipelineFigures(*drivers.front());
  drivers.clear();
  const int stop_rc = stack->Stop();

  std::vector<double> seconds, success;
  for (const auto& d : batch.done_episodes) {
    seconds.push_back(d.seconds);
    success.push_back(d.success ? 1 : 0);
  }
  const size_t done = seconds.size();
  double total_cpu = 0;
  const nlohmann::json services = ServiceUsageOf(before, after, driver_cpu, wall_s, done, &total_cpu);
  const double cores = static_cast<double>(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN)));
  *out = {{"workers", workers},
          {"episodes", done},
          {"unfinished", batch.unfinished},
          // 1: every robot was commanded by one planner only (per-worker planners keep to theirs).
          {"max_planners_per_robot", batch.max_action_writers},
          {"wall_s", wall_s},
          {"episodes_per_minute", wall_s > 0 ? 60.0 * done / wall_s : 0.0},
          // Per core of this machine, busy or not; and per core-minute the stack actually used.
          {"episodes_per_minute_per_core", wall_s > 0 ? 60.0 * done / wall_s / cores : 0.0},
          {"episodes_per_cpu_minute", total_cpu > 0 ? 60.0 * done / total_cpu : 0.0},
          {"episode_seconds", MeanWithCi(seconds)},
          {"success_rate", MeanWithCi(success)},
          {"cpu_s_total", total_cpu},
          {"machine_cpu_utilisation", wall_s > 0 ? total_cpu / (wall_s * cores) : 0.0},
          {"services", services},
          {"pipeline", pipeline},
          {"clean_stop", stop_rc == 0}};
  return true;
}

int Main(const Options& o) {
  if (o.workers.empty() || o.episodes < 1) {
    std::fprintf(stderr, "bench scale: need --workers (>= 1 each) and --episodes >= 1\n");
    return 2;
  }
  for (int w : o.workers) {
    if (w < 1 || w > 64) {
      std::fprintf(stderr, "bench scale: a worker count must be in [1, 64], got %d\n", w);
      return 2;
    }
  }
  const auto scratch = ScratchDir::Make("scale");
  if (!scratch) return 1;
  nlohmann::json rows = nlohmann::json::array();
  double baseline_rate = 0;
  for (int w : o.workers) {
    std::fprintf(stderr, "bench scale: %d worker(s), %d episodes among them ...\n", w, o.episodes);
    nlohmann::json row;
    std::string error;
    const std::string db = scratch->path() + "/feedback_w" + std::to_string(w) + ".db";
    if (!RunCount(o, w, db, &row, &error)) {
      std::fprintf(stderr, "bench scale: %d workers: %s\n", w, error.c_str());
      return 1;
    }
    if (w == o.workers.front()) baseline_rate = row["episodes_per_minute"].get<double>() / w;
    row["speedup_vs_first"] = baseline_rate > 0 ? row["episodes_per_minute"].get<double>() / (baseline_rate * o.workers.front()) : 0.0;
    row["ideal_speedup"] = static_cast<double>(w) / o.workers.front();
    rows.push_back(row);
    if (ShutdownRequested()) break;
  }
  // Issue #35's targets: at most 0.75 CPU-s per episode with one robot, 120 episodes a minute
  // from two on this machine's 2 cores, no frame lost at any W. The other figures are in the rows.
  BenchResults results;
  int64_t frames_lost = 0;
  for (const auto& r : rows) {
    const int w = r["workers"].get<int>();
    const double n = r["episodes"].get<double>();
    if (w == 1 && n > 0) results.AtMost("CPU-s per episode, W = 1", r["cpu_s_total"].get<double>() / n, 0.75);
    if (w == 2) results.AtLeast("episodes per minute, W = 2", r["episodes_per_minute"].get<double>(), 120.0);
    frames_lost += r["pipeline"]["frames_lost"].get<int64_t>();
  }
  results.AtMost("frames lost, every W", static_cast<double>(frames_lost), 0);
  const nlohmann::json out = {
      {"benchmark", "scale"},
      {"config", {{"episodes_per_worker_count", o.episodes}, {"detector", o.detector}, {"first_seed", o.first_seed},
                  {"cores", sysconf(_SC_NPROCESSORS_ONLN)},
                  {"deployment", o.deployment},
                  {"frames", o.frames},
                  {"processes", o.deployment == "shared"
                                    ? "W camera_source (one per robot) + one multi-tenant memory and planner + feedback + trainer"
                                    : "W x (camera_source + memory + planner serving only that robot) + feedback + trainer"},
                  {"episodes_handed_out_by", "the trainer (homes from first_seed in order, to the next idle robot)"},
                  {"drivers", "W, in this process, one per robot, each following the episodes the trainer hands it"}}},
      {"baseline", "the first worker count (1): speedup_vs_first against ideal_speedup"},
      {"by_workers", rows}};
  PrintBenchJson(out, results);
  return 0;
}

}  // namespace

void AddScaleBench(CLI::App& bench, int* exit_code) {
  auto o = std::make_shared<Options>();
  auto* cmd = bench.add_subcommand("scale", "rollout throughput for 1, 2, 4 simulated robots through the real services");
  cmd->add_option("--workers", o->workers, "worker (robot) counts to measure")->capture_default_str();
  cmd->add_option("--episodes", o->episodes, "episodes at each worker count: the same homes, shared out among the workers")->capture_default_str()->check(CLI::Range(1, 1000));
  cmd->add_option("--first-seed", o->first_seed, "first home seed (the trainer hands out homes from it, in order)")->capture_default_str();
  cmd->add_option("--detector", o->detector, "gt | faulty | hard")->capture_default_str()->check(CLI::IsMember({"gt", "faulty", "hard"}));
  cmd->add_option("--deployment", o->deployment,
                  "shared (one multi-tenant memory and planner) | per-worker (a memory and planner per robot)")
      ->capture_default_str()
      ->check(CLI::IsMember({"shared", "per-worker"}));
  cmd->add_option("--frames", o->frames, "copied (serialised, the default) | lent (camera_source lends raw frames to the memory: publish_lent)")
      ->capture_default_str()
      ->check(CLI::IsMember({"lent", "copied"}));
  cmd->add_flag("--verbose", o->verbose, "echo the services' log lines");
  cmd->callback([o, exit_code] { *exit_code = Main(*o); });
}

}  // namespace mnemo::tools
