#include "bench_perception.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <numeric>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bench_util.h"
#include "core/mask_runs.h"
#include "replay.h"
#include "stack.h"
#include "tum_replay.h"

namespace mnemo::tools {
namespace {

struct Options {
  std::vector<std::string> sequences = {"tests/data/rgbd/icl_livingroom1_clean", "tests/data/rgbd/icl_livingroom1_noisy_5pairs",
                                        "tests/data/rgbd/single_tum"};
  double cluster_gate_m = 0.4;  // per-view centres of one label this near (single link): one object
  double match_gate_m = 0.75;   // an entity this near a cluster of its label is that object's
  bool verbose = false;
  std::vector<std::string> service_configs, service_sets;
};

// Where one detection puts its object in one view: the per-axis median of its mask's pixels,
// unprojected with the frame's depth and pose (world, metres). What the detector saw, without the
// memory; the frames the bench reads are the folder's, the ones camera_source played.
struct ViewCentre {
  std::string label;
  Eigen::Vector3d p;
};

std::vector<ViewCentre> ViewCentres(const ReplayResult& r, std::string* error) {
  camera_source::TumSequence seq;
  std::vector<ViewCentre> out;
  if (!camera_source::LoadTumSequence(r.sequence, 0.02, &seq, error)) return out;
  const auto cam = seq.camera.value_or(camera_source::TumCamera{517.3, 516.5, 318.6, 255.3, 5000});
  uint64_t n = 0;  // camera_source numbers the readable frames
  for (const auto& e : seq.entries) {
    camera_source::TumImages img;
    std::string why;
    if (!camera_source::LoadTumImages(e, &img, &why)) continue;
    const uint64_t frame = n++;
    auto it = r.frame_detections.find(frame);
    if (it == r.frame_detections.end()) continue;
    for (const auto& d : it->second) {
      std::vector<double> xs, ys, zs;
      auto add = [&](int u, int v) {
        const uint16_t raw = img.depth[static_cast<size_t>(v) * img.width + u];
        if (raw == 0) return;
        const double z = raw / cam.depth_units_per_m;
        const Eigen::Vector3d w = e.world_T_camera * Eigen::Vector3d((u - cam.cx) * z / cam.fx, (v - cam.cy) * z / cam.fy, z);
        xs.push_back(w.x());
        ys.push_back(w.y());
        zs.push_back(w.z());
      };
      const PixelBox box{d.u_min, d.v_min, d.u_max, d.v_max};
      if (d.mask_rle.empty()) {
        for (int v = box.v_min; v <= box.v_max; ++v) {
          for (int u = box.u_min; u <= box.u_max; ++u) add(u, v);
        }
      } else {
        DecodeMaskRuns(d.mask_rle, box, add);
      }
      if (xs.size() < 8) continue;
      out.push_back({d.label, Eigen::Vector3d(Percentile(xs, 0.5), Percentile(ys, 0.5), Percentile(zs, 0.5))});
    }
  }
  return out;
}

// Single-link clusters of one label's view centres: each is one object the detector saw.
std::vector<std::vector<size_t>> Clusters(const std::vector<ViewCentre>& views, double gate) {
  std::vector<size_t> parent(views.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<size_t(size_t)> find = [&](size_t i) { return parent[i] == i ? i : parent[i] = find(parent[i]); };
  for (size_t i = 0; i < views.size(); ++i) {
    for (size_t j = i + 1; j < views.size(); ++j) {
      if (views[i].label == views[j].label && (views[i].p - views[j].p).norm() <= gate) parent[find(i)] = find(j);
    }
  }
  std::map<size_t, std::vector<size_t>> by_root;
  for (size_t i = 0; i < views.size(); ++i) by_root[find(i)].push_back(i);
  std::vector<std::vector<size_t>> out;
  for (auto& [root, members] : by_root) out.push_back(std::move(members));
  return out;
}

Eigen::Vector3d Mean(const std::vector<ViewCentre>& views, const std::vector<size_t>& members) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (size_t i : members) m += views[i].p;
  return m / static_cast<double>(members.size());
}

// "Chair 1" per line ('#' comments): the objects a person counted in the recording, by the
// household types the detector's labels become.
std::map<std::string, int> LabelledObjects(const std::string& folder) {
  std::map<std::string, int> out;
  std::ifstream in(folder + "/objects.txt");
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string type;
    int count = 0;
    if (ss >> type >> count && count > 0) out[type] += count;
  }
  return out;
}

// What the whole run adds up over its sequences.
struct Totals {
  std::vector<double> inference_ms, spread_cm, view_spread_cm, update_ms;
  size_t objects = 0, matched_entities = 0, unmatched_entities = 0, objects_without_entity = 0, frames_lost = 0;
  size_t labelled_objects = 0, labelled_entities = 0;
};

// One sequence's replay against the objects its detections saw (ground-truth free), into `t`; its
// entry in the JSON.
nlohmann::json AnalyseSequence(const std::string& folder, const ReplayResult& r, const Options& o, Totals* t) {
  std::string error;
  const auto views = ViewCentres(r, &error);
  const auto clusters = Clusters(views, o.cluster_gate_m);
  std::vector<int> entities_of(clusters.size(), 0);
  nlohmann::json entities = nlohmann::json::array();
  for (const auto& [id, e] : r.entities) {
    int best = -1;
    double best_d = o.match_gate_m;
    for (size_t c = 0; c < clusters.size(); ++c) {
      if (views[clusters[c][0]].label != e.category) continue;
      const double d = (Mean(views, clusters[c]) - e.centroid).norm();
      if (d <= best_d) {
        best_d = d;
        best = static_cast<int>(c);
      }
    }
    // The entity's centroid after each view that saw it, against where it ends: how steady the
    // memory's estimate is over the views (the first view alone places it, later ones refine).
    std::vector<double> mine;
    for (const auto& p : e.history) mine.push_back(100 * (p - e.centroid).norm());
    if (best >= 0) {
      ++entities_of[best];
      ++t->matched_entities;
      if (e.history.size() >= 2) t->spread_cm.insert(t->spread_cm.end(), mine.begin(), mine.end());
    } else {
      ++t->unmatched_entities;
    }
    entities.push_back({{"name", e.name}, {"centroid_m", {e.centroid.x(), e.centroid.y(), e.centroid.z()}},
                        {"views", e.history.size()}, {"object", best},
                        {"centroid_spread_cm", {{"p50", Percentile(mine, 0.5)}, {"p90", Percentile(mine, 0.9)}}}});
  }
  nlohmann::json objects_json = nlohmann::json::array();
  for (size_t c = 0; c < clusters.size(); ++c) {
    const Eigen::Vector3d m = Mean(views, clusters[c]);
    std::vector<double> spread;
    for (size_t i : clusters[c]) spread.push_back(100 * (views[i].p - m).norm());
    if (clusters[c].size() >= 2) t->view_spread_cm.insert(t->view_spread_cm.end(), spread.begin(), spread.end());
    if (entities_of[c] == 0) ++t->objects_without_entity;
    objects_json.push_back({{"label", views[clusters[c][0]].label}, {"views", clusters[c].size()},
                            {"centre_m", {m.x(), m.y(), m.z()}}, {"entities", entities_of[c]},
                            {"view_centre_spread_cm", {{"p50", Percentile(spread, 0.5)}, {"p90", Percentile(spread, 0.9)}}}});
  }
  t->objects += clusters.size();
  const auto labelled = LabelledObjects(folder);
  nlohmann::json by_label = nlohmann::json::object();
  for (const auto& [type, count] : labelled) {
    int n = 0;
    for (const auto& [id, e] : r.entities) n += e.category == type;
    by_label[type] = {{"objects", count}, {"entities", n}};
    t->labelled_objects += count;
    t->labelled_entities += n;
  }
  t->inference_ms.insert(t->inference_ms.end(), r.inference_ms.begin(), r.inference_ms.end());
  const auto& mem = r.counters.value("memory", nlohmann::json::object());
  if (mem.value("frames", 0) > 0) t->update_ms.push_back(mem.value("update_us", 0) / 1000.0 / mem.value("frames", 1));
  t->frames_lost += mem.value("frames_lost", 0) + mem.value("frames_dropped", 0) + mem.value("frames_without_detections", 0);
  return {{"sequence", folder}, {"replay", ReplayJson(r)}, {"objects_seen_by_the_detector", objects_json},
          {"entities", entities}, {"labelled_objects", by_label}};
}

int Main(const Options& o) {
  StackOptions so;
  std::string error;
  if (!ParseServiceSettings(o.service_configs, o.service_sets, &so, &error)) {
    std::fprintf(stderr, "bench perception: %s\n", error.c_str());
    return 2;
  }
  nlohmann::json per_sequence = nlohmann::json::array();
  Totals t;
  for (const auto& folder : o.sequences) {
    std::fprintf(stderr, "bench perception: %s\n", folder.c_str());
    ReplayOptions ro;
    ro.sequence = folder;
    ro.echo_services = o.verbose;
    ro.service_configs = so.service_configs;
    ro.service_overrides = so.service_overrides;
    ReplayResult r;
    if (!RunReplay(ro, &r, &error)) {
      std::fprintf(stderr, "bench perception: %s: %s\n", folder.c_str(), error.c_str());
      return 1;
    }
    per_sequence.push_back(AnalyseSequence(folder, r, o, &t));
  }
  const size_t objects_with_entity = t.objects - t.objects_without_entity;
  const double per_object = objects_with_entity ? static_cast<double>(t.matched_entities) / objects_with_entity : 0.0;
  const double fps = t.inference_ms.empty() ? 0.0 : 1000.0 / Percentile(t.inference_ms, 0.5);
  nlohmann::json out = {
      {"benchmark", "perception"},
      {"path", "camera_source (REPLAY, waiting for the memory) -> detector (CENTERNET unless --set) -> memory, over DDS"},
      {"config", {{"sequences", o.sequences}, {"cluster_gate_m", o.cluster_gate_m}, {"match_gate_m", o.match_gate_m},
                  {"service_settings", {{"config", o.service_configs}, {"set", o.service_sets}}}}},
      {"method",
       "ground-truth free: each detection's view centre is the median of its mask pixels unprojected with the frame's depth "
       "and pose; one label's view centres within cluster_gate_m (single link) are one object the detector saw; an entity "
       "within match_gate_m of an object of its label is that object's; entities per object = matched entities / objects "
       "with at least one. Centroid spread: an entity's centroid after each view that saw it, against its centroid at the "
       "end. Labelled objects (objects.txt beside the frames, counted by a person) are reported beside"},
      {"detector", {{"frames", t.inference_ms.size()}, {"inference_ms", Summary(t.inference_ms)},
                    {"frames_per_s_one_core", fps}, {"note", "the model runner is one Node.js process on one thread"}}},
      {"objects_seen_by_the_detector", t.objects},
      {"objects_without_an_entity", t.objects_without_entity},
      {"entities_matched", t.matched_entities},
      {"entities_matching_no_object", t.unmatched_entities},
      {"entities_per_object", per_object},
      {"memory_centroid_spread_cm", Summary(t.spread_cm)},
      {"view_centre_spread_cm", Summary(t.view_spread_cm)},
      {"labelled", {{"objects", t.labelled_objects}, {"entities_of_their_types", t.labelled_entities}}},
      {"memory_update_ms_mean", t.update_ms.empty() ? 0.0 : std::accumulate(t.update_ms.begin(), t.update_ms.end(), 0.0) / t.update_ms.size()},
      {"sequences", per_sequence}};
  BenchResults results;
  results.AtLeast("detector frames per second, one core, 640x480", fps, 5);
  results.AtMost("entities per object the detector saw", per_object, 1.2);
  results.AtMost("entity centroid spread across its views, p50", Percentile(t.spread_cm, 0.5), 10, std::nullopt, " cm");
  results.Reported("entity centroid spread across its views, p90", Percentile(t.spread_cm, 0.9), std::nullopt, " cm");
  results.Reported("entities matching no object", static_cast<double>(t.unmatched_entities));
  results.AtMost("frames lost or applied without detections", static_cast<double>(t.frames_lost), 0);
  PrintBenchJson(out, results);
  return 0;
}

}  // namespace

void AddPerceptionBench(CLI::App& bench, int* exit_code) {
  auto o = std::make_shared<Options>();
  auto* cmd = bench.add_subcommand("perception", "the real detector and the memory on real RGB-D recordings, over DDS");
  cmd->add_option("--sequences", o->sequences, "TUM RGB-D folders (comma-separated)")->delimiter(',')->capture_default_str();
  cmd->add_option("--cluster-gate", o->cluster_gate_m, "metres: one label's view centres this near are one object")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 5.0));
  cmd->add_option("--match-gate", o->match_gate_m, "metres: an entity this near an object of its label is that object's")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 5.0));
  cmd->add_flag("--verbose", o->verbose, "echo the services' log lines");
  AddServiceSettings(cmd, &o->service_configs, &o->service_sets);
  cmd->callback([o, exit_code] { *exit_code = Main(*o); });
}

}  // namespace mnemo::tools
