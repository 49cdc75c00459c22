#include "bench_memory.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <set>

#include <google/protobuf/text_format.h>

#include "bench_llm.h"
#include "bench_util.h"
#include "geometric_proposer.h"
#include "memory_config.h"
#include "perception_metrics.h"
#include "planning/likelihood.h"
#include "policy_learner.h"
#include "store/episode_store.h"
#include "sim_source.h"
#include "vlm_proposer.h"

namespace mnemo::tools {
namespace {

// This benchmark measures the memory core on tours (no planner, no DDS); the episodes users run
// are measured through the real services by `bench tasks`.
memory::FrameView ViewOf(const camera_source::SimFrame& f) {
  memory::FrameView view;
  view.width = f.image.width;
  view.height = f.image.height;
  view.fx = f.camera.fx;
  view.fy = f.camera.fy;
  view.cx = f.camera.cx;
  view.cy = f.camera.cy;
  view.depth = f.image.depth_mm.data();
  view.world_T_camera = f.world_T_camera;  // the localisation estimate, as the robot believes
  view.seq = f.seq;
  return view;
}

std::vector<memory::DetectionView> DetectionsOf(const camera_source::SimFrame& f) {
  std::vector<memory::DetectionView> dets;
  for (const auto& d : f.detections) dets.push_back({d.label, d.score, d.u_min, d.v_min, d.u_max, d.v_max, d.mask_value});
  return dets;
}

bool FeedFrame(const camera_source::SimFrame& f, memory::Memory* memory, memory::GeometricProposer* proposer,
               memory::FrameReport* report, std::string* error) {
  return proposer->ProcessFrame(memory, ViewOf(f), DetectionsOf(f), f.mask.data(), report, error);
}

std::vector<memory::Furniture> StaticFurniture(const world::Home& home) {
  std::vector<memory::Furniture> out;
  for (const auto& f : home.furniture) out.push_back({f.id, f.type, home.rooms[f.room].id, f.box, f.openable, false});
  return out;
}

struct Options {
  std::string seeds = "0-9";
  double person_rate = 0.05;
  int width = 320, height = 240;
  int synthetic_trials = 300;
  int min_sightings = 1;  // for the faulty detector
  std::string perception_db;    // feedback database to fit the label model from ("": no such arm)
  std::string save_perception;  // where to write the fitted model (text LikelihoodModel), "" nowhere
  LlmBenchOptions llm;
};

// Why nodes are wrong, summed over time steps (divide by the steps for a mean per frame): each
// unmatched entity (false positive) and each unmatched observable object (false negative) by the
// nearest cause the ground truth shows.
struct NodeErrors {
  // False positives: an observable object of another category within the match distance (a
  // confusion held), one of the same category that another entity matched (a duplicate), one of
  // the same category within 1 m (placed too far off), none of these (a phantom, or an object
  // the person moved away).
  long fp_wrong_label = 0, fp_duplicate = 0, fp_off = 0, fp_nothing_near = 0;
  // False negatives: never in any detection, detected only under other labels, held under
  // another category (an entity within the match distance), held too far off (same category
  // within 1 m), or not held at all (never added, or removed).
  long fn_never_detected = 0, fn_never_labelled_right = 0, fn_wrong_label = 0, fn_off = 0, fn_missing = 0;
  long entities = 0, observable = 0;
  // Per step, the F1 of a memory holding every observable object the detector has reported under
  // its own label and nothing else: what any tracker of these detections can reach.
  double ceiling_f1 = 0;
  int ceiling_steps = 0;
  double Ceiling() const { return ceiling_steps ? ceiling_f1 / ceiling_steps : 0; }
  void Add(const memory::Memory& m, const std::vector<memory::GroundTruthObject>& gt, const std::vector<int>& gt_index,
           const std::set<int>& detected, const std::set<int>& detected_right, double max_distance_m = 0.5);
  nlohmann::json Json(int steps) const;
};

void NodeErrors::Add(const memory::Memory& m, const std::vector<memory::GroundTruthObject>& gt,
                     const std::vector<int>& gt_index, const std::set<int>& detected,
                     const std::set<int>& detected_right, double max_distance_m) {
  memory::GraphMatch match;
  memory::ScoreGraph(m, gt, max_distance_m, &match);
  entities += static_cast<long>(match.entity_ids.size());
  observable += static_cast<long>(gt.size());
  std::vector<bool> pred_matched(match.entity_ids.size(), false);
  for (int j : match.gt_to_pred) {
    if (j >= 0) pred_matched[j] = true;
  }
  for (size_t j = 0; j < match.entity_ids.size(); ++j) {
    if (pred_matched[j]) continue;
    const memory::Entity& e = m.entities().at(match.entity_ids[j]);
    bool other = false, same_taken = false, same_near = false;
    for (size_t i = 0; i < gt.size(); ++i) {
      const double d = (gt[i].position - e.centroid).norm();
      if (d < max_distance_m && gt[i].type != e.category) other = true;
      if (d < max_distance_m && gt[i].type == e.category) same_taken = true;
      if (d < 1.0 && gt[i].type == e.category) same_near = true;
    }
    if (same_taken) ++fp_duplicate;
    else if (other) ++fp_wrong_label;
    else if (same_near) ++fp_off;
    else ++fp_nothing_near;
  }
  if (!gt.empty() || !match.entity_ids.empty()) {
    int reachable = 0;
    for (int obj : gt_index) reachable += detected_right.count(obj) > 0;
    const double recall = gt.empty() ? 1.0 : double(reachable) / gt.size();
    ceiling_f1 += memory::GraphScores::F1(1.0, recall);
    ++ceiling_steps;
  }
  for (size_t i = 0; i < gt.size(); ++i) {
    if (match.gt_to_pred[i] >= 0) continue;
    const int obj = gt_index[i];
    if (!detected.count(obj)) {
      ++fn_never_detected;
      continue;
    }
    if (!detected_right.count(obj)) {
      ++fn_never_labelled_right;
      continue;
    }
    bool other = false, same_near = false;
    for (const auto& [id, e] : m.entities()) {
      if (e.is_static) continue;
      const double d = (gt[i].position - e.centroid).norm();
      if (d < max_distance_m && e.category != gt[i].type) other = true;
      if (d < 1.0 && e.category == gt[i].type) same_near = true;
    }
    if (other) ++fn_wrong_label;
    else if (same_near) ++fn_off;
    else ++fn_missing;
  }
}

nlohmann::json NodeErrors::Json(int steps) const {
  const double n = std::max(1, steps);
  return {{"unit", "mean per time step"}, {"entities", entities / n}, {"observable_objects", observable / n},
          {"false_positives", {{"wrong_label", fp_wrong_label / n}, {"duplicate", fp_duplicate / n}, {"off_0p5_to_1m", fp_off / n},
                               {"nothing_near", fp_nothing_near / n}}},
          {"false_negatives", {{"never_detected", fn_never_detected / n}, {"never_labelled_right", fn_never_labelled_right / n},
                               {"held_under_another_label", fn_wrong_label / n}, {"off_0p5_to_1m", fn_off / n},
                               {"not_held", fn_missing / n}}}};
}

struct RunResult {
  memory::MetricsOverTime metrics;
  NodeErrors errors, naive_errors;
  memory::MetricsOverTime naive;  // the naive tracker on the same frames
  std::vector<double> update_ms;
  // Metres, at the end of each episode, over the same entities for every method: those whose
  // identity (the object most of their detections came from) is known. The matching does not
  // look at any estimated centroid.
  std::vector<double> err_refined, err_mean, err_median;
  // The same entities against where their objects are at the end, stale ones included.
  std::vector<double> err_refined_now, err_mean_now;
  int adds = 0, updates = 0, removes = 0, frames = 0;
  int frames_rejected = 0;  // the memory refused the proposer's batch: a bug, fails the bench
  int vlm_asked = 0, vlm_rejected = 0, vlm_failed = 0;  // with the vlm proposer
  std::vector<double> home_node_f1;  // per home, in the order run: what paired comparisons pair
};

// What the memory's logic is worth: every detection becomes or updates an entity by label and
// distance alone (nearest of its label within 0.5 m), no one-to-one assignment, no voting, no
// removal, a running mean of each view's plain point mean.
class NaiveTracker {
 public:
  explicit NaiveTracker(std::vector<memory::Furniture> furniture) : furniture_(std::move(furniture)) {}
  void Add(const camera_source::SimFrame& f) {
    const int w = f.image.width;
    for (const auto& d : f.detections) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int n = 0;
      for (int v = d.v_min; v <= d.v_max; ++v) {
        for (int u = d.u_min; u <= d.u_max; ++u) {
          const size_t i = static_cast<size_t>(v) * w + u;
          if (f.mask[i] != d.mask_value || f.image.depth_mm[i] == 0) continue;
          const double z = f.image.depth_mm[i] * 0.001;
          sum += f.world_T_camera * Eigen::Vector3d((u - f.camera.cx) * z / f.camera.fx, (v - f.camera.cy) * z / f.camera.fy, z);
          ++n;
        }
      }
      if (n < 5) continue;
      const Eigen::Vector3d c = sum / n;
      Item* best = nullptr;
      double bd = 0.5;
      for (auto& it : items_) {
        const double dd = (it.mean - c).norm();
        if (it.label == d.label && dd < bd) {
          bd = dd;
          best = &it;
        }
      }
      if (best) {
        best->mean = (best->mean * best->n + c) / (best->n + 1);
        ++best->n;
      } else {
        items_.push_back({d.label, c, 1});
      }
    }
  }
  /// As a Memory, for the same graph metrics.
  memory::Memory AsMemory() const {
    memory::Memory m;
    m.Reset(furniture_);
    auto entities = m.entities();
    uint32_t id = m.next_id();
    for (const auto& it : items_) {
      memory::Entity e;
      e.id = id++;
      e.name = it.label + "_" + std::to_string(e.id);
      e.category = it.label;
      e.centroid = it.mean;
      memory::GeometricProposer::InferRelation(m, it.mean, &e.relation, &e.target);
      entities[e.id] = e;
    }
    m.Restore(furniture_, entities, id, 1);
    return m;
  }

 private:
  struct Item {
    std::string label;
    Eigen::Vector3d mean;
    int n;
  };
  std::vector<memory::Furniture> furniture_;
  std::vector<Item> items_;
};

/// `vlm`: the model writes the ops instead of the geometric proposer (same frames, same scoring).
// Centroid error per method over the same entities: those with an identity by their detections
// (`votes`: entity -> object -> detections), against where the object was when last seen
// (`last_seen_at`) and where it is now.
void CentroidErrors(const memory::Memory& mem, const memory::GeometricProposer& prop,
                    std::map<uint32_t, std::map<int, int>>& votes, std::map<uint32_t, std::map<int, Eigen::Vector3d>>& last_seen_at,
                    const world::World& w, RunResult* r) {
  for (const auto& [id, e] : mem.entities()) {
    if (e.is_static || e.state == EntityState::kHeld || !votes.count(id)) continue;
    int which = -1, most = 0;
    for (const auto& [obj, n] : votes[id]) {
      if (n > most) {
        most = n;
        which = obj;
      }
    }
    Eigen::Vector3d mean, median;
    if (which < 0 || !prop.MeanCentroidOf(id, &mean) || !prop.MedianCentroidOf(id, &median)) continue;
    const Eigen::Vector3d truth = last_seen_at[id][which];
    r->err_refined.push_back((e.centroid - truth).norm());
    r->err_mean.push_back((mean - truth).norm());
    r->err_median.push_back((median - truth).norm());
    r->err_refined_now.push_back((e.centroid - w.ObjectPosition(which)).norm());
    r->err_mean_now.push_back((mean - w.ObjectPosition(which)).norm());
  }
}

void RunEpisode(uint64_t seed, bool faulty, const Options& o, RunResult* r, memory::VlmProposer* vlm = nullptr,
                std::shared_ptr<const planning::LabelModel> labels = nullptr) {
  camera_source::SimOptions so;
  so.home_seed = seed;
  so.width = o.width;
  so.height = o.height;
  so.detector.faults = faulty;
  so.world.person_rate = o.person_rate;
  memory::Memory mem;
  // The service's defaults, as `mnemo run` starts the memory (memory.proto).
  memory::ProposerOptions po = memory::ProposerOptionsFrom(config::MemoryConfig());
  // A trusted detector never needs a second sighting.
  po.min_sightings = faulty ? o.min_sightings : 1;  // --min-sightings 2: the stricter variant
  memory::GeometricProposer prop(po);
  prop.SetLabelModel(std::move(labels));
  memory::MetricsOverTime home;  // this home's alone
  camera_source::SimSource* sim_ptr = nullptr;
  std::unique_ptr<NaiveTracker> naive;
  std::map<uint32_t, std::map<int, int>> votes;  // entity -> object -> detections
  // entity -> object -> where the object was (world, metres) at the last detection of it that
  // the memory gave this entity: the centroid's truth. Where the person moved it since, unseen,
  // the entity is stale; that is the memory's logic (node F1), the same for every centroid
  // method, and is reported apart ("stale_").
  std::map<uint32_t, std::map<int, Eigen::Vector3d>> last_seen_at;
  std::set<int> detected, detected_right;  // objects in any detection so far / under their own label
  auto sink = [&](const camera_source::SimFrame& f) {
    if (!sim_ptr) return;  // the constructor's first reset emits nothing, but be safe
    memory::FrameReport rep;
    std::string error;
    if (vlm) {
      memory::VlmResult vr;
      r->update_ms.push_back(TimeMs([&] { vr = vlm->ProcessFrame(&mem, ViewOf(f), f.image.rgb.data(), DetectionsOf(f), &rep); }));
      r->vlm_asked += vr.asked;
      r->vlm_rejected += vr.rejected;
      r->vlm_failed += vr.endpoint_failed;
    } else {
      bool ok = true;
      r->update_ms.push_back(TimeMs([&] { ok = FeedFrame(f, &mem, &prop, &rep, &error); }));
      if (!ok && r->frames_rejected++ < 3) {
        std::fprintf(stderr, "bench memory: home %lu frame %lu rejected: %s\n", static_cast<unsigned long>(seed),
                     static_cast<unsigned long>(f.seq), error.c_str());
      }
    }
    for (const auto& [det, id] : rep.detection_entity) {
      const int obj = f.detections[det].object;
      if (obj < 0) continue;
      ++votes[id][obj];
      last_seen_at[id][obj] = sim_ptr->world().ObjectPosition(obj);
    }
    naive->Add(f);
    for (const auto& d : f.detections) {
      if (d.object < 0) continue;
      detected.insert(d.object);
      if (d.label == sim_ptr->world().home().objects[d.object].type) detected_right.insert(d.object);
    }
    for (const auto& op : rep.ops) {
      r->adds += op.kind == memory::OpKind::kAdd;
      r->updates += op.kind == memory::OpKind::kUpdate;
      r->removes += op.kind == memory::OpKind::kRemove;
    }
    ++r->frames;
    // Ground truth of what has been observable so far, where it is now.
    const auto& w = sim_ptr->world();
    std::vector<memory::GroundTruthObject> gt;
    std::vector<int> gt_index;
    for (int obj : sim_ptr->observed_objects()) {
      const auto& pl = w.state().placements[obj];
      if (pl.relation == world::Relation::kHeld) continue;
      gt.push_back({w.home().objects[obj].id, w.home().objects[obj].type, w.ObjectPosition(obj),
                    world::RelationName(pl.relation), w.home().furniture[pl.furniture].id});
      gt_index.push_back(obj);
    }
    const memory::Memory naive_memory = naive->AsMemory();
    const memory::GraphScores scores = memory::ScoreGraph(mem, gt);
    r->metrics.Add(scores);
    home.Add(scores);
    r->naive.Add(memory::ScoreGraph(naive_memory, gt));
    r->errors.Add(mem, gt, gt_index, detected, detected_right);
    r->naive_errors.Add(naive_memory, gt, gt_index, detected, detected_right);
  };
  camera_source::SimSource sim(so, sink);
  sim_ptr = &sim;
  mem.Reset(StaticFurniture(sim.home()));
  naive = std::make_unique<NaiveTracker>(StaticFurniture(sim.home()));
  sim.EmitCurrentView();
  // Explore every room, then every room again backwards: the second pass sees what the person moved.
  std::vector<std::string> rooms;
  for (const auto& room : sim.home().rooms) rooms.push_back(room.id);
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& id : rooms) sim.ExecuteStep({{world::Skill::kExplore, {id}}}, {});
    std::reverse(rooms.begin(), rooms.end());
  }
  CentroidErrors(mem, prop, votes, last_seen_at, sim.world(), r);
  r->home_node_f1.push_back(home.node_f1());
}

// The label model the trainer would fit from the complete episodes of a feedback database (its
// own learner: trainer::PolicyLearner), written to `save` as a text LikelihoodModel when given
// (a memory's perception_file). nullptr after saying why on stderr.
std::shared_ptr<const planning::LabelModel> FitLabelModel(const std::string& db, const std::string& save, nlohmann::json* about) {
  std::string error;
  if (access(db.c_str(), R_OK) != 0) {  // Open would create an empty one
    std::fprintf(stderr, "bench memory: --perception-db: cannot read %s\n", db.c_str());
    return nullptr;
  }
  auto store = store::EpisodeStore::Open(db, &error);
  trainer::PolicyLearner learner;
  int episodes = 0;
  if (!store || !store->ForEachEpisode([&](const records::EpisodeRecord& r) {
        if (r.complete()) {
          learner.Learn(r);
          ++episodes;
        }
        return true;
      }, &error)) {
    std::fprintf(stderr, "bench memory: --perception-db %s: %s\n", db.c_str(), error.c_str());
    return nullptr;
  }
  const records::LikelihoodModel policy = learner.Policy({});
  planning::LearnedLikelihood model;
  if (!model.FromProto(policy, &error)) {
    std::fprintf(stderr, "bench memory: the fitted policy does not load: %s\n", error.c_str());
    return nullptr;
  }
  if (!save.empty()) {
    std::string text;
    google::protobuf::TextFormat::PrintToString(policy, &text);
    std::ofstream out(save);
    if (!(out << text) || !out.flush()) {
      std::fprintf(stderr, "bench memory: --save-perception: cannot write %s\n", save.c_str());
      return nullptr;
    }
  }
  const auto& labels = model.labels();
  *about = {{"feedback_database", db}, {"episodes", episodes}, {"checks", labels.checks()},
            {"gone_rate", labels.GoneRate("").value_or(0)}, {"truths", labels.truths()},
            {"source", "the robot's own picks and visits in those episodes (trainer::PolicyLearner), never the simulator's truth"}};
  return std::make_shared<const planning::LabelModel>(labels);
}

double Rmse(const std::vector<double>& e) {
  double s = 0;
  for (double x : e) s += x * x;
  return e.empty() ? 0 : std::sqrt(s / e.size());
}

// The share of sum(e^2) that the largest `share` of the errors carry (at least one of them).
double WorstShare(std::vector<double> e, double share) {
  if (e.empty()) return 0;
  std::sort(e.begin(), e.end(), std::greater<>());
  const size_t k = std::max<size_t>(1, static_cast<size_t>(share * e.size()));
  double top = 0, all = 0;
  for (size_t i = 0; i < e.size(); ++i) (i < k ? top : all) += e[i] * e[i];
  all += top;
  return all > 0 ? top / all : 0;
}

nlohmann::json Scores(const RunResult& r) {
  return {{"node", {{"precision", r.metrics.node_precision()}, {"recall", r.metrics.node_recall()}, {"f1", r.metrics.node_f1()}}},
          {"edge", {{"precision", r.metrics.edge_precision()}, {"recall", r.metrics.edge_recall()}, {"f1", r.metrics.edge_f1()}}},
          {"time_steps", r.metrics.steps()},
          {"ops", {{"add", r.adds}, {"update", r.updates}, {"remove", r.removes}}},
          {"frames_rejected", r.frames_rejected},
          {"naive_tracker", {{"node_f1", r.naive.node_f1()}, {"edge_f1", r.naive.edge_f1()},
                             {"node_precision", r.naive.node_precision()}, {"node_recall", r.naive.node_recall()}}},
          {"node_f1_minus_naive", r.metrics.node_f1() - r.naive.node_f1()},
          {"node_f1_ceiling", {{"f1", r.errors.Ceiling()},
                               {"what", "a memory holding every observable object the detector ever reported under its own label, and nothing else"},
                               {"ceiling_minus_naive", r.errors.Ceiling() - r.naive.node_f1()}}},
          {"node_errors", {{"memory", r.errors.Json(r.metrics.steps())}, {"naive_tracker", r.naive_errors.Json(r.naive.steps())}}},
          {"centroid_rmse_m", {{"ceres", Rmse(r.err_refined)}, {"running_mean", Rmse(r.err_mean)},
                               {"coordinate_median", Rmse(r.err_median)},
                               // RMSE is ruled by its few largest errors; these say what the
                               // typical entity gets, and how much of the squared error the
                               // worst 1% carry.
                               {"median_error", {{"ceres", Percentile(r.err_refined, 0.5)}, {"running_mean", Percentile(r.err_mean, 0.5)},
                                                 {"coordinate_median", Percentile(r.err_median, 0.5)}}},
                               {"p90_error", {{"ceres", Percentile(r.err_refined, 0.9)}, {"running_mean", Percentile(r.err_mean, 0.9)},
                                              {"coordinate_median", Percentile(r.err_median, 0.9)}}},
                               {"worst_1pct_share_of_squared_error", {{"ceres", WorstShare(r.err_refined, 0.01)}, {"running_mean", WorstShare(r.err_mean, 0.01)}}},
                               {"ceres_over_running_mean", Rmse(r.err_mean) > 0 ? Rmse(r.err_refined) / Rmse(r.err_mean) : 0.0},
                               {"entities", r.err_refined.size()},
                               {"matching", "entity -> the object most of its detections came from (independent of any centroid)"},
                               {"truth", "where that object was at its last detection given to the entity"},
                               {"against_position_at_end", {{"ceres", Rmse(r.err_refined_now)}, {"running_mean", Rmse(r.err_mean_now)},
                                                            {"note", "stale entities included (objects the person moved unseen)"}}}}},
          {"update_ms", Summary(r.update_ms)}};
}

// Synthetic: 20 observations around a true centroid (sigma 2 cm), 10% of them outliers 0.3-1 m off.
nlohmann::json SyntheticOutliers(int trials) {
  world::Rng rng(42);
  std::vector<double> err_c, err_m, err_md;
  for (int t = 0; t < trials; ++t) {
    const Eigen::Vector3d truth(rng.Uniform(0, 5), rng.Uniform(0, 5), rng.Uniform(0.4, 1.2));
    std::vector<memory::PointObservation> obs;
    for (int k = 0; k < 20; ++k) {
      Eigen::Vector3d p = truth + Eigen::Vector3d(rng.Normal(0, 0.02), rng.Normal(0, 0.02), rng.Normal(0, 0.02));
      if (rng.Bernoulli(0.10)) {
        const Eigen::Vector3d dir = Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
        p = truth + dir * rng.Uniform(0.3, 1.0);
      }
      obs.push_back({p, 0.02});
    }
    err_c.push_back((memory::RefineCentroid(obs, {}).centroid - truth).norm());
    err_m.push_back((memory::MeanCentroid(obs) - truth).norm());
    std::vector<double> c[3];
    for (const auto& ob : obs) {
      for (int k = 0; k < 3; ++k) c[k].push_back(ob.point[k]);
    }
    err_md.push_back((Eigen::Vector3d(Percentile(c[0], 0.5), Percentile(c[1], 0.5), Percentile(c[2], 0.5)) - truth).norm());
  }
  const double c = Rmse(err_c), m = Rmse(err_m);
  return {{"trials", trials}, {"outlier_share", 0.10}, {"ceres_rmse_m", c}, {"running_mean_rmse_m", m},
          {"coordinate_median_rmse_m", Rmse(err_md)}, {"ceres_start", "the plain mean"},
          {"ratio", m > 0 ? c / m : 0.0}};
}

int Run(const Options& o) {
  uint64_t first, last;
  if (!ParseSeedRange(o.seeds, &first, &last) || o.width <= 0 || o.width > 640 || o.height <= 0 || o.height > 480) {
    std::fprintf(stderr, "bench memory: --seeds A-B, 0 < width <= 640, 0 < height <= 480\n");
    return 2;
  }
  std::shared_ptr<const planning::LabelModel> labels;
  nlohmann::json label_model_about;
  if (!o.perception_db.empty() && !(labels = FitLabelModel(o.perception_db, o.save_perception, &label_model_about))) return 2;
  RunResult gt, faulty, learned;
  for (uint64_t s = first; s <= last; ++s) {
    std::fprintf(stderr, "bench memory: home %lu\n", static_cast<unsigned long>(s));
    RunEpisode(s, false, o, &gt);
    RunEpisode(s, true, o, &faulty);
    if (labels) RunEpisode(s, true, o, &learned, nullptr, labels);
  }
  const auto synth = SyntheticOutliers(o.synthetic_trials);
  std::vector<double> all_ms = gt.update_ms;
  all_ms.insert(all_ms.end(), faulty.update_ms.begin(), faulty.update_ms.end());
  const double ceres_ratio = Rmse(faulty.err_mean) > 0 ? Rmse(faulty.err_refined) / Rmse(faulty.err_mean) : 1.0;
  BenchResults results;
  // #36 replaced "+0.15 over the naive tracker" (above the ceiling) by the share of the gap.
  const double gain = faulty.metrics.node_f1() - faulty.naive.node_f1();
  results.Reported("node F1 minus naive tracker's, faulty", gain);
  const double headroom = faulty.errors.Ceiling() - faulty.naive.node_f1();
  results.AtLeast("share of the naive -> ceiling node F1 gap, faulty", headroom > 0 ? gain / headroom : 0.0, 0.70);
  nlohmann::json label_arm = "no --perception-db given: the learned label model's rows are left out";
  if (labels) {
    std::vector<double> diff;
    int gained = 0, lost = 0;
    for (size_t i = 0; i < learned.home_node_f1.size(); ++i) {
      diff.push_back(learned.home_node_f1[i] - faulty.home_node_f1[i]);
      gained += diff.back() > 1e-9;
      lost += diff.back() < -1e-9;
    }
    const nlohmann::json paired = MeanWithCi(diff);
    results.GainOf("node F1, learned label model minus none, faulty, paired per home", paired["mean"].get<double>(), 0.02,
                   CiOf(paired));
    label_arm = Scores(learned);
    label_arm.erase("centroid_rmse_m");
    label_arm["model"] = label_model_about;
    label_arm["node_f1_minus_without"] = {{"paired_per_home", paired}, {"homes_gained", gained}, {"homes_lost", lost}};
  }
  results.AtLeast("node F1, GT detector", gt.metrics.node_f1(), 0.9);
  results.AtMost("centroid RMSE, Ceres / running mean, faulty", ceres_ratio, 0.8, std::nullopt, "x");
  results.AtMost("update time p50", Percentile(all_ms, 0.5), 5.0, std::nullopt, " ms");
  results.AtMost("update time p99", Percentile(all_ms, 0.99), 2.0, std::nullopt, " ms");
  results.AtMost("frames refused", static_cast<double>(gt.frames_rejected + faulty.frames_rejected), 0);
  nlohmann::json out = {
      {"benchmark", "memory"},
      {"config", {{"seeds", o.seeds}, {"person_rate", o.person_rate}, {"width", o.width}, {"height", o.height},
                  {"tour", "explore every room, then again in reverse"}, {"nodes", "objects (furniture is given by the static map)"}}},
      {"ground_truth_detector", Scores(gt)},
      {"faulty_detector", Scores(faulty)},
      {"faulty_detector_learned_labels", label_arm},
      {"synthetic_centroid_outliers", synth},
      {"update_ms_per_frame", Summary(all_ms)},
      {"paper_reference_different_data", {{"dataset", "PARTNR (EPM paper, Table 2)"}, {"epm_node_f1", 0.34}, {"epm_edge_f1", 0.46},
                           {"privileged_gt_node_f1", 0.60}, {"privileged_gt_edge_f1", 0.63}}},
  };
  if (o.llm.enabled()) {
    // EPM with a model: the same tours and faulty detector, the model writing the ops.
    std::string error;
    auto client = MakeLlmClient(o.llm, &error);
    if (!client) {
      std::fprintf(stderr, "bench memory: %s\n", error.c_str());
      return 2;
    }
    RunResult vr;
    for (uint64_t s = first; s <= last; ++s) {
      std::fprintf(stderr, "bench memory: home %lu with the vlm proposer\n", static_cast<unsigned long>(s));
      memory::VlmProposer vlm(client, {});
      RunEpisode(s, true, o, &vr, &vlm);
    }
    nlohmann::json row = Scores(vr);
    row.erase("centroid_rmse_m");  // the model's ops carry no tracks to compare
    row["replies"] = {{"asked", vr.vlm_asked}, {"rejected", vr.vlm_rejected}, {"endpoint_failures", vr.vlm_failed}};
    row["update_ms"] = Summary(vr.update_ms);
    row["model"] = LlmModelJson(o.llm, client->stats(), vr.vlm_asked);
    row["node_f1_minus_geometric"] = vr.metrics.node_f1() - faulty.metrics.node_f1();
    out["vlm_faulty_detector"] = row;
  } else {
    std::fprintf(stderr, "bench memory: no --llm-endpoint given: the model's rows are left out\n");
    out["vlm_faulty_detector"] = NoLlmEndpoint();
  }
  PrintBenchJson(out, results);
  return 0;
}

}  // namespace

void AddMemoryBench(CLI::App& bench, int* exit_code) {
  auto o = std::make_shared<Options>();
  auto* cmd = bench.add_subcommand("memory", "EPM perception metrics, centroid refinement and update time");
  cmd->add_option("--seeds", o->seeds, "home seeds, A-B inclusive")->capture_default_str();
  cmd->add_option("--person-rate", o->person_rate, "chance per skill that the person moves an object")->capture_default_str();
  cmd->add_option("--width", o->width)->capture_default_str();
  cmd->add_option("--height", o->height)->capture_default_str();
  cmd->add_option("--synthetic-trials", o->synthetic_trials)->capture_default_str();
  cmd->add_option("--min-sightings", o->min_sightings, "sightings before Add with the faulty detector")->capture_default_str();
  cmd->add_option("--perception-db", o->perception_db,
                  "a feedback database (mnemo run --db) to fit the label model from, as the trainer does: adds the faulty "
                  "detector's rows with it, paired per home against without")
      ->check(CLI::ExistingFile);
  cmd->add_option("--save-perception", o->save_perception,
                  "with --perception-db: write the fitted policy here (protobuf text; a memory's perception_file)");
  AddLlmBenchOptions(cmd, &o->llm);
  cmd->callback([o, exit_code] { *exit_code = Run(*o); });
}

}  // namespace mnemo::tools
