#include "bench_train.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <numeric>
#include <random>

#include "bench_util.h"
#include "core/shutdown.h"
#include "ddaft.h"
#include "mnemo/records/likelihood.pb.h"
#include "stack.h"
#include "training_homes.h"

namespace mnemo::tools {
namespace {

struct Options {
  std::string train_seeds = "200-215";   // the training pool: one task per home
  std::string eval_seeds = "300-309";    // held out: never rolled out for training
  std::string privileged_seeds = "10000-10199";
  int rounds = 3;
  int round_episodes = 8;
  double temperature = 0.3;
  std::vector<std::string> samplers = {"ddaft", "uniform"};
  std::string detector = "faulty";
  bool verbose = false;
};

struct Eval {
  nlohmann::json json;
  double success = 0, travel = 0;
};

// The held-out homes with the planner on `likelihood_file` ("" uniform): a stack of its own, no
// trainer, so evaluation never feeds learning.
Eval Evaluate(const Options& o, const std::string& likelihood_file, uint64_t first, uint64_t last, bool* ok) {
  StackOptions so;
  so.detector = o.detector;
  so.likelihood_file = likelihood_file;
  so.echo_services = o.verbose;
  std::string error;
  auto stack = Stack::Start(so, &error);
  Eval e;
  if (!stack) {
    std::fprintf(stderr, "bench train: %s\n", error.c_str());
    *ok = false;
    return e;
  }
  std::vector<double> success, complete, travel, steps;
  for (uint64_t seed = first; seed <= last && !ShutdownRequested(); ++seed) {
    world::Task task;
    if (!TaskForHome(seed, &task)) continue;
    const auto r = stack->RunTask(seed, stack->EpisodeId("eval_home" + std::to_string(seed)), task);
    if (!r.finished) {
      std::fprintf(stderr, "bench train: %s\n", r.error.c_str());
      *ok = false;
      return e;
    }
    success.push_back(r.outcome.success());
    complete.push_back(r.outcome.percent_complete());
    travel.push_back(r.outcome.travel_m());
    steps.push_back(r.outcome.sim_steps());
  }
  *ok = stack->Stop() == 0 && *ok;
  e.json = {{"episodes", success.size()}, {"success_rate", MeanWithCi(success)}, {"percent_complete", MeanWithCi(complete)},
            {"search_cost_travel_m", MeanWithCi(travel)}, {"sim_steps", MeanWithCi(steps)}};
  e.success = success.empty() ? 0 : std::accumulate(success.begin(), success.end(), 0.0) / success.size();
  e.travel = travel.empty() ? 0 : std::accumulate(travel.begin(), travel.end(), 0.0) / travel.size();
  return e;
}

// K rounds of rollouts with the trainer learning; after each, the round's model on held-out homes.
nlohmann::json TrainWith(const Options& o, trainer::Sampling sampling, uint64_t tfirst, uint64_t tlast, uint64_t efirst,
                         uint64_t elast, std::vector<Eval>* evals, bool* ok) {
  std::vector<trainer::EpisodeSpec> specs;
  std::vector<world::Task> tasks;
  for (uint64_t s = tfirst; s <= tlast; ++s) {
    world::Task t;
    if (!TaskForHome(s, &t)) continue;
    specs.push_back({s, static_cast<int>(t.kind)});
    tasks.push_back(t);
  }
  trainer::EpisodePool pool(specs, {sampling, o.temperature});
  char dir[] = "/tmp/mnemo-bench-train-XXXXXX";
  if (!mkdtemp(dir)) {
    *ok = false;
    return nullptr;
  }
  StackOptions so;
  so.detector = o.detector;
  so.echo_services = o.verbose;
  so.feedback_db = std::string(dir) + "/feedback.db";
  so.learn = true;
  so.round_episodes = o.round_episodes;
  std::string error;
  auto stack = Stack::Start(so, &error);
  if (!stack) {
    std::fprintf(stderr, "bench train: %s\n", error.c_str());
    *ok = false;
    return nullptr;
  }
  std::mt19937_64 rng(sampling == trainer::Sampling::kDdaft ? 11 : 12);
  nlohmann::json rounds = nlohmann::json::array();
  double rollout_seconds = 0;
  int rollouts = 0;
  for (int k = 1; k <= o.rounds && *ok && !ShutdownRequested(); ++k) {
    std::vector<double> train_success;
    for (size_t i : pool.Sample(o.round_episodes, &rng)) {
      const auto& spec = pool.episode(i);
      const std::string id = stack->EpisodeId("round" + std::to_string(k) + "_" + std::to_string(rollouts) + "_home" +
                                              std::to_string(spec.home_seed));
      const auto r = stack->RunTask(spec.home_seed, id, tasks[i]);
      if (!r.finished) {
        std::fprintf(stderr, "bench train: %s\n", r.error.c_str());
        *ok = false;
        break;
      }
      pool.Record(i, r.outcome.success());
      train_success.push_back(r.outcome.success());
      rollout_seconds += r.seconds;
      ++rollouts;
    }
    // The trainer refits after every round_episodes records: this round's version.
    const auto policy = stack->WaitForPolicy(static_cast<uint32_t>(k), std::chrono::seconds(20));
    if (!policy) {
      std::fprintf(stderr, "bench train: the trainer published no version %d\n", k);
      *ok = false;
      break;
    }
    records::LikelihoodModel proto;
    planning::LearnedLikelihood model;
    std::string why;
    if (!proto.ParseFromArray(policy->payload().data(), static_cast<int>(policy->payload().size())) ||
        !model.FromProto(proto, &why)) {
      std::fprintf(stderr, "bench train: version %d does not parse: %s\n", k, why.c_str());
      *ok = false;
      break;
    }
    const std::string file = WriteModelFile(model, &why);
    if (file.empty()) {
      *ok = false;
      break;
    }
    std::fprintf(stderr, "bench train [%s] round %d: %d rollouts, evaluating version %u (%zu counts)\n",
                 sampling == trainer::Sampling::kDdaft ? "ddaft" : "uniform", k, rollouts, policy->version(), model.size());
    evals->push_back(Evaluate(o, file, efirst, elast, ok));
    unlink(file.c_str());
    size_t unsolved = 0;
    for (size_t i = 0; i < pool.size(); ++i) unsolved += pool.successes(i) == 0;
    rounds.push_back({{"round", k}, {"rollouts", rollouts}, {"policy_version", policy->version()},
                      {"model_counts", model.size()}, {"train_success_this_round", MeanWithCi(train_success)},
                      {"training_episodes_never_solved", unsolved}, {"held_out", evals->back().json}});
  }
  *ok = stack->Stop() == 0 && *ok;
  return {{"rounds", rounds},
          {"rollouts_per_minute", rollout_seconds > 0 ? 60.0 * rollouts / rollout_seconds : 0.0}};
}

int Main(const Options& o) {
  uint64_t tfirst, tlast, efirst, elast, pfirst, plast;
  if (!ParseSeedRange(o.train_seeds, &tfirst, &tlast) || !ParseSeedRange(o.eval_seeds, &efirst, &elast) ||
      !ParseSeedRange(o.privileged_seeds, &pfirst, &plast) || (tfirst <= elast && efirst <= tlast)) {
    std::fprintf(stderr, "bench train: --train-seeds and --eval-seeds take disjoint ranges A-B\n");
    return 2;
  }
  bool ok = true;
  nlohmann::json out = {{"benchmark", "train"},
                        {"path", "the real services over DDS (feedback and trainer included), as mnemo run --learn"},
                        {"config", {{"train_seeds", o.train_seeds}, {"eval_seeds", o.eval_seeds}, {"rounds", o.rounds},
                                    {"round_episodes", o.round_episodes}, {"temperature", o.temperature},
                                    {"detector", o.detector},
                                    {"learned_from", "the robot's own rollouts: the memory after each navigate to furniture"}}}};
  // Baselines on the same held-out homes, in the same run.
  std::fprintf(stderr, "bench train: held-out homes with uniform likelihoods\n");
  const Eval uniform = Evaluate(o, "", efirst, elast, &ok);
  size_t obs = 0;
  std::string error;
  const std::string privileged = WriteModelFile(TrainFromHomes(pfirst, plast, &obs), &error);
  if (!ok || privileged.empty()) return 1;
  std::fprintf(stderr, "bench train: held-out homes with privileged-count likelihoods\n");
  const Eval counted = Evaluate(o, privileged, efirst, elast, &ok);
  unlink(privileged.c_str());
  out["held_out_baselines"] = {{"uniform", uniform.json}, {"privileged_count", counted.json}};
  std::map<std::string, std::vector<Eval>> evals;
  for (const auto& s : o.samplers) {
    const auto sampling = s == "ddaft" ? trainer::Sampling::kDdaft : trainer::Sampling::kUniform;
    out[s] = TrainWith(o, sampling, tfirst, tlast, efirst, elast, &evals[s], &ok);
    if (!ok) return 1;
  }
  // The targets' figures: the share of the cost gap uniform -> privileged that experience closed,
  // and how many rollouts DDAFT needed to reach uniform sampling's final held-out success.
  nlohmann::json summary;
  const double gap = uniform.travel - counted.travel;
  for (const auto& [s, e] : evals) {
    if (e.empty()) continue;
    // No gap on these homes (privileged no cheaper than uniform): nothing to close, no share.
    summary[s]["gap_closed_share"] = gap > 0 ? nlohmann::json((uniform.travel - e.back().travel) / gap) : nlohmann::json(nullptr);
    summary[s]["held_out_travel_m_final"] = e.back().travel;
  }
  if (evals.count("ddaft") && evals.count("uniform") && !evals["uniform"].empty()) {
    const double target = evals["uniform"].back().success;
    int needed = -1;
    for (size_t k = 0; k < evals["ddaft"].size(); ++k) {
      if (evals["ddaft"][k].success >= target) {
        needed = static_cast<int>(k + 1) * o.round_episodes;
        break;
      }
    }
    summary["ddaft_rollouts_to_uniform_final_success"] = needed;
    summary["uniform_rollouts"] = o.rounds * o.round_episodes;
  }
  summary["held_out_travel_m"] = {{"uniform", uniform.travel}, {"privileged_count", counted.travel}};
  summary["note"] = "gap_closed_share: (uniform - learned) / (uniform - privileged) held-out travel, point estimates "
                    "(null when privileged is not cheaper); the intervals are in each evaluation";
  out["summary"] = summary;
  out["targets"] = {{"gap_closed_share", 0.8}, {"ddaft_rollouts_share_of_uniform", 0.7},
                    {"not_measured_yet", "failed steps with the step-success model; all-the-X stopping; demonstrations"}};
  std::cout << out.dump(2) << std::endl;
  return 0;
}

}  // namespace

void AddTrainBench(CLI::App& bench, int* exit_code) {
  auto o = std::make_shared<Options>();
  auto* cmd = bench.add_subcommand("train", "DDAFT vs uniform rounds through the real services; held-out evaluation");
  cmd->add_option("--train-seeds", o->train_seeds, "training homes (the episode pool), A-B")->capture_default_str();
  cmd->add_option("--eval-seeds", o->eval_seeds, "held-out homes, A-B")->capture_default_str();
  cmd->add_option("--privileged-seeds", o->privileged_seeds, "homes the privileged-count reference is counted from")
      ->capture_default_str();
  cmd->add_option("--rounds", o->rounds)->capture_default_str()->check(CLI::Range(1, 1000));
  cmd->add_option("--round-episodes", o->round_episodes)->capture_default_str()->check(CLI::Range(1, 10000));
  cmd->add_option("--temperature", o->temperature, "DDAFT softmax temperature")->capture_default_str()->check(CLI::Range(1e-3, 1e3));
  cmd->add_option("--samplers", o->samplers, "ddaft, uniform (comma-separated)")
      ->delimiter(',')
      ->capture_default_str()
      ->check(CLI::IsMember({"ddaft", "uniform"}));
  cmd->add_option("--detector", o->detector)->capture_default_str()->check(CLI::IsMember({"gt", "faulty", "hard"}));
  cmd->add_flag("--verbose", o->verbose, "echo the services' log lines");
  cmd->callback([o, exit_code] { *exit_code = Main(*o); });
}

}  // namespace mnemo::tools
