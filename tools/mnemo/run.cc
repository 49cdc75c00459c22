#include "run.h"

#include <cstdio>
#include <numeric>
#include <set>
#include <iostream>

#include <nlohmann/json.hpp>

#include "bench_util.h"
#include "core/shutdown.h"
#include "dds_tools.h"
#include "memory_msg.h"
#include "replay.h"
#include "report.h"
#include "stack.h"
#include "world/home.h"
#include "world/tasks.h"

namespace mnemo::tools {
namespace {

using namespace std::chrono_literals;

struct Options {
  std::string seeds = "0-2";
  int domain = -1;  // -1: lease a free one
  std::string robot_id = "robot_0";
  std::string detector = "faulty";
  bool gt_detector = false;  // --gt-detector: shorthand for --detector gt
  double person_rate = 0.0;
  std::string log_level = "warn";
  std::string mode = "tasks";  // tasks (planner) | explore (a tour, no planner) | replay (a recording)
  std::string sequence;        // replay: the TUM folder
  bool realtime = false;       // replay: at the recording's pace instead of waiting for the memory
  std::string strategy = "lsp";
  double episode_timeout_s = 180;  // an episode without its verdict this long fails the batch
  std::string db = "mnemo-feedback.db";  // the feedback service's SQLite file; "" runs none
  bool learn = false;                    // --learn: the trainer, and the planner on its models
  int round_episodes = 1;
  bool compressed = false;
  std::string participant_profile;
  bool statistics = false;
  std::string report = "mnemo-report";  // the report folder; "" writes none
  /// The trainer hands out the episodes (it learns when they end from the feedback records).
  bool trainer_assigns() const { return mode == "tasks" && !db.empty(); }
  std::vector<std::string> service_configs, service_sets;  // --config SERVICE=FILE, --set SERVICE.field=value
};

std::string Hex(uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}


/// Writes the run's report when one was asked for; false (after saying why) when it could not be.
bool MaybeWriteReport(const Options& o, const nlohmann::json& out, const std::vector<ReportEpisode>& report) {
  if (o.report.empty()) return true;
  std::string error;
  if (!WriteReport(o.report, out, report, &error)) {
    std::fprintf(stderr, "mnemo run: report: %s\n", error.c_str());
    return false;
  }
  std::fprintf(stderr, "mnemo run: report: %s/index.html (open it in a browser; numbers in %s/report.json)\n",
               o.report.c_str(), o.report.c_str());
  return true;
}

// One episode's entry in the run's JSON (and its judge line on stderr).
nlohmann::json EpisodeEntry(const Options& o, const EpisodeResult& r) {
  const auto& fb = r.outcome;
  const uint64_t seed = r.home_seed;
  const std::string& episode = r.episode_id;
  std::fprintf(stderr, "  judge: %s, %.0f%% complete, %u sim steps, %.1f m (planner: %s; policy version %u)\n",
               fb.success() ? "SUCCESS" : "FAILED", 100 * fb.percent_complete(), fb.sim_steps(), fb.travel_m(),
               r.planner_belief.c_str(), r.policy_version);
  nlohmann::json mem = nullptr;
  if (r.final_memory && r.final_truth) {
    const auto sc = memory::ScoreMemoryState(*r.final_memory, *r.final_truth);
    mem = {{"entities", r.final_memory->entities().size()}, {"node_f1", sc.node_f1()}, {"edge_f1", sc.edge_f1()}};
  }
  nlohmann::json stored = nullptr;
  if (r.stored) {
    size_t failed = 0;
    for (const auto& n : r.stored->nodes()) failed += !n.step_value();
    stored = {{"nodes", r.stored->nodes().size()}, {"failed_steps", failed}};
  } else if (!o.db.empty()) {
    std::fprintf(stderr, "mnemo run: %s: the feedback service stored no record of it within 10 s\n", episode.c_str());
  }
  nlohmann::json e = {{"episode", episode}, {"home_seed", seed}, {"instruction", r.instruction}, {"success", fb.success()},
                      {"percent_complete", fb.percent_complete()}, {"sim_steps", fb.sim_steps()},
                      {"planning_cycles", fb.planning_cycles()}, {"travel_m", fb.travel_m()},
                      {"planner_status", r.planner_belief}, {"memory_updates", r.memory_updates},
                      {"longest_memory_update_wait_s", r.longest_memory_update_wait_s},
                      {"first_memory_update_unix_s", r.first_memory_update_unix_s},
                      {"op_stream_hash", Hex(r.op_stream_hash)}, {"feedback_record", stored}, {"policy_version", r.policy_version},
                      {"memory", mem}, {"seconds", r.seconds}};
  if (!r.retry_of.empty()) e["retry_of"] = r.retry_of;
  return e;
}

// The run's JSON: the PARTNR figures over the verdicts that count, the pipeline's, and every
// episode's entry.
nlohmann::json RunSummary(const Options& o, Stack& stack, const std::vector<msg::TaskFeedback>& verdicts, size_t reassigned,
                          const nlohmann::json& episodes) {
  std::vector<double> success, complete;
  double steps_sum = 0, cycles = 0;
  uint64_t rearr = 0, extra = 0;
  for (const auto& fb : verdicts) {
    success.push_back(fb.success() ? 1.0 : 0.0);
    complete.push_back(fb.percent_complete());
    steps_sum += fb.sim_steps();
    cycles += fb.planning_cycles();
    rearr += fb.rearrangements();
    extra += fb.extraneous_actions();
  }
  const double n = static_cast<double>(success.size());
  // A user's --config or --set may have chosen other backends: say so rather than the defaults.
  std::string likelihood = o.learn ? "learned: the trainer's versions, fitted from this run's own episodes"
                                   : "uniform (--learn runs the trainer)";
  if (!o.service_configs.empty() || !o.service_sets.empty()) likelihood += "; or as the --config/--set given set it";
  return {{"job", "run"}, {"mode", "tasks"}, {"domain", stack.domain()}, {"strategy", o.strategy},
                        {"detector", o.detector},
                        {"likelihood", likelihood},
                        {"service_settings", {{"config", o.service_configs}, {"set", o.service_sets}}},
                        {"feedback_db", o.db.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.db)},
                        {"partnr", {{"episodes", success.size()}, {"success_rate", MeanWithCi(success)},
                                    {"percent_complete", MeanWithCi(complete)}, {"sim_steps", n ? steps_sum / n : 0.0},
                                    {"planning_cycles", n ? cycles / n : 0.0},
                                    {"extraneous_actions", rearr ? double(extra) / rearr : 0.0}}},
                        {"pipeline", PipelineFigures(stack)},
                        {"episodes_handed_out_by", o.trainer_assigns() ? "trainer" : "mnemo run"},
                        {"episodes_reassigned", reassigned},
                        {"episodes", episodes}};
}

int RunTasks(const Options& o, uint64_t first, uint64_t last, Stack& stack) {
  nlohmann::json episodes = nlohmann::json::array();
  std::vector<ReportEpisode> report;
  std::vector<msg::TaskFeedback> verdicts;  // parallel to episodes: the ones that count
  // The homes that have a task: the trainer hands out exactly these, in order.
  std::vector<std::pair<uint64_t, world::Task>> homes;
  for (uint64_t seed = first; seed <= last; ++seed) {
    world::Task task;
    if (TaskForHome(seed, &task)) homes.emplace_back(seed, task);
  }
  const uint64_t total = homes.size();
  size_t reassigned = 0;
  // Why the batch stopped short, "" when it did not: the summary is printed either way, with the
  // episodes that were done (they are in the database too) and the homes that were not run.
  std::string failure;
  for (uint64_t k = 0; k < total && !ShutdownRequested(); ++k) {
    const auto header = [&](uint64_t seed, const std::string& instruction) {
      std::fprintf(stderr, "[home %llu, %llu/%llu] %s\n", static_cast<unsigned long long>(seed),
                   static_cast<unsigned long long>(k + 1), static_cast<unsigned long long>(total), instruction.c_str());
    };
    EpisodeResult r;
    if (o.trainer_assigns()) {
      // The trainer hands the episodes out; one its worker lost comes again under a new id.
      auto next = stack.FollowNext(60s, PrintStepLine, header);
      if (!next) {
        failure = "the trainer handed out no episode within 60 s (" + std::to_string(k) + " of " + std::to_string(total) +
                  " done)";
        break;
      }
      r = std::move(*next);
      // A retry means the trainer gave the earlier attempt up (its worker was lost), and the
      // assignment says which one (retry_of). One that still reached its verdict (the worker came
      // back and finished it before the retry was handed out) is no rollout to the trainer: it
      // does not count here either.
      for (size_t i = 0; i < episodes.size(); ++i) {
        const std::string counted = episodes[i]["episode"].get<std::string>();
        if (!RetryReplaces(r, counted, episodes[i].value("retry_of", ""))) continue;
        std::fprintf(stderr, "  the trainer gave %s up (its worker was lost) and handed it out again as %s; its verdict "
                     "does not count\n", counted.c_str(), r.episode_id.c_str());
        episodes.erase(episodes.begin() + static_cast<std::ptrdiff_t>(i));
        report.erase(report.begin() + static_cast<std::ptrdiff_t>(i));
        verdicts.erase(verdicts.begin() + static_cast<std::ptrdiff_t>(i));
        ++reassigned;
        --k;
        break;
      }
      // Given up before its verdict, or stored incomplete: no rollout to the trainer, which hands
      // the home out again.
      if (std::string why_not; !CountsAsRollout(r, &why_not)) {
        std::fprintf(stderr, "  %s does not count: %s\n", r.episode_id.c_str(), why_not.c_str());
        ++reassigned;
        --k;  // the same home again
        continue;
      }
    } else {
      const auto& [seed, task] = homes[k];
      header(seed, task.instruction);
      r = stack.RunTask(seed, stack.EpisodeId("home" + std::to_string(seed) + "_task"), task, PrintStepLine);
    }
    const uint64_t seed = r.home_seed;
    if (!r.finished) {
      failure = r.episode_id + " (home " + std::to_string(seed) + "): " + r.error;
      break;
    }
    verdicts.push_back(r.outcome);
    episodes.push_back(EpisodeEntry(o, r));
    report.push_back({episodes.back(), seed, r.path, r.final_memory, r.final_truth});
    // Progress: a bar and the running success rate.
    const size_t done = verdicts.size(), width = 30, filled = done * width / total;
    const double rate =
        std::accumulate(verdicts.begin(), verdicts.end(), 0.0, [](double a, const auto& v) { return a + v.success(); }) / done;
    std::fprintf(stderr, "  [%s%s] %zu/%llu episodes, success so far %.0f%%\n", std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done, static_cast<unsigned long long>(total), 100 * rate);
  }
  nlohmann::json out = RunSummary(o, stack, verdicts, reassigned, episodes);
  if (const int64_t n = stack.strangers_ignored(); n > 0) {
    std::fprintf(stderr, "mnemo run: ignored %lld health samples and assignments from processes it did not start "
                 "(another stack, or a `mnemo play`, on its domain)\n", static_cast<long long>(n));
  }
  if (!failure.empty() || ShutdownRequested()) {
    std::set<uint64_t> done;
    for (const auto& e : episodes) done.insert(e["home_seed"].get<uint64_t>());
    nlohmann::json not_run = nlohmann::json::array();
    for (const auto& [seed, task] : homes) {
      if (!done.count(seed)) not_run.push_back(seed);
    }
    out["failed"] = {{"error", failure.empty() ? "interrupted" : failure}, {"episodes_done", episodes.size()},
                     {"homes_not_run", not_run}};
    std::fprintf(stderr, "mnemo run: %s; %zu of %llu episodes done, the summary below has them\n",
                 failure.empty() ? "interrupted" : failure.c_str(), episodes.size(), static_cast<unsigned long long>(total));
  }
  std::cout << out.dump(2) << std::endl;
  const int rc = stack.Stop() == 0 && failure.empty() ? 0 : 1;
  return MaybeWriteReport(o, out, report) ? rc : 1;
}

// An exploration tour: Explore every room, then Done; the memory is scored against the ground
// truth of what was observable (EPM metrics).
int RunExplore(const Options& o, uint64_t first, uint64_t last, Stack& stack) {
  nlohmann::json episodes = nlohmann::json::array();
  std::vector<ReportEpisode> report;
  const uint64_t total = last - first + 1;
  for (uint64_t k = 0; k < total && !ShutdownRequested(); ++k) {
    const uint64_t seed = first + k;
    const std::string episode = stack.EpisodeId("home" + std::to_string(seed) + "_explore");
    stack.BeginEpisode(episode);
    msg::EpisodeAssignment a;
    a.robot_id(o.robot_id);
    a.assignment_id(episode);
    a.episode_id(episode);
    a.home_seed(seed);
    stack.assignments().Write(a);
    const auto map = stack.WaitForMap(30s);
    if (!map) {
      std::fprintf(stderr, "mnemo run: no static map for %s\n", episode.c_str());
      return 1;
    }
    std::vector<std::string> rooms;
    for (const auto& r : map->rooms()) rooms.push_back(r.id());
    rooms.push_back("");  // Done
    double travel = 0;
    int failed = 0;
    const auto t0 = std::chrono::steady_clock::now();
    uint64_t last_frame = 0;
    std::fprintf(stderr, "[home %llu/%llu] exploration tour of %zu rooms\n", static_cast<unsigned long long>(k + 1),
                 static_cast<unsigned long long>(total), rooms.size() - 1);
    for (size_t s = 0; s < rooms.size() && !ShutdownRequested(); ++s) {
      msg::Action act;
      act.robot_id(o.robot_id);
      act.episode_id(episode);
      act.action_id(episode + "_" + std::to_string(s));
      act.step_index(static_cast<uint32_t>(s));
      msg::SkillCall c;
      c.skill(rooms[s].empty() ? msg::SKILL_DONE : msg::SKILL_EXPLORE);
      if (!rooms[s].empty()) c.args({rooms[s]});
      act.calls().push_back(c);
      act.program(rooms[s].empty() ? "done()" : "explore(\"" + rooms[s] + "\")");
      stack.actions().Write(act);
      const auto res = stack.WaitForResult(act.action_id(), 60s);
      if (!res) {
        std::fprintf(stderr, "mnemo run: no result for %s\n", act.action_id().c_str());
        return 1;
      }
      travel += res->travel_m();
      failed += res->success() ? 0 : 1;
      last_frame = res->last_frame_seq();
      std::fprintf(stderr, "  step %-3zu %-32s %s%s\n", s, act.program().c_str(), res->success() ? "ok" : "FAILED: ",
                   res->failure_reason().c_str());
    }
    // The judge's truth after the last step, and the memory once it consumed the last frame.
    const auto gt = stack.WaitForGroundTruth(10s);
    const auto ms = stack.WaitForMemory(last_frame, 10s);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    nlohmann::json mem = nullptr;
    if (ms && gt) {
      const auto sc = memory::ScoreMemoryState(*ms, *gt);
      mem = {{"entities", ms->entities().size()}, {"version", ms->version()}, {"node_f1", sc.node_f1()},
             {"edge_f1", sc.edge_f1()}, {"node_precision", sc.node_precision()}, {"node_recall", sc.node_recall()}};
    } else {
      std::fprintf(stderr, "mnemo run: %s: no %s to score the memory with\n", episode.c_str(), gt ? "memory state" : "ground truth");
    }
    episodes.push_back({{"memory", mem}, {"episode", episode}, {"home_seed", seed}, {"rooms", map->rooms().size()},
                        {"receptacles", map->furniture().size()},
                        {"objects", gt ? gt->objects().size() : 0}, {"objects_observed", gt ? gt->observed_ids().size() : 0},
                        {"last_frame_seq", ms ? ms->frame_seq() : 0}, {"travel_m", travel}, {"failed_steps", failed}, {"seconds", secs},
                        {"instruction", "exploration tour of " + std::to_string(rooms.size() - 1) + " rooms"}});
    report.push_back({episodes.back(), seed, stack.Path(), ms, gt});
  }
  nlohmann::json out = {{"job", "run"}, {"mode", "explore"}, {"domain", stack.domain()},
                        {"detector", o.detector},
                        {"pipeline", PipelineFigures(stack)}, {"episodes", episodes}};
  std::cout << out.dump(2) << std::endl;
  const int rc = stack.Stop() == 0 ? 0 : 1;
  return MaybeWriteReport(o, out, report) ? rc : 1;
}

// A recording: camera_source replays it, the detector finds objects in it, the memory builds its
// entities (replay.h); the JSON and a report with the map of entities over the camera's path.
int RunReplayMode(const Options& o) {
  if (o.sequence.empty()) {
    std::fprintf(stderr, "mnemo run: --mode replay needs --sequence DIR (a TUM RGB-D folder)\n");
    return 2;
  }
  ReplayOptions ro;
  ro.sequence = o.sequence;
  ro.domain = o.domain;
  ro.robot_id = o.robot_id;
  ro.realtime = o.realtime;
  ro.log_level = o.log_level;
  StackOptions so;
  std::string error;
  if (!ParseServiceSettings(o.service_configs, o.service_sets, &so, &error)) {
    std::fprintf(stderr, "mnemo run: %s\n", error.c_str());
    return 2;
  }
  ro.service_configs = so.service_configs;
  ro.service_overrides = so.service_overrides;
  ReplayResult r;
  if (!RunReplay(ro, &r, &error)) {
    std::fprintf(stderr, "mnemo run: %s\n", error.c_str());
    return 1;
  }
  std::cout << ReplayJson(r).dump(2) << std::endl;
  if (!o.report.empty()) {
    if (!WriteReplayReport(o.report, r, &error)) {
      std::fprintf(stderr, "mnemo run: %s\n", error.c_str());
      return 1;
    }
    std::fprintf(stderr, "mnemo run: report: %s/index.html (map of the entities: %s/map.png)\n", o.report.c_str(), o.report.c_str());
  }
  return 0;
}

int Run(const Options& o) {
  if (o.mode == "replay") return RunReplayMode(o);
  uint64_t first, last;
  if (!ParseSeedRange(o.seeds, &first, &last)) {
    std::fprintf(stderr, "mnemo run: --seeds takes A-B (digits, B >= A, at most %llu seeds)\n",
                 static_cast<unsigned long long>(kMaxSeeds));
    return 2;
  }
  StackOptions so;
  so.domain = o.domain;
  so.robot_id = o.robot_id;
  so.detector = o.detector;
  so.person_rate = o.person_rate;
  so.planner = o.mode == "tasks";
  so.strategy = o.strategy;
  so.log_level = o.log_level;
  so.compressed = o.compressed;
  so.participant_profile = o.participant_profile;
  so.statistics = o.statistics;
  if (o.mode == "tasks") so.feedback_db = o.db;  // an exploration tour has no task to judge
  so.learn = o.learn && o.mode == "tasks";
  so.round_episodes = o.round_episodes;
  so.trainer_assigns = o.trainer_assigns();
  so.first_seed = first;
  so.last_seed = last;
  so.episode_timeout = std::chrono::milliseconds(static_cast<int64_t>(o.episode_timeout_s * 1000));
  std::string settings_error;
  if (!ParseServiceSettings(o.service_configs, o.service_sets, &so, &settings_error)) {
    std::fprintf(stderr, "mnemo run: %s\n", settings_error.c_str());
    return 2;
  }
  if (so.learn && so.feedback_db.empty()) {
    std::fprintf(stderr, "mnemo run: --learn needs the feedback service (a --db)\n");
    return 2;
  }
  std::string error;
  auto stack = Stack::Start(so, &error);
  if (!stack) {
    std::fprintf(stderr, "mnemo run: %s\n", error.c_str());
    return 1;
  }
  return o.mode == "tasks" ? RunTasks(o, first, last, *stack) : RunExplore(o, first, last, *stack);
}

}  // namespace

void AddRunCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("run", "the main job on the built-in simulator (starts the services)");
  cmd->add_option("--seeds", o->seeds, "home seeds, A-B inclusive")->capture_default_str();
  cmd->add_option("--domain", o->domain, "DDS domain (default: a free one)")->check(CLI::Range(0, 232));
  cmd->add_option("--robot-id", o->robot_id)->capture_default_str();
  cmd->add_option("--detector", o->detector, "simulated detector: gt | faulty | hard")
      ->capture_default_str()
      ->check(CLI::IsMember({"gt", "faulty", "hard"}));
  cmd->add_flag("--gt-detector", o->gt_detector, "shorthand for --detector gt");
  cmd->add_option("--person-rate", o->person_rate, "chance per skill that the simulated person moves an object")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--log-level", o->log_level, "services' log level")
      ->capture_default_str()
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  cmd->add_option("--mode", o->mode,
                  "tasks (planner, PARTNR metrics) | explore (a tour of every room) | replay (a recording: --sequence)")
      ->capture_default_str()
      ->check(CLI::IsMember({"tasks", "explore", "replay"}));
  cmd->add_option("--sequence", o->sequence,
                  "with --mode replay: a TUM RGB-D folder (rgb.txt, depth.txt, groundtruth.txt; camera.json for its intrinsics)")
      ->check(CLI::ExistingDirectory);
  cmd->add_flag("--realtime", o->realtime,
                "with --mode replay: play at the recording's pace (the detector and memory keep up as they can) instead "
                "of waiting for the memory on every frame");
  cmd->add_option("--strategy", o->strategy, "planner search: lsp | myopic-optimistic | myopic-learned")
      ->capture_default_str()
      ->check(CLI::IsMember({"lsp", "myopic-optimistic", "myopic-learned"}));
  cmd->add_option("--episode-timeout", o->episode_timeout_s,
                  "seconds an episode may take to its verdict; past it the batch stops (its summary still printed)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 86400.0));
  cmd->add_option("--db", o->db, "the feedback service's SQLite database (episodes as RLEF trees); \"\": no feedback service and no "
                  "trainer (mnemo run then hands out the episodes itself)")
      ->capture_default_str();
  cmd->add_flag("--learn", o->learn, "the planner uses the likelihoods the trainer learns from this run's episodes (without it: uniform)");
  cmd->add_option("--round-episodes", o->round_episodes, "with --learn: episodes per fitting round")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_flag("--compressed", o->compressed,
                "camera_source also publishes JPEG/PNG frames on mnemo/camera/frames_compressed (remote viewers, recordings)");
  cmd->add_option("--participant-profile", o->participant_profile,
                  "every process's Fast DDS participant profile: mnemo.participant.local (default: one host, SHM) | "
                  "mnemo.participant.network (UDP: other hosts, other vendors' tools, a discovery server named by "
                  "ROS_DISCOVERY_SERVER)");
  AddRos2Flag(*cmd);
  cmd->add_flag("--statistics", o->statistics,
                "every service publishes Fast DDS statistics (_fastdds_statistics_* topics) for Fast DDS Monitor");
  cmd->add_option("--report", o->report,
                  "write the run's report here: index.html (metrics, training curves, maps; opens offline), "
                  "report.json, maps/*.png; \"\" for none")
      ->capture_default_str();
  AddServiceSettings(cmd, &o->service_configs, &o->service_sets);
  cmd->callback([o, exit_code] {
    if (o->gt_detector) o->detector = "gt";
    *exit_code = Run(*o);
  });
}

}  // namespace mnemo::tools
