#include "bench_tasks.h"

#include <cstdio>
#include <iostream>

#include "bench_util.h"
#include "episode_runner.h"
#include "training_homes.h"

namespace mnemo::tools {
namespace {

struct Options {
  std::string seeds = "0-29";
  std::string train_seeds = "10000-10199";
  double person_rate = 0.0;
  std::string strategy = "lsp";
};

nlohmann::json Run(const Options& o, bool faulty, const planning::LikelihoodProvider& lik, uint64_t first, uint64_t last,
                   planning::SearchStrategy strategy, std::vector<double>* decision_ms) {
  int n = 0, success = 0;
  double pc = 0, steps = 0, cycles = 0, travel = 0;
  uint64_t rearr = 0, extra = 0;
  nlohmann::json failures = nlohmann::json::array();
  for (uint64_t s = first; s <= last; ++s) {
    const world::Home home = world::GenerateHome(s);
    world::Rng rng(s * 31 + 7);
    for (world::TaskKind kind : {world::TaskKind::kRearrange, world::TaskKind::kMultiObject}) {
      EpisodeSpec spec;
      spec.home_seed = s;
      spec.faulty_detector = faulty;
      spec.person_rate = o.person_rate;
      spec.planner.strategy = strategy;
      if (!world::GenerateTask(home, kind, rng, &spec.task)) continue;
      spec.task.id = "home" + std::to_string(s) + (kind == world::TaskKind::kRearrange ? "_rearrange" : "_multi");
      const auto out = RunEpisode(spec, lik);
      ++n;
      success += out.success;
      pc += out.percent_complete;
      steps += out.sim_steps;
      cycles += out.planning_cycles;
      travel += out.travel_m;
      rearr += out.rearrangements;
      extra += out.extraneous;
      decision_ms->insert(decision_ms->end(), out.decision_ms.begin(), out.decision_ms.end());
      if (!out.success && failures.size() < 10) {
        failures.push_back({{"task", spec.task.id}, {"instruction", spec.task.instruction},
                            {"percent_complete", out.percent_complete}, {"planner", out.reason}});
      }
    }
  }
  return {{"episodes", n},
          {"success_rate", n ? double(success) / n : 0.0},
          {"percent_complete", n ? pc / n : 0.0},
          {"sim_steps", n ? steps / n : 0.0},
          {"planning_cycles", n ? cycles / n : 0.0},
          {"extraneous_actions", rearr ? double(extra) / rearr : 0.0},
          {"travel_m", n ? travel / n : 0.0},
          {"failures_sample", failures}};
}

int Main(const Options& o) {
  uint64_t first, last, tfirst, tlast;
  planning::SearchStrategy strategy;
  if (!ParseSeedRange(o.seeds, &first, &last) || !ParseSeedRange(o.train_seeds, &tfirst, &tlast) ||
      (tfirst <= last && first <= tlast) || !planning::ParseStrategy(o.strategy, &strategy)) {
    std::fprintf(stderr, "bench tasks: disjoint --seeds/--train-seeds A-B; --strategy lsp|myopic-optimistic|myopic-learned|oracle\n");
    return 2;
  }
  size_t obs = 0;
  const auto lik = TrainFromHomes(tfirst, tlast, &obs);
  std::vector<double> gt_ms, faulty_ms;
  std::fprintf(stderr, "bench tasks: ground-truth detector\n");
  const auto gt = Run(o, false, lik, first, last, strategy, &gt_ms);
  std::fprintf(stderr, "bench tasks: faulty detector\n");
  const auto faulty = Run(o, true, lik, first, last, strategy, &faulty_ms);
  std::vector<double> all = gt_ms;
  all.insert(all.end(), faulty_ms.begin(), faulty_ms.end());
  nlohmann::json out = {
      {"benchmark", "tasks"},
      {"config", {{"seeds", o.seeds}, {"train_seeds", o.train_seeds}, {"person_rate", o.person_rate}, {"strategy", o.strategy},
                  {"tasks", "per home: one rearrangement, one multi-object ('all the X')"}}},
      {"ground_truth_detector", gt},
      {"faulty_detector", faulty},
      {"decision_ms", Summary(all)},
      {"targets", {{"success_ground_truth", 0.9}, {"success_faulty", 0.8}}},
      {"meets_targets", gt["success_rate"].get<double>() >= 0.9 && faulty["success_rate"].get<double>() >= 0.8},
  };
  std::cout << out.dump(2) << std::endl;
  return 0;
}

}  // namespace

void AddTasksBench(CLI::App& bench, int* exit_code) {
  auto o = std::make_shared<Options>();
  auto* cmd = bench.add_subcommand("tasks", "rearrangement episodes with perception in the loop: PARTNR metrics");
  cmd->add_option("--seeds", o->seeds, "homes, A-B")->capture_default_str();
  cmd->add_option("--train-seeds", o->train_seeds, "training homes for the likelihoods")->capture_default_str();
  cmd->add_option("--person-rate", o->person_rate)->capture_default_str();
  cmd->add_option("--strategy", o->strategy, "lsp | myopic-optimistic | myopic-learned | oracle")->capture_default_str();
  cmd->callback([o, exit_code] { *exit_code = Main(*o); });
}

}  // namespace mnemo::tools
