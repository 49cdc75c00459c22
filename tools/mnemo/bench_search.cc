#include "bench_search.h"

#include <cstdio>
#include <iostream>
#include <set>

#include "bench_llm.h"
#include "bench_util.h"
#include "training_homes.h"
#include "planning/likelihood.h"
#include "planning/llm_likelihood.h"
#include "planning/object_search.h"
#include "planning/receptacle_map.h"
#include "world/home.h"
#include "world/rng.h"

namespace mnemo::tools {
namespace {

struct Options {
  std::string seeds = "0-199";
  std::string train_seeds = "10000-10199";
  double search_cost = 0.5;  // metres-equivalent per receptacle searched (look, open)
  int nearest = 8, most_likely = 8;
  LlmBenchOptions llm;
};

struct StrategyResult {
  std::vector<double> cost, travel, searches;
  std::vector<double> decision_ms;
  int decisions = 0;
};

struct Variant {
  std::string name;
  planning::SearchStrategy strategy;
  const planning::LikelihoodProvider* likelihood;
};

// One home searched by `variant` from the start until it finds a receptacle holding `target`
// (`truth`: those that do), its travel, searches and cost added to `r`.
void SearchHome(const Variant& variant, const planning::ReceptacleMap& map, const std::vector<double>& from_start,
                const std::vector<int>& truth, const std::string& target, const Options& o,
                const planning::SearchPolicyOptions& po, StrategyResult* r) {
  std::set<int> searched;
  int at = -1;  // -1: the start
  double travel = 0;
  int n = 0;
  for (;;) {
    std::vector<planning::Receptacle> unsearched;
    for (int i = 0; i < map.size(); ++i) {
      if (!map.reachable(i) || searched.count(i)) continue;
      const auto& ri = map.receptacles()[i];
      unsearched.push_back({i, variant.likelihood->P(ri.room_type, ri.type, target), o.search_cost,
                            at < 0 ? from_start[i] : map.Between(at, i)});
    }
    int next = -1;
    ++r->decisions;
    r->decision_ms.push_back(TimeMs([&] {
      next = planning::NextReceptacle(variant.strategy, unsearched, [&](int a, int b) { return map.Between(a, b); }, truth, po);
    }));
    if (next < 0) break;  // everything searched (cannot happen: truth is reachable)
    travel += at < 0 ? from_start[next] : map.Between(at, next);
    at = next;
    searched.insert(next);
    ++n;
    if (std::find(truth.begin(), truth.end(), next) != truth.end()) break;
  }
  r->travel.push_back(travel);
  r->searches.push_back(n);
  r->cost.push_back(travel + n * o.search_cost);
}

// `a`'s cost minus `b`'s, paired per home (metres), with its 95% interval.
nlohmann::json PairedCost(std::map<std::string, StrategyResult>& results, const std::string& a, const std::string& b) {
  std::vector<double> d;
  const auto& x = results[a].cost;
  const auto& y = results[b].cost;
  for (size_t k = 0; k < x.size() && k < y.size(); ++k) d.push_back(x[k] - y[k]);
  return MeanWithCi(d);
}

double MeanOf(const std::vector<double>& v) { return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }

// Each strategy's mean cost (with its interval), travel, searches and decision time.
nlohmann::json StrategiesJson(const std::map<std::string, StrategyResult>& results) {
  nlohmann::json per = nlohmann::json::object();
  for (const auto& [name, r] : results) {
    per[name] = {{"mean_cost_m", MeanOf(r.cost)}, {"cost_m", MeanWithCi(r.cost)}, {"mean_travel_m", MeanOf(r.travel)},
                 {"mean_searches", MeanOf(r.searches)}, {"decision_ms", Summary(r.decision_ms)}};
  }
  return per;
}

int Run(const Options& o) {
  uint64_t first, last, tfirst, tlast;
  if (!ParseSeedRange(o.seeds, &first, &last) || !ParseSeedRange(o.train_seeds, &tfirst, &tlast) ||
      (tfirst <= last && first <= tlast) || o.nearest < 0 || o.most_likely < 0 || o.nearest + o.most_likely > 20) {
    std::fprintf(stderr, "bench search: --seeds and --train-seeds must be disjoint A-B ranges; nearest + likely <= 20\n");
    return 2;
  }
  size_t train_obs = 0;
  planning::LearnedLikelihood model;
  const double train_ms = TimeMs([&] { model = TrainFromHomes(tfirst, tlast, &train_obs); });
  std::vector<Variant> variants;
  for (auto st : {planning::SearchStrategy::kMyopicOptimistic, planning::SearchStrategy::kMyopicLearned,
                  planning::SearchStrategy::kLsp, planning::SearchStrategy::kOracle}) {
    variants.push_back({planning::StrategyName(st), st, &model});
  }
  // With a model server: LLM-LSP, lsp on the model's likelihoods (the learned model answers where
  // the model cannot), beside lsp on the learned ones, on the same homes.
  std::shared_ptr<llm::ChatClient> client;
  std::shared_ptr<planning::LlmLikelihood::Shared> llm_shared;
  std::unique_ptr<planning::LlmLikelihood> llm_likelihood;
  if (o.llm.enabled()) {
    std::string error;
    client = MakeLlmClient(o.llm, &error);
    if (!client) {
      std::fprintf(stderr, "bench search: %s\n", error.c_str());
      return 2;
    }
    llm_shared = planning::LlmLikelihood::MakeShared(client, {});
    llm_likelihood = std::make_unique<planning::LlmLikelihood>(
        llm_shared, std::shared_ptr<const planning::LikelihoodProvider>(&model, [](const planning::LikelihoodProvider*) {}));
    variants.push_back({"lsp-llm", planning::SearchStrategy::kLsp, llm_likelihood.get()});
  } else {
    std::fprintf(stderr, "bench search: no --llm-endpoint given: the model's rows are left out\n");
  }
  std::map<std::string, StrategyResult> results;
  std::vector<double> map_ms;
  int episodes = 0;
  planning::SearchPolicyOptions po;
  po.nearest = o.nearest;
  po.most_likely = o.most_likely;
  for (uint64_t s = first; s <= last; ++s) {
    const world::Home h = world::GenerateHome(s);
    if (h.objects.empty()) continue;
    world::Rng rng(s * 7919 + 1);
    const std::string target = h.objects[rng.Index(h.objects.size())].type;
    std::unique_ptr<planning::ReceptacleMap> map;
    map_ms.push_back(TimeMs([&] { map = std::make_unique<planning::ReceptacleMap>(ReceptacleMapOf(h)); }));
    std::vector<int> truth;
    for (size_t ob = 0; ob < h.objects.size(); ++ob) {
      if (h.objects[ob].type == target && map->reachable(h.initial[ob].furniture)) truth.push_back(h.initial[ob].furniture);
    }
    if (truth.empty()) continue;
    ++episodes;
    const std::vector<double> from_start = map->FromPoint(h.start);
    for (const auto& variant : variants) {
      SearchHome(variant, *map, from_start, truth, target, o, po, &results[variant.name]);
    }
  }
  const nlohmann::json per = StrategiesJson(results);
  // Paired per-home differences (lsp minus a baseline, metres): negative means lsp is cheaper.
  auto paired = [&](const std::string& base) { return PairedCost(results, "lsp", base); };
  const double lsp = MeanOf(results["lsp"].cost), opt = MeanOf(results["myopic-optimistic"].cost),
               ml = MeanOf(results["myopic-learned"].cost);
  const double red_opt = opt > 0 ? 1 - lsp / opt : 0, red_ml = ml > 0 ? 1 - lsp / ml : 0;
  const double p50 = Percentile(results["lsp"].decision_ms, 0.5);
  nlohmann::json out = {
      {"benchmark", "search"},
      {"config", {{"seeds", o.seeds}, {"train_seeds", o.train_seeds}, {"search_cost_m", o.search_cost},
                  {"candidates", {{"nearest", o.nearest}, {"most_likely", o.most_likely}}},
                  {"likelihood", "learned (Beta-Bernoulli with back-off), same for both learned planners"}}},
      {"episodes", episodes},
      {"training", {{"homes", tlast - tfirst + 1}, {"observations", train_obs}, {"ms", train_ms}, {"model_entries", model.size()}}},
      {"receptacle_map_ms", Summary(map_ms)},
      {"strategies", per},
      {"lsp_reduction_vs_optimistic", red_opt},
      {"lsp_reduction_vs_myopic_learned", red_ml},
      {"paired_cost_difference_m", {{"lsp_minus_optimistic", paired("myopic-optimistic")},
                                    {"lsp_minus_myopic_learned", paired("myopic-learned")}}},
      {"paper_reference_different_data", {{"lsp_m", 11.7}, {"optimistic_m", 16.1}, {"myopic_learned_m", 16.8},
                                          {"reduction_vs_optimistic", 0.271}, {"reduction_vs_myopic_learned", 0.303}}},
  };
  BenchResults targets;
  targets.AtLeast("lsp's cost saved against myopic-optimistic", red_opt, 0.27);
  targets.AtLeast("lsp's cost saved against myopic-learned", red_ml, 0.10);
  targets.AtMost("decision time p50", p50, 10.0, std::nullopt, " ms");
  if (client) {
    // Decision time of lsp-llm includes the model's answers (each type triple asked once).
    out["llm"] = LlmModelJson(o.llm, client->stats(), results["lsp-llm"].decisions);
    out["llm"]["fallbacks_to_learned"] = llm_shared->fallbacks.load();
    out["llm"]["unparsable_answers"] = llm_shared->unparsable.load();
    out["llm"]["lsp_llm_minus_lsp_m"] = PairedCost(results, "lsp-llm", "lsp");
  } else {
    out["llm"] = NoLlmEndpoint();
  }
  PrintBenchJson(out, targets);
  return 0;
}

}  // namespace

void AddSearchBench(CLI::App& bench, int* exit_code) {
  auto o = std::make_shared<Options>();
  auto* cmd = bench.add_subcommand("search", "object search cost: lsp vs myopic baselines vs oracle");
  cmd->add_option("--seeds", o->seeds, "test homes, A-B")->capture_default_str();
  cmd->add_option("--train-seeds", o->train_seeds, "training homes for the likelihoods, A-B, disjoint")->capture_default_str();
  cmd->add_option("--search-cost", o->search_cost, "metres-equivalent per search")->capture_default_str();
  cmd->add_option("--nearest", o->nearest, "candidates by distance")->capture_default_str();
  cmd->add_option("--most-likely", o->most_likely, "candidates by likelihood")->capture_default_str();
  AddLlmBenchOptions(cmd, &o->llm);
  cmd->callback([o, exit_code] { *exit_code = Run(*o); });
}

}  // namespace mnemo::tools
