#include "bench_train.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <iostream>
#include <map>
#include <numeric>
#include <optional>
#include <random>
#include <set>

#include "bench_util.h"
#include "core/shutdown.h"
#include "mnemo/records/likelihood.pb.h"
#include "planning/label_model.h"
#include "planning/miss_model.h"
#include "planning/program.h"
#include "stack.h"
#include "training_homes.h"
#include "world/rng.h"

namespace mnemo::tools {
namespace {

struct Options {
  std::string train_seeds = "200-247";   // the training pool: one task per home
  // Held out: never rolled out for training. 120 homes, 60 of each task kind (even seeds are
  // rearrangements). The default is the development range, the one tuned on; the README's figures
  // come from a range chosen at the end and run once (docs/benchmarks.md says which).
  std::string eval_seeds = "300-419";
  std::string privileged_seeds = "10000-10199";
  int rounds = 3;
  int round_episodes = 16;
  double temperature = 0.3;
  std::vector<std::string> samplers = {"ddaft", "uniform"};
  std::string detector = "faulty";
  /// all_instance_value_m values the final model's "all the X" homes are also run with.
  std::vector<double> all_values;
  bool verbose = false;
  /// Also from demonstrations: the training homes demonstrated once, then DDAFT rounds from them.
  bool demonstrations = true;
};

struct Eval {
  nlohmann::json json;
  double success = 0, travel = 0, complete = 0;  ///< means over the homes
  std::vector<double> travel_by_home;  ///< in the held-out seed order: the paired comparisons' input
  std::vector<double> complete_by_home;
  std::vector<double> success_by_home;
  std::vector<double> failed_by_home;  ///< steps that did not reach their target state
  std::vector<bool> all_task;  ///< the home's task is "all the X"
  std::vector<uint64_t> seed;
};

// Metres `better` saved against `base`, per home (the same held-out homes, in the same order).
nlohmann::json TravelSaved(const Eval& base, const Eval& better) {
  std::vector<double> diff(base.travel_by_home.size());
  for (size_t i = 0; i < diff.size(); ++i) diff[i] = base.travel_by_home[i] - better.travel_by_home[i];
  return MeanWithCi(diff);
}

// Per held-out home, `after` - `before` success (the same homes, in the same order): the mean
// with its 95% bootstrap interval, and how many homes `after` gained and lost, so a difference of
// one or two homes reads as what it is.
nlohmann::json PairedSuccess(const Eval& before, const Eval& after) {
  const size_t n = std::min(before.success_by_home.size(), after.success_by_home.size());
  std::vector<double> d(n);
  int gained = 0, lost = 0;
  for (size_t i = 0; i < n; ++i) {
    d[i] = after.success_by_home[i] - before.success_by_home[i];
    gained += d[i] > 0;
    lost += d[i] < 0;
  }
  auto j = MeanWithCi(d);
  j["homes_gained"] = gained;
  j["homes_lost"] = lost;
  return j;
}

// A ratio over the held-out homes, `share(homes)`, at all of them and with a 95% bootstrap interval
// over homes resampled jointly (every policy ran on the same homes, so a home's difficulty
// cancels); null when it is undefined on all homes.
nlohmann::json PairedShare(size_t n, uint64_t seed, const std::function<std::optional<double>(const std::vector<size_t>&)>& share) {
  std::vector<size_t> all(n);
  std::iota(all.begin(), all.end(), 0);
  const auto point = share(all);
  if (!point) return nullptr;
  world::Rng rng(seed + n);
  std::vector<double> boot;
  std::vector<size_t> idx(n);
  for (int b = 0; b < 2000; ++b) {
    for (auto& i : idx) i = rng.Index(n);
    if (const auto v = share(idx)) boot.push_back(*v);
  }
  return {{"share", *point}, {"ci95", {Percentile(boot, 0.025), Percentile(boot, 0.975)}}};
}

// The share of the held-out cost gap uniform -> privileged that `learned` closes, with a 95%
// bootstrap interval over homes resampled jointly (the three evaluations ran on the same homes,
// so a home's difficulty cancels). Null when privileged is not cheaper: nothing to close.
nlohmann::json GapClosed(const Eval& uniform, const Eval& privileged, const Eval& learned) {
  const size_t n = uniform.travel_by_home.size();
  if (n == 0 || privileged.travel_by_home.size() != n || learned.travel_by_home.size() != n) return nullptr;
  auto share = [&](const std::vector<size_t>& idx) {
    double u = 0, p = 0, l = 0;
    for (size_t i : idx) {
      u += uniform.travel_by_home[i];
      p += privileged.travel_by_home[i];
      l += learned.travel_by_home[i];
    }
    return u - p > 1e-9 ? std::optional<double>((u - l) / (u - p)) : std::nullopt;
  };
  auto out = PairedShare(n, 0x9a9, share);
  if (!out.is_null()) out["travel_saved_vs_uniform_m"] = TravelSaved(uniform, learned);
  return out;
}

// What a finished episode's robot navigated to and reached: the navigate targets of the steps
// that reached their target state (a line whose program did not parse adds nothing). Names
// that are not furniture (the memory's entity ids) are kept too and match nothing.
std::vector<std::string> VisitedFurniture(const std::vector<StepLine>& steps) {
  std::vector<std::string> out;
  for (const auto& l : steps) {
    std::vector<planning::Call> calls;
    std::string error;
    if (!l.target_reached || !planning::ParseProgram(l.program, &calls, &error)) continue;
    for (const auto& c : calls)
      if (c.name == "navigate" && !c.args.empty()) out.push_back(c.args[0]);
  }
  return out;
}

// The planner's final status says it stopped because its step or failure budget ran out: the
// task planner's "step budget spent" / "too many failed steps", the LLM planner's "step budget of
// N spent" / "gave up after N failed steps".
bool GaveUpOnBudget(const std::string& belief) {
  return belief.find("step budget") != std::string::npos || belief.find("failed steps") != std::string::npos;
}

// The held-out homes with the planner on `likelihood_file` ("" uniform): a stack of its own, no
// trainer, so evaluation never feeds learning.
// `all_only`: the "all the X" homes alone.
Eval Evaluate(const Options& o, const std::string& likelihood_file, uint64_t first, uint64_t last, bool* ok,
              const std::vector<std::string>& overrides = {}, bool all_only = false) {
  StackOptions so;
  so.detector = o.detector;
  so.likelihood_file = likelihood_file;
  so.service_overrides = overrides;
  so.echo_services = o.verbose;
  std::string error;
  auto stack = Stack::Start(so, &error);
  Eval e;
  if (!stack) {
    std::fprintf(stderr, "bench train: %s\n", error.c_str());
    *ok = false;
    return e;
  }
  std::vector<double> success, complete, travel, steps, failed;
  // Why the failed homes failed, read from the simulator's truth (see world::DiagnoseFailure).
  std::map<std::string, std::vector<uint64_t>> causes;
  for (uint64_t seed = first; seed <= last && !ShutdownRequested(); ++seed) {
    world::Task task;
    if (!TaskForHome(seed, &task) || (all_only && task.kind != world::TaskKind::kMultiObject)) continue;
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
    failed.push_back(static_cast<double>(std::count_if(r.steps.begin(), r.steps.end(), [](const StepLine& l) { return !l.target_reached; })));
    e.all_task.push_back(task.kind == world::TaskKind::kMultiObject);
    e.seed.push_back(seed);
    if (!r.outcome.success()) {
      const auto cause = world::DiagnoseFailure(world::GenerateHome(seed), task, VisitedFurniture(r.steps),
                                                r.outcome.percent_complete(), GaveUpOnBudget(r.planner_belief));
      causes[world::FailureCauseName(cause)].push_back(seed);
    }
  }
  *ok = stack->Stop() == 0 && *ok;
  e.json = {{"episodes", success.size()}, {"success_rate", MeanWithCi(success)}, {"percent_complete", MeanWithCi(complete)},
            {"search_cost_travel_m", MeanWithCi(travel)}, {"sim_steps", MeanWithCi(steps)},
            {"failed_steps_per_episode", MeanWithCi(failed)}};
  e.success = success.empty() ? 0 : std::accumulate(success.begin(), success.end(), 0.0) / success.size();
  e.travel = travel.empty() ? 0 : std::accumulate(travel.begin(), travel.end(), 0.0) / travel.size();
  e.complete = complete.empty() ? 0 : std::accumulate(complete.begin(), complete.end(), 0.0) / complete.size();
  e.travel_by_home = travel;
  e.complete_by_home = complete;
  e.success_by_home = success;
  e.failed_by_home = failed;
  nlohmann::json why = nlohmann::json::object();
  for (const char* c : {"missed_where_searched", "not_searched", "budget"})
    why[c] = {{"homes", causes[c].size()}, {"seeds", causes[c]}};
  e.json["failures"] = why;
  nlohmann::json rows = nlohmann::json::array();
  for (size_t i = 0; i < travel.size(); ++i) rows.push_back({e.seed[i], success[i], complete[i], travel[i], steps[i], failed[i]});
  e.json["per_home"] = {{"columns", {"seed", "success", "percent_complete", "travel_m", "sim_steps", "failed_steps"}}, {"rows", rows}};
  // By task kind: a stopping rule trades the "all the X" homes' completeness for travel, which the
  // means over every home would hide.
  for (const bool all : {false, true}) {
    std::vector<double> ks, kt;
    for (size_t i = 0; i < travel.size(); ++i) {
      if (e.all_task[i] != all) continue;
      ks.push_back(success[i]);
      kt.push_back(travel[i]);
    }
    if (!ks.empty()) e.json["by_task"][all ? "all_the_x" : "rearrange"] = {{"success_rate", MeanWithCi(ks)}, {"search_cost_travel_m", MeanWithCi(kt)}};
  }
  return e;
}

// What a round's step-success model was fitted from, and its structural weights (the per-category
// ones are many and small).
nlohmann::json StepModelJson(const records::LikelihoodModel& policy) {
  if (!policy.has_step_success()) return nullptr;
  const auto& m = policy.step_success();
  nlohmann::json weights = nlohmann::json::object();
  for (const auto& w : m.weights())
    if (w.feature().rfind("category:", 0) != 0) weights[w.feature()] = w.weight();
  return {{"examples", m.examples()}, {"pairs", m.pairs()}, {"mean_log_loss", m.mean_log_loss()}, {"weights", weights}};
}

// A round's perception model: the looks from the other side it was learned from, and the miss
// rate overall and per furniture type.
nlohmann::json PerceptionJson(const records::LikelihoodModel& policy) {
  if (!policy.has_perception()) return nullptr;
  planning::MissModel miss;
  std::string why;
  if (!miss.FromProto(policy.perception(), &why)) return nullptr;
  nlohmann::json by_type = nlohmann::json::object();
  nlohmann::json out = {{"looks", miss.looks()}, {"miss_rate", miss.Rate("").value_or(0)}};
  for (const auto& m : policy.perception().miss()) {
    if (m.receptacle_type().empty()) {
      out["seen"] = m.seen();
      out["found"] = m.found();
    } else {
      by_type[m.receptacle_type()] = {{"looks", m.looks()}, {"seen", m.seen()}, {"found", m.found()},
                                      {"miss_rate", miss.Rate(m.receptacle_type()).value_or(0)}};
    }
  }
  out["by_receptacle_type"] = by_type;
  planning::LabelModel labels;
  if (labels.FromProto(policy.perception(), &why)) {
    out["labels"] = {{"checks", labels.checks()}, {"gone_rate", labels.GoneRate("").value_or(0)}, {"truths", labels.truths()}};
  }
  return out;
}

// The rollouts the trainer hands this stack's robot, followed until `n` of them count as the
// trainer counts them: one given up before its verdict (its worker lost, its record incomplete)
// comes again under a new id and is not a rollout; a verdict that came anyway for one a retry
// replaced (EpisodeAssignment::retry_of) does not count either. `round` tags each; false with a
// line on stderr when the trainer handed nothing out in time.
struct Rollout {
  std::string episode, retry_of;
  uint64_t home_seed = 0;
  bool success = false;
  double seconds = 0;
  int round = 0;
  bool stale = false;  // ran an older policy than the one it was handed out for
};
bool FollowRollouts(Stack* stack, size_t n, int round, std::vector<Rollout>* counted) {
  using namespace std::chrono_literals;
  size_t in_round = 0;
  for (const auto& r : *counted) in_round += r.round == round;
  while (in_round < n && !ShutdownRequested()) {
    auto next = stack->FollowNext(60s);
    if (!next) {
      std::fprintf(stderr, "bench train: the trainer handed out no episode within 60 s\n");
      return false;
    }
    const EpisodeResult& r = *next;
    for (auto it = counted->begin(); it != counted->end(); ++it) {
      if (!RetryReplaces(r, it->episode, it->retry_of)) continue;
      in_round -= it->round == round;
      counted->erase(it);
      break;
    }
    if (std::string why_not; !CountsAsRollout(r, &why_not)) continue;
    if (!r.finished) {
      std::fprintf(stderr, "bench train: %s\n", r.error.c_str());
      return false;
    }
    counted->push_back({r.episode_id, r.retry_of, r.home_seed, r.outcome.success(), r.seconds, round,
                        r.policy_version < r.assigned_policy_version});
    ++in_round;
  }
  return in_round >= n;
}

// K rounds of rollouts with the trainer learning; then each round's model on held-out homes.
// The trainer process draws the rollouts from its pool (`sampling`, DDAFT's temperature, at most
// rounds x round_episodes) and hands them out, as in `mnemo run --learn`; the bench only follows
// them and keeps each version the trainer publishes after a round. `final_model`: the last
// round's model file, kept for the caller (who removes it). `initial_db`: a feedback database the
// trainer starts from (demonstrations); its version 1 is evaluated first, as round 0.
nlohmann::json TrainWith(const Options& o, const std::string& sampling, uint64_t tfirst, uint64_t tlast, uint64_t efirst,
                         uint64_t elast, std::vector<Eval>* evals, std::string* final_model, bool* ok,
                         const std::string& initial_db = "", const std::string& label = "") {
  std::set<uint64_t> pool;  // the homes the trainer's pool holds (those with a task)
  for (uint64_t s = tfirst; s <= tlast; ++s) {
    world::Task t;
    if (TaskForHome(s, &t)) pool.insert(s);
  }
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
  so.trainer_assigns = true;
  so.first_seed = tfirst;
  so.last_seed = tlast;
  so.sampling = sampling;
  so.temperature = o.temperature;
  so.max_rollouts = static_cast<uint32_t>(o.rounds * o.round_episodes);
  so.rng_seed = sampling == "ddaft" ? 11 : 12;
  if (!initial_db.empty()) so.service_overrides.push_back("trainer.initial_records=" + initial_db);
  const std::string name = label.empty() ? sampling : label;
  std::string error;
  auto stack = Stack::Start(so, &error);
  if (!stack) {
    std::fprintf(stderr, "bench train: %s\n", error.c_str());
    *ok = false;
    return nullptr;
  }
  struct Version {
    int round;
    uint32_t version;
    records::LikelihoodModel proto;
    size_t counts;
    std::string file;
  };
  std::vector<Version> versions;
  std::vector<Rollout> rollouts;
  const uint32_t offset = initial_db.empty() ? 0 : 1;  // the demonstrations' version comes first
  for (int k = initial_db.empty() ? 1 : 0; k <= o.rounds && *ok && !ShutdownRequested(); ++k) {
    if (k > 0 && !FollowRollouts(stack.get(), static_cast<size_t>(o.round_episodes), k, &rollouts)) {
      *ok = false;
      break;
    }
    // The trainer refits after every round_episodes records: this round's version.
    const auto policy = stack->WaitForPolicy(static_cast<uint32_t>(k) + offset, std::chrono::seconds(20));
    if (!policy) {
      std::fprintf(stderr, "bench train: the trainer published no version %u\n", static_cast<uint32_t>(k) + offset);
      *ok = false;
      break;
    }
    Version v{k, policy->version(), {}, 0, ""};
    planning::LearnedLikelihood model;
    std::string why;
    if (!v.proto.ParseFromArray(policy->payload().data(), static_cast<int>(policy->payload().size())) ||
        !model.FromProto(v.proto, &why)) {
      std::fprintf(stderr, "bench train: version %u does not parse: %s\n", v.version, why.c_str());
      *ok = false;
      break;
    }
    v.counts = model.size();
    // The policy as published, its step-success model included.
    v.file = WriteModelFile(v.proto, &why);
    if (v.file.empty()) {
      *ok = false;
      break;
    }
    std::fprintf(stderr, "bench train [%s] round %d: %zu rollouts handed out by the trainer, version %u (%zu counts)\n",
                 name.c_str(), k, rollouts.size(), v.version, v.counts);
    versions.push_back(std::move(v));
  }
  const nlohmann::json pipeline = PipelineFigures(*stack);
  *ok = stack->Stop() == 0 && *ok;
  for (const char* suffix : {"", "-wal", "-shm"}) unlink((so.feedback_db + suffix).c_str());
  rmdir(dir);
  // Each version on the held-out homes, by a stack without a trainer (after training: the two
  // never share the machine's cores).
  nlohmann::json rounds = nlohmann::json::array();
  double rollout_seconds = 0;
  for (const auto& r : rollouts) rollout_seconds += r.seconds;
  for (size_t i = 0; i < versions.size(); ++i) {
    const Version& v = versions[i];
    if (*ok) {
      std::fprintf(stderr, "bench train [%s] round %d: evaluating version %u\n", name.c_str(), v.round, v.version);
      evals->push_back(Evaluate(o, v.file, efirst, elast, ok));
    }
    if (!*ok || i + 1 < versions.size()) {
      unlink(v.file.c_str());
    } else {
      if (!final_model->empty()) unlink(final_model->c_str());
      *final_model = v.file;
    }
    if (!*ok) continue;
    std::vector<double> train_success;
    std::set<uint64_t> solved;
    size_t done = 0;
    for (const auto& r : rollouts) {
      if (r.round > v.round) continue;
      ++done;
      if (r.success) solved.insert(r.home_seed);
      if (r.round == v.round) train_success.push_back(r.success);
    }
    rounds.push_back({{"round", v.round}, {"rollouts", done}, {"policy_version", v.version}, {"model_counts", v.counts},
                      {"step_model", StepModelJson(v.proto)}, {"perception_model", PerceptionJson(v.proto)}, {"train_success_this_round", MeanWithCi(train_success)},
                      {"training_episodes_never_solved", pool.size() - solved.size()}, {"held_out", evals->back().json}});
  }
  const auto stale = std::count_if(rollouts.begin(), rollouts.end(), [](const Rollout& r) { return r.stale; });
  return {{"rounds", rounds}, {"episodes_handed_out_by", "trainer (" + sampling + " sampling)"},
          {"stale_policy_rollouts", stale}, {"pipeline", pipeline},
          {"rollouts_per_minute", rollout_seconds > 0 ? 60.0 * static_cast<double>(rollouts.size()) / rollout_seconds : 0.0}};
}

// Demonstrations (the EPM paper's recipe): every training home once with the demonstrator planner
// (the oracle search: it reads the privileged ground truth for where to look, and nothing else),
// perception and memory in the loop, into the feedback database `db`. The trainer hands the homes
// out, each once, in order (as `mnemo run` does); it learns nothing here (no --learn).
nlohmann::json Demonstrate(const Options& o, uint64_t tfirst, uint64_t tlast, const std::string& db, bool* ok) {
  size_t homes = 0;
  for (uint64_t seed = tfirst; seed <= tlast; ++seed) {
    world::Task task;
    homes += TaskForHome(seed, &task);
  }
  StackOptions so;
  so.detector = o.detector;
  so.echo_services = o.verbose;
  so.feedback_db = db;
  so.trainer_assigns = true;
  so.first_seed = tfirst;
  so.last_seed = tlast;
  so.service_overrides = {"planner.demonstrator=true"};
  std::string error;
  auto stack = Stack::Start(so, &error);
  if (!stack) {
    std::fprintf(stderr, "bench train: %s\n", error.c_str());
    *ok = false;
    return nullptr;
  }
  std::vector<Rollout> rollouts;
  *ok = FollowRollouts(stack.get(), homes, 0, &rollouts) && *ok;
  *ok = stack->Stop() == 0 && *ok;
  std::vector<double> success;
  for (const auto& r : rollouts) success.push_back(r.success);
  return {{"episodes", success.size()}, {"success_rate", MeanWithCi(success)}};
}

// "All the X" homes only: the stopping model against exhaustive search with the same likelihoods,
// paired per home. The target: percent complete >= 0.9 at no more travel than exhaustive.
nlohmann::json AllStopSummary(const Eval& stopping, const Eval& exhaustive) {
  std::vector<double> sc, ec, st, et, saved;
  nlohmann::json per_home = nlohmann::json::array();
  std::map<uint64_t, size_t> in_exhaustive;
  for (size_t j = 0; j < exhaustive.seed.size(); ++j) in_exhaustive[exhaustive.seed[j]] = j;
  for (size_t i = 0; i < stopping.seed.size(); ++i) {
    const auto j = in_exhaustive.find(stopping.seed[i]);
    if (!stopping.all_task[i] || j == in_exhaustive.end()) continue;
    sc.push_back(stopping.complete_by_home[i]);
    ec.push_back(exhaustive.complete_by_home[j->second]);
    st.push_back(stopping.travel_by_home[i]);
    et.push_back(exhaustive.travel_by_home[j->second]);
    saved.push_back(et.back() - st.back());
    per_home.push_back({stopping.seed[i], sc.back(), ec.back(), st.back(), et.back()});
  }
  return {{"homes", sc.size()},
          {"stopping_model", {{"percent_complete", MeanWithCi(sc)}, {"search_cost_travel_m", MeanWithCi(st)}}},
          {"exhaustive", {{"percent_complete", MeanWithCi(ec)}, {"search_cost_travel_m", MeanWithCi(et)}}},
          {"travel_saved_m", MeanWithCi(saved)},
          {"per_home", {{"columns", {"seed", "percent_complete", "exhaustive_percent_complete", "travel_m", "exhaustive_travel_m"}},
                        {"rows", per_home}}}};
}

// The step-success model against the same policy without it, paired per held-out home: the
// share of failed steps it avoids (1 - with / without, 95% bootstrap interval over homes), and
// what that did to success and travel.
nlohmann::json StepModelSummary(const Eval& with, const Eval& without) {
  const size_t n = with.failed_by_home.size();
  if (n == 0 || without.failed_by_home.size() != n) return nullptr;
  auto share = [&](const std::vector<size_t>& idx) {
    double w = 0, wo = 0;
    for (size_t i : idx) {
      w += with.failed_by_home[i];
      wo += without.failed_by_home[i];
    }
    return wo > 0 ? std::optional<double>(1.0 - w / wo) : std::nullopt;
  };
  std::vector<double> success_gain(n);
  nlohmann::json rows = nlohmann::json::array();
  for (size_t i = 0; i < n; ++i) {
    success_gain[i] = with.complete_by_home[i] - without.complete_by_home[i];
    rows.push_back({with.seed[i], with.failed_by_home[i], without.failed_by_home[i], with.complete_by_home[i],
                    without.complete_by_home[i]});
  }
  return {{"failed_steps_per_episode", {{"with", MeanWithCi(with.failed_by_home)}, {"without", MeanWithCi(without.failed_by_home)}}},
          {"fewer_failed_steps_share", PairedShare(n, 0x57e9, share)},
          {"success_rate", {{"with", with.success}, {"without", without.success}}},
          {"percent_complete_gain", MeanWithCi(success_gain)},
          {"travel_saved_m", TravelSaved(without, with)},
          {"per_home", {{"columns", {"seed", "failed_steps", "failed_steps_without", "percent_complete", "percent_complete_without"}},
                        {"rows", rows}}}};
}

// The stopping model against exhaustive search with the same likelihoods (`model`, named
// `name`): the held-out "all the X" homes searched exhaustively, and with each
// --all-instance-values value, against `stopping` (the model's own evaluation).
nlohmann::json AllStopComparison(const Options& o, const std::string& model, const std::string& name, const Eval& stopping,
                                 uint64_t efirst, uint64_t elast, bool* ok) {
  std::fprintf(stderr, "bench train: held-out homes with the %s model, all-the-X searched exhaustively\n", name.c_str());
  const Eval exhaustive = Evaluate(o, model, efirst, elast, ok, {"planner.all_search_stop=exhaustive"}, true);
  nlohmann::json all_stop = AllStopSummary(stopping, exhaustive);
  all_stop["model"] = name;
  nlohmann::json sweep = nlohmann::json::array();
  for (double v : o.all_values) {
    if (!*ok) break;
    std::fprintf(stderr, "bench train: all-the-X homes, all_instance_value_m %g\n", v);
    const Eval e = Evaluate(o, model, efirst, elast, ok, {"planner.all_instance_value_m=" + std::to_string(v)}, true);
    sweep.push_back(AllStopSummary(e, exhaustive));
    sweep.back()["all_instance_value_m"] = v;
  }
  if (!o.all_values.empty()) all_stop["value_sweep"] = sweep;
  return all_stop;
}

// EPM Table 3 on our data: zero-shot (no model: uniform likelihoods, no step model) <=
// demonstrations <= demonstrations + DDAFT, by held-out success (percent complete beside), with
// each step's paired per-home difference.
nlohmann::json Table3(const Eval& uniform, const Eval& demo, const Eval& tuned) {
  auto row = [](const Eval& e) { return nlohmann::json{{"success_rate", e.json["success_rate"]}, {"percent_complete", e.json["percent_complete"]},
                                                       {"search_cost_travel_m", e.json["search_cost_travel_m"]}}; };
  return {{"zero_shot", row(uniform)}, {"demonstrations", row(demo)}, {"demonstrations_ddaft", row(tuned)},
          {"holds", uniform.success <= demo.success && demo.success <= tuned.success},
          {"holds_on_percent_complete", uniform.complete <= demo.complete && demo.complete <= tuned.complete},
          {"holds_on_search_cost", uniform.travel >= demo.travel && demo.travel >= tuned.travel},
          {"paired_success_difference", {{"demonstrations_minus_zero_shot", PairedSuccess(uniform, demo)},
                                         {"demonstrations_ddaft_minus_demonstrations", PairedSuccess(demo, tuned)}}},
          {"failures", {{"zero_shot", uniform.json["failures"]}, {"demonstrations", demo.json["failures"]},
                        {"demonstrations_ddaft", tuned.json["failures"]}}},
          {"note", "held-out success; zero-shot is the uniform baseline above (no learned model). failures: why "
                   "the failed homes failed, from the simulator's truth: missed_where_searched (a goal object "
                   "left undone was on a receptacle the robot stood at), not_searched (every one left undone "
                   "was where it never stood), budget (the planner's step or failure budget ran out)"}};
}

// The targets' figures: the share of the cost gap uniform -> privileged that experience closed,
// every trained arm's final success against zero-shot (the best of them the target's arm), and
// how many rollouts DDAFT needed to reach uniform sampling's final held-out success.
nlohmann::json Summarize(const Options& o, const Eval& uniform, const Eval& counted,
                         const std::map<std::string, std::vector<Eval>>& evals) {
  nlohmann::json summary;
  const double gap = uniform.travel - counted.travel;
  for (const auto& [s, e] : evals) {
    if (e.empty()) continue;
    // No gap on these homes (privileged no cheaper than uniform): nothing to close, no share.
    summary[s]["gap_closed_share"] = gap > 0 ? nlohmann::json((uniform.travel - e.back().travel) / gap) : nlohmann::json(nullptr);
    summary[s]["gap_closed_paired"] = GapClosed(uniform, counted, e.back());
    summary[s]["held_out_travel_m_final"] = e.back().travel;
  }
  // Every trained arm's final version against zero-shot (uniform likelihoods, no step model),
  // paired per home. The target's arm is the best of them, chosen on these same homes: with three
  // arms that flatters the best a little, so its interval must also exclude no gain.
  std::string best;
  for (const auto& [s, e] : evals) {
    if (e.empty()) continue;
    summary[s]["success_minus_zero_shot"] = PairedSuccess(uniform, e.back());
    summary[s]["held_out_success_final"] = e.back().success;
    if (best.empty() || e.back().success > evals.at(best).back().success) best = s;
  }
  if (!best.empty()) summary["best_trained_arm"] = best;
  if (evals.count("ddaft") && evals.count("uniform") && !evals.at("uniform").empty() && !evals.at("ddaft").empty()) {
    const auto& ddaft = evals.at("ddaft");
    const double target = evals.at("uniform").back().success;
    int needed = -1;
    for (size_t k = 0; k < ddaft.size(); ++k) {
      if (ddaft[k].success >= target) {
        needed = static_cast<int>(k + 1) * o.round_episodes;
        break;
      }
    }
    summary["ddaft_rollouts_to_uniform_final_success"] = needed;
    summary["uniform_rollouts"] = o.rounds * o.round_episodes;
    summary["ddaft_minus_uniform_final"] = PairedSuccess(evals.at("uniform").back(), ddaft.back());
  }
  summary["held_out_travel_m"] = {{"uniform", uniform.travel}, {"privileged_count", counted.travel}};
  summary["privileged_travel_saved_vs_uniform_m"] = TravelSaved(uniform, counted);
  summary["note"] = "gap_closed_share: (uniform - learned) / (uniform - privileged) held-out travel (null when privileged "
                    "is not cheaper); gap_closed_paired: the same with a 95% bootstrap interval over the held-out homes, "
                    "resampled jointly for the three policies, and the metres saved per home against uniform";
  return summary;
}

// The rows of the README's table, each target judged from its interval where it has one.
// `out` holds each training run's JSON, `summary` what Summarize() made of them.
// How much lower a paired held-out figure may be and still count as "not lower" (about two of
// 120 homes' success; two points of percent complete).
constexpr double kNonInferiority = 0.02;

BenchResults Targets(const nlohmann::json& out, const nlohmann::json& summary, const Eval& uniform,
                     const std::map<std::string, std::vector<Eval>>& evals) {
  const nlohmann::json& table3 = summary["epm_table3_ordering"];
  const nlohmann::json& all_stop = summary["all_the_x_stopping_vs_exhaustive"];
  const nlohmann::json& step_model = summary["step_model_vs_without"];
  BenchResults results;
  static const std::map<std::string, std::string> kArmName = {{"ddaft", "DDAFT, untrained start"},
                                                              {"uniform", "uniform sampling, untrained start"},
                                                              {"demonstrations_ddaft", "demonstrations + DDAFT"}};
  const std::string best = summary.value("best_trained_arm", std::string());
  if (!best.empty()) {
    const auto& d = summary[best]["success_minus_zero_shot"];
    results.GainOf("success, best trained arm (" + kArmName.at(best) + ") minus zero-shot, paired", d["mean"].get<double>(),
                   0.06, CiOf(d));
    for (const auto& [arm, name] : kArmName) {
      if (arm == best || !summary.contains(arm) || !summary[arm].contains("success_minus_zero_shot")) continue;
      const auto& o2 = summary[arm]["success_minus_zero_shot"];
      results.Reported("success, " + name + " minus zero-shot, paired", o2["mean"].get<double>(), CiOf(o2));
    }
  }
  for (const auto& [arm, name] : kArmName) {
    if (!summary.contains(arm) || !summary[arm]["gap_closed_paired"].is_object()) continue;
    const auto& g = summary[arm]["gap_closed_paired"];
    results.Reported("travel gap uniform -> privileged closed, " + name, g["share"].get<double>(), CiOf(g));
  }
  if (summary.contains("ddaft_minus_uniform_final")) {
    // DDAFT's claim is sample efficiency, and it means something only where uniform sampling
    // itself learned. Both comparisons are judged on their paired intervals, not on the point
    // estimates: uniform's gain over zero-shot >= 0.04 with its interval above 0 (as GainOf), and
    // DDAFT not worse than uniform (the mean >= 0, the lower end within kNonInferiority).
    const double zero = uniform.success, ddaft = evals.at("ddaft").back().success, uni = evals.at("uniform").back().success;
    const int needed = summary["ddaft_rollouts_to_uniform_final_success"].get<int>();
    const int budget = summary["uniform_rollouts"].get<int>();
    const auto& gain = summary["uniform"]["success_minus_zero_shot"];
    const auto& diff = summary["ddaft_minus_uniform_final"];
    const bool uniform_learned = gain["mean"].get<double>() >= 0.04 && CiOf(gain).lo > 0;
    const bool not_worse = diff["mean"].get<double>() >= 0 && CiOf(diff).lo >= -kNonInferiority;
    char measured[96];
    std::snprintf(measured, sizeof(measured), "%.3f vs %.3f (zero-shot %.3f), after %s/%d", ddaft, uni, zero,
                  needed < 0 ? "-" : std::to_string(needed).c_str(), budget);
    results.Judged("held-out success, DDAFT vs uniform sampling; rollouts to uniform's final", measured,
                   "DDAFT >= uniform, after <= 70%, uniform >= zero-shot + 0.04 (paired intervals)",
                   uniform_learned && not_worse && needed >= 0 && needed <= 0.7 * budget);
  }
  if (all_stop.is_object()) {
    const auto& pc = all_stop["stopping_model"]["percent_complete"];
    results.AtLeast("\"all the X\" percent complete", pc["mean"].get<double>(), 0.93, CiOf(pc));
    const auto& saved = all_stop["travel_saved_m"];
    results.AtLeast("\"all the X\" travel saved against exhaustive search", saved["mean"].get<double>(), 0.0, CiOf(saved), " m");
  }
  if (step_model.is_object() && step_model["fewer_failed_steps_share"].is_object()) {
    const auto& f = step_model["fewer_failed_steps_share"];
    results.AtLeast("failed steps avoided by the step model", f["share"].get<double>(), 0.3, CiOf(f));
    // "Not lower" as a non-inferiority bound: the paired interval's lower end within
    // kNonInferiority of no change (an interval whole above 0 would ask the model to raise
    // completeness, which it does not claim).
    const auto& g = step_model["percent_complete_gain"];
    results.AtLeast("percent complete with the step model minus without, paired", g["mean"].get<double>(), -kNonInferiority,
                    CiOf(g));
  }
  if (table3.is_object()) {
    auto mean = [&](const char* arm) { return table3[arm]["success_rate"]["mean"].get<double>(); };
    const auto& d = table3["paired_success_difference"];
    const Interval first = CiOf(d["demonstrations_minus_zero_shot"]), second = CiOf(d["demonstrations_ddaft_minus_demonstrations"]);
    char measured[96];
    std::snprintf(measured, sizeof(measured), "%.2f < %.2f < %.2f", mean("zero_shot"), mean("demonstrations"),
                  mean("demonstrations_ddaft"));
    results.Judged("EPM Table 3: success zero-shot < demonstrations < + DDAFT", measured,
                   "both paired differences' intervals > 0", first.lo > 0 && second.lo > 0);
  }
  // The training runs' pipeline: every rollout on the policy it was handed out for, no frame lost.
  int64_t stale = 0, lost = 0;
  for (const char* arm : {"ddaft", "uniform", "demonstrations_ddaft"}) {
    if (!out.contains(arm) || !out[arm].is_object()) continue;
    stale += out[arm]["stale_policy_rollouts"].get<int64_t>();
    lost += out[arm]["pipeline"]["frames_lost"].get<int64_t>();
  }
  results.AtMost("stale-policy rollouts, all training runs", static_cast<double>(stale), 0);
  results.AtMost("frames lost, all training runs", static_cast<double>(lost), 0);
  return results;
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
  const std::string privileged = WriteModelFile(TrainFromHomes(pfirst, plast, &obs, /*instances=*/true), &error);
  if (!ok || privileged.empty()) return 1;
  std::fprintf(stderr, "bench train: held-out homes with privileged-count likelihoods\n");
  const Eval counted = Evaluate(o, privileged, efirst, elast, &ok);
  unlink(privileged.c_str());
  out["held_out_baselines"] = {{"uniform", uniform.json}, {"privileged_count", counted.json}};
  std::map<std::string, std::vector<Eval>> evals;
  std::map<std::string, std::string> final_models;
  auto remove_models = [&] {
    for (const auto& [s, f] : final_models)
      if (!f.empty()) unlink(f.c_str());
  };
  for (const auto& s : o.samplers) {
    out[s] = TrainWith(o, s, tfirst, tlast, efirst, elast, &evals[s], &final_models[s], &ok);
    if (!ok) {
      remove_models();
      return 1;
    }
  }
  // From demonstrations: the trainer starts from the demonstrated homes' records (its version 1,
  // evaluated as round 0), then DDAFT rounds at the same budget.
  nlohmann::json table3 = nullptr;
  if (o.demonstrations && ok) {
    char dir[] = "/tmp/mnemo-bench-demos-XXXXXX";
    if (!mkdtemp(dir)) {
      remove_models();
      return 1;
    }
    const std::string db = std::string(dir) + "/demonstrations.db";
    std::fprintf(stderr, "bench train: demonstrating the training homes\n");
    out["demonstrations"] = Demonstrate(o, tfirst, tlast, db, &ok);
    const std::string arm = "demonstrations_ddaft";
    if (ok) out[arm] = TrainWith(o, "ddaft", tfirst, tlast, efirst, elast, &evals[arm], &final_models[arm], &ok, db,
                                 "demonstrations+ddaft");
    for (const char* suffix : {"", "-wal", "-shm"}) unlink((db + suffix).c_str());
    rmdir(dir);
    if (ok && evals[arm].size() >= 2) table3 = Table3(uniform, evals[arm].front(), evals[arm].back());
  }
  // The stopping model's baseline: the first sampler's final model with "all" goals searched
  // exhaustively, on the same held-out homes.
  nlohmann::json all_stop = nullptr;
  if (const auto& s = o.samplers.front(); !evals[s].empty() && !final_models[s].empty()) {
    all_stop = AllStopComparison(o, final_models[s], s + " final", evals[s].back(), efirst, elast, &ok);
  }
  // The step-success model's baseline: the same final policy with the planner ignoring it.
  nlohmann::json step_model = nullptr;
  if (const auto& s = o.samplers.front(); ok && !evals[s].empty() && !final_models[s].empty()) {
    std::fprintf(stderr, "bench train: held-out homes with the %s model, no step-success model\n", s.c_str());
    const Eval without = Evaluate(o, final_models[s], efirst, elast, &ok, {"planner.step_model=false"});
    step_model = StepModelSummary(evals[s].back(), without);
    if (!step_model.is_null()) step_model["model"] = s + " final";
  }
  remove_models();
  if (!ok) return 1;
  nlohmann::json summary = Summarize(o, uniform, counted, evals);
  summary["all_the_x_stopping_vs_exhaustive"] = all_stop;
  summary["step_model_vs_without"] = step_model;
  summary["epm_table3_ordering"] = table3;
  out["summary"] = summary;
  const BenchResults results = Targets(out, summary, uniform, evals);
  PrintBenchJson(out, results);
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
  cmd->add_option("--all-instance-values", o->all_values,
                  "also run the final model's all-the-X homes with these planner all_instance_value_m (comma-separated)")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--verbose", o->verbose, "echo the services' log lines");
  cmd->add_flag("!--no-demonstrations", o->demonstrations, "skip the run from demonstrations (EPM Table 3's ordering)");
  cmd->callback([o, exit_code] { *exit_code = Main(*o); });
}

}  // namespace mnemo::tools
