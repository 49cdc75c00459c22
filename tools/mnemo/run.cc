#include "run.h"

#include <unistd.h>

#include <condition_variable>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <set>

#include <nlohmann/json.hpp>

#include "bench_util.h"
#include "core/domain_lease.h"
#include "core/shutdown.h"
#include "core/subprocess.h"
#include "dds/convert.h"
#include "dds/endpoint.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "core/inbox.h"
#include "memory_msg.h"
#include "world/home.h"
#include "world/tasks.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"

namespace mnemo::tools {
namespace {

using namespace std::chrono_literals;

struct Options {
  std::string seeds = "0-2";
  int domain = -1;  // -1: lease a free one
  std::string robot_id = "robot_0";
  bool ground_truth_detector = false;
  double person_rate = 0.0;
  std::string log_level = "warn";
  std::string mode = "tasks";  // tasks (planner) | explore (a tour, no planner)
  std::string strategy = "lsp";
};

std::string SelfDir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return ".";
  buf[n] = 0;
  std::string p(buf);
  return p.substr(0, p.rfind('/'));
}

template <class T>
using Latest = Inbox<T>;  // newest matching sample, waited for

int Run(const Options& o) {
  uint64_t first, last;
  if (!ParseSeedRange(o.seeds, &first, &last)) {
    std::fprintf(stderr, "mnemo run: --seeds takes A-B\n");
    return 2;
  }
  std::string error;
  std::unique_ptr<DomainLease> lease;
  int domain = o.domain;
  if (domain < 0) {
    lease = DomainLease::Acquire(&error);
    if (!lease) {
      std::fprintf(stderr, "mnemo run: %s\n", error.c_str());
      return 1;
    }
    domain = lease->domain_id();
  }
  // The services, as separate processes (planner and memory join here as they land).
  const std::string bin = SelfDir() + "/../services";
  Subprocess::Options so;
  so.argv = {bin + "/camera_source/camera_source", "--domain", std::to_string(domain), "--log-level", o.log_level,
             "--set", "robot_id=" + o.robot_id, "--set", std::string("sim.ground_truth_detector=") +
             (o.ground_truth_detector ? "true" : "false"), "--set", "sim.person_rate=" + std::to_string(o.person_rate)};
  so.echo_prefix = "[camera_source] ";
  auto camera = Subprocess::Start(so, &error);
  if (!camera || !camera->WaitForLine("mnemo-ready", 30s)) {
    std::fprintf(stderr, "mnemo run: camera_source did not start: %s\n", error.c_str());
    return 1;
  }
  Subprocess::Options mo;
  mo.argv = {bin + "/memory/memory", "--domain", std::to_string(domain), "--log-level", o.log_level};
  mo.echo_prefix = "[memory] ";
  auto memory_proc = Subprocess::Start(mo, &error);
  if (!memory_proc || !memory_proc->WaitForLine("mnemo-ready", 30s)) {
    std::fprintf(stderr, "mnemo run: memory did not start: %s\n", error.c_str());
    return 1;
  }

  std::unique_ptr<Subprocess> planner_proc;
  if (o.mode == "tasks") {
    Subprocess::Options pl;
    pl.argv = {bin + "/planner/planner", "--domain", std::to_string(domain), "--log-level", o.log_level, "--set",
               "strategy=" + o.strategy};
    pl.echo_prefix = "[planner] ";
    planner_proc = Subprocess::Start(pl, &error);
    if (!planner_proc || !planner_proc->WaitForLine("mnemo-ready", 30s)) {
      std::fprintf(stderr, "mnemo run: planner did not start: %s\n", error.c_str());
      return 1;
    }
  }
  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.name = "mnemo/run";
  auto p = dds::Participant::Create(po, &error);
  if (!p) {
    std::fprintf(stderr, "mnemo run: %s\n", error.c_str());
    return 1;
  }
  Latest<msg::StaticMap> maps;
  Latest<msg::ActionResult> results;
  Latest<msg::TaskFeedback> outcomes;
  Latest<msg::GroundTruth> truth;
  Latest<msg::MemoryState> memory_states;
  std::mutex fm;
  std::map<std::string, int64_t> frames_per_episode;
  auto r1 = dds::Reader<msg::StaticMapPubSubType>::Create(*p, dds::topics::kStaticMap, [&](const auto& m) { maps.Push(m); }, &error);
  auto r2 = dds::Reader<msg::ActionResultPubSubType>::Create(*p, dds::topics::kActionResults, [&](const auto& r) { results.Push(r); }, &error);
  auto r3 = dds::Reader<msg::TaskFeedbackPubSubType>::Create(*p, dds::topics::kTaskFeedback, [&](const auto& t) { outcomes.Push(t); }, &error);
  auto r4 = dds::Reader<msg::GroundTruthPubSubType>::Create(*p, dds::topics::kGroundTruth, [&](const auto& g) { truth.Push(g); }, &error);
  auto r5 = dds::Reader<msg::FramePubSubType>::Create(*p, dds::topics::kFrames, [&](const msg::Frame& f) {
    std::lock_guard<std::mutex> lock(fm);
    ++frames_per_episode[f.episode_id().to_string()];
  }, &error);
  auto r6 = dds::Reader<msg::MemoryStatePubSubType>::Create(*p, dds::topics::kMemoryState, [&](const auto& m) { memory_states.Push(m); }, &error);
  auto actions = dds::Writer<msg::ActionPubSubType>::Create(*p, dds::topics::kActions, &error);
  auto assignments = dds::Writer<msg::EpisodeAssignmentPubSubType>::Create(*p, dds::topics::kAssignments, &error);
  auto tasks = dds::Writer<msg::TaskPubSubType>::Create(*p, dds::topics::kTasks, &error);
  if (!r1 || !r2 || !r3 || !r4 || !r5 || !r6 || !actions || !assignments || !tasks) {
    std::fprintf(stderr, "mnemo run: %s\n", error.c_str());
    return 1;
  }
  if (!actions->WaitForMatched(1, 20s) || !assignments->WaitForMatched(1, 20s)) {
    std::fprintf(stderr, "mnemo run: camera_source did not match\n");
    return 1;
  }

  nlohmann::json episodes = nlohmann::json::array();
  int step = 0;
  if (o.mode == "tasks") {
    if (!tasks->WaitForMatched(2, 20s)) {  // planner and camera_source (the judge)
      std::fprintf(stderr, "mnemo run: planner did not match\n");
      return 1;
    }
    int n = 0, succeeded = 0;
    double pc = 0, steps_sum = 0, cycles = 0;
    uint64_t rearr = 0, extra = 0;
    for (uint64_t seed = first; seed <= last && !ShutdownRequested(); ++seed) {
      const world::Home home = world::GenerateHome(seed);
      world::Rng rng(seed * 31 + 7);
      world::Task wt;
      const auto kind = (seed % 2 == 0) ? world::TaskKind::kRearrange : world::TaskKind::kMultiObject;
      if (!world::GenerateTask(home, kind, rng, &wt)) continue;
      const std::string episode = "home" + std::to_string(seed) + "_task";
      msg::Task t;
      t.robot_id(o.robot_id);
      t.episode_id(episode);
      t.task_id(episode);
      t.instruction(wt.instruction);
      for (const auto& g : wt.goals) {
        msg::GoalPredicate mg;
        mg.predicate(g.predicate);
        mg.subject(g.subject);
        mg.target(g.target);
        mg.all(g.all);
        t.goals().push_back(mg);
      }
      msg::EpisodeAssignment a;
      a.robot_id(o.robot_id);
      a.assignment_id(episode);
      a.episode_id(episode);
      a.home_seed(seed);
      a.task(t);
      assignments->Write(a);
      tasks->Write(t);
      std::fprintf(stderr, "[home %lu/%lu] %s\n", (unsigned long)(seed - first + 1), (unsigned long)(last - first + 1),
                   wt.instruction.c_str());
      const auto t0 = std::chrono::steady_clock::now();
      std::optional<msg::TaskFeedback> fb;
      for (int waited = 0; waited < 120 && !fb && !ShutdownRequested(); ++waited) {
        fb = outcomes.WaitFor([&](const msg::TaskFeedback& f) { return f.episode_id() == episode; }, 1s);
        const auto last_res = results.WaitFor([&](const msg::ActionResult& r) { return r.episode_id() == episode; }, 0ms);
        if (last_res) {
          std::fprintf(stderr, "\r  step %-3u %s %-60.60s", last_res->sim_steps(), last_res->success() ? "ok  " : "FAIL",
                       last_res->failure_reason().c_str());
        }
      }
      std::fprintf(stderr, "\n");
      if (!fb) {
        std::fprintf(stderr, "mnemo run: %s did not finish in 120 s\n", episode.c_str());
        return 1;
      }
      ++n;
      succeeded += fb->success();
      pc += fb->percent_complete();
      steps_sum += fb->sim_steps();
      cycles += fb->planning_cycles();
      rearr += fb->rearrangements();
      extra += fb->extraneous_actions();
      std::fprintf(stderr, "  %s, %.0f%% complete, %u steps, %.1f m\n", fb->success() ? "SUCCESS" : "failed",
                   100 * fb->percent_complete(), fb->sim_steps(), fb->travel_m());
      episodes.push_back({{"episode", episode}, {"instruction", wt.instruction}, {"success", fb->success()},
                          {"percent_complete", fb->percent_complete()}, {"sim_steps", fb->sim_steps()},
                          {"planning_cycles", fb->planning_cycles()}, {"travel_m", fb->travel_m()},
                          {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}});
    }
    nlohmann::json out = {{"job", "run"}, {"mode", "tasks"}, {"domain", domain}, {"strategy", o.strategy},
                          {"detector", o.ground_truth_detector ? "ground_truth" : "faulty"},
                          {"partnr", {{"episodes", n}, {"success_rate", n ? double(succeeded) / n : 0.0},
                                      {"percent_complete", n ? pc / n : 0.0}, {"sim_steps", n ? steps_sum / n : 0.0},
                                      {"planning_cycles", n ? cycles / n : 0.0},
                                      {"extraneous_actions", rearr ? double(extra) / rearr : 0.0}}},
                          {"episodes", episodes}};
    std::cout << out.dump(2) << std::endl;
    actions.reset();
    assignments.reset();
    tasks.reset();
    const int prc = planner_proc->Stop(), mrc = memory_proc->Stop(), crc = camera->Stop();
    return prc == 0 && mrc == 0 && crc == 0 ? 0 : 1;
  }
  const uint64_t total = last - first + 1;
  for (uint64_t seed = first; seed <= last && !ShutdownRequested(); ++seed) {
    const std::string episode = "home" + std::to_string(seed) + "_explore";
    msg::EpisodeAssignment a;
    a.robot_id(o.robot_id);
    a.assignment_id(episode);
    a.episode_id(episode);
    a.home_seed(seed);
    assignments->Write(a);
    const auto map = maps.WaitFor([&](const msg::StaticMap& m) { return m.episode_id() == episode; }, 30s);
    if (!map) {
      std::fprintf(stderr, "mnemo run: no static map for %s\n", episode.c_str());
      return 1;
    }
    // Until the planner lands, the main job is an exploration tour: Explore every room, then Done.
    std::vector<std::string> rooms;
    for (const auto& r : map->rooms()) rooms.push_back(r.id());
    rooms.push_back("");  // Done
    double travel = 0;
    int failed = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (size_t k = 0; k < rooms.size() && !ShutdownRequested(); ++k) {
      msg::Action act;
      act.robot_id(o.robot_id);
      act.episode_id(episode);
      act.action_id(episode + "_" + std::to_string(k));
      act.step_index(static_cast<uint32_t>(k));
      msg::SkillCall c;
      c.skill(rooms[k].empty() ? msg::SKILL_DONE : msg::SKILL_EXPLORE);
      if (!rooms[k].empty()) c.args({rooms[k]});
      act.calls().push_back(c);
      act.program(rooms[k].empty() ? "done()" : "explore(\"" + rooms[k] + "\")");
      actions->Write(act);
      const auto res = results.WaitFor([&](const msg::ActionResult& r) { return r.action_id() == act.action_id(); }, 60s);
      if (!res) {
        std::fprintf(stderr, "mnemo run: no result for %s\n", act.action_id().c_str());
        return 1;
      }
      travel += res->travel_m();
      failed += res->success() ? 0 : 1;
      ++step;
      std::fprintf(stderr, "\r[home %lu/%lu] step %zu/%zu %-26s %s  travelled %.1f m   ", (unsigned long)(seed - first + 1),
                   (unsigned long)total, k + 1, rooms.size(), act.program().c_str(), res->success() ? "ok  " : "FAIL", travel);
    }
    std::fprintf(stderr, "\n");
    const auto gt = truth.WaitFor([&](const msg::GroundTruth& g) { return g.episode_id() == episode; }, 10s);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    int64_t frames;
    {
      std::lock_guard<std::mutex> lock(fm);
      frames = frames_per_episode[episode];
    }
    // The memory's view of the home against the ground truth of what was observable (EPM metrics).
    const uint64_t last_frame = gt ? gt->frame_seq() : 0;
    const auto ms = memory_states.WaitFor(
        [&](const msg::MemoryState& m) { return m.episode_id() == episode && m.frame_seq() >= last_frame; }, 10s);
    nlohmann::json mem = nullptr;
    if (ms && gt) {
      const auto sc = memory::ScoreMemoryState(*ms, *gt);
      mem = {{"entities", ms->entities().size()}, {"version", ms->version()}, {"node_f1", sc.node_f1()},
             {"edge_f1", sc.edge_f1()}, {"node_precision", sc.node_precision()}, {"node_recall", sc.node_recall()}};
    }
    episodes.push_back({{"memory", mem}, {"episode", episode}, {"home_seed", seed}, {"rooms", map->rooms().size()},
                        {"receptacles", map->furniture().size()},
                        {"objects", gt ? gt->objects().size() : 0}, {"objects_observed", gt ? gt->observed_ids().size() : 0},
                        {"frames", frames}, {"travel_m", travel}, {"failed_steps", failed}, {"seconds", secs}});
  }
  nlohmann::json out = {{"job", "run"}, {"mode", "exploration tour (planner not yet in the stack)"},
                        {"domain", domain}, {"detector", o.ground_truth_detector ? "ground_truth" : "faulty"},
                        {"episodes", episodes}};
  std::cout << out.dump(2) << std::endl;
  actions.reset();
  assignments.reset();
  const int mem_rc = memory_proc->Stop();
  return camera->Stop() == 0 && mem_rc == 0 ? 0 : 1;
}

}  // namespace

void AddRunCommand(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("run", "the main job on the built-in simulator (starts the services)");
  cmd->add_option("--seeds", o->seeds, "home seeds, A-B inclusive")->capture_default_str();
  cmd->add_option("--domain", o->domain, "DDS domain (default: a free one)");
  cmd->add_option("--robot-id", o->robot_id)->capture_default_str();
  cmd->add_flag("--gt-detector", o->ground_truth_detector, "use the ground-truth detector instead of the faulty one");
  cmd->add_option("--person-rate", o->person_rate, "chance per skill that the simulated person moves an object")
      ->capture_default_str();
  cmd->add_option("--log-level", o->log_level, "services' log level")->capture_default_str();
  cmd->add_option("--mode", o->mode, "tasks (planner, PARTNR metrics) | explore (a tour of every room)")->capture_default_str();
  cmd->add_option("--strategy", o->strategy, "planner search: lsp | myopic-optimistic | myopic-learned")->capture_default_str();
  cmd->callback([o, exit_code] { *exit_code = Run(*o); });
}

}  // namespace mnemo::tools
