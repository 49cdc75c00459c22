#include "geometric_proposer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <opencv2/imgproc.hpp>

#include "core/hungarian.h"

namespace mnemo::memory {
namespace {

// The value at which the cumulative weight, in (value, weight) order, first reaches half the
// total; weights >= 0. A weighted quickselect, expected O(n): a close object's mask holds ~10^4
// pixels, and sorting them for four medians was most of the memory's slowest frames (measured:
// 4 of 6 ms). It picks the element a full sort would, but sums the weights in another order, so
// where two rounded sums tie exactly at half the total it may pick its neighbour.
double WeightedMedian(std::vector<std::pair<double, double>> v) {
  if (v.empty()) return 0.0;
  double total = 0;
  for (const auto& [x, w] : v) total += w;
  const double half = 0.5 * total;
  double before = 0;  // weight of everything left of [lo, hi) in sorted order
  auto lo = v.begin(), hi = v.end();
  while (lo != hi) {
    const auto pivot = *(lo + (hi - lo) / 2);
    const auto less_end = std::partition(lo, hi, [&](const auto& e) { return e < pivot; });
    const auto equal_end = std::partition(less_end, hi, [&](const auto& e) { return !(pivot < e); });
    double less = 0, equal = 0;
    for (auto it = lo; it != less_end; ++it) less += it->second;
    for (auto it = less_end; it != equal_end; ++it) equal += it->second;
    if (less_end != lo && before + less >= half) {
      hi = less_end;
    } else if (before + less + equal >= half) {
      return pivot.first;
    } else {
      before += less + equal;
      lo = equal_end;
    }
  }
  return std::max_element(v.begin(), v.end())->first;  // rounding left the half unreached
}

std::string ArgMax(const std::map<std::string, double>& votes) {
  std::string best;
  double w = -1;
  for (const auto& [label, v] : votes) {
    if (v > w) {
      w = v;
      best = label;
    }
  }
  return best;
}

}  // namespace

bool GeometricProposer::ExtractSegment(const FrameView& f, const DetectionView& d, const std::vector<uint16_t>& values,
                                       const uint16_t* mask, Segment* out) const {
  const auto in_mask = [&](size_t idx) { return std::find(values.begin(), values.end(), mask[idx]) != values.end(); };
  struct Pt {
    Eigen::Vector3d p;
    int u, v;
    double z;
    double w;  // trust from the mask's geometry, (distance to its boundary / deepest)^power
  };
  const int u0 = std::max(0, d.u_min), u1 = std::min(f.width - 1, d.u_max);
  const int v0 = std::max(0, d.v_min), v1 = std::min(f.height - 1, d.v_max);
  if (u1 < u0 || v1 < v0) return false;
  // Segmentation errors sit at a mask's boundary (bleed onto the surroundings, mixed and flying
  // depth pixels at the silhouette); its interior is the object. The distance of each pixel to
  // the nearest pixel outside the mask (L2, pixels; the crop has a 1-pixel border of outside)
  // says how far inside it is.
  cv::Mat inside(v1 - v0 + 3, u1 - u0 + 3, CV_8U, cv::Scalar(0));
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      if (!mask || in_mask(static_cast<size_t>(v) * f.width + u)) inside.at<uint8_t>(v - v0 + 1, u - u0 + 1) = 255;
    }
  }
  cv::Mat boundary_px;
  cv::distanceTransform(inside, boundary_px, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  std::vector<Pt> pts;
  pts.reserve(static_cast<size_t>((u1 - u0) / std::max(1, options_.pixel_step) + 1) *
              ((v1 - v0) / std::max(1, options_.pixel_step) + 1));
  double deepest = 0;
  // Small boxes are sampled densely: their few pixels are all the evidence there is.
  const int extent = std::max(d.u_max - d.u_min, d.v_max - d.v_min) + 1;
  const int step = extent < 24 ? 1 : std::max(1, options_.pixel_step);
  std::vector<std::pair<double, bool>> sampled;  // (distance to the boundary, valid depth) of every mask pixel sampled
  for (int v = v0; v <= v1; v += step) {
    for (int u = u0; u <= u1; u += step) {
      const size_t idx = static_cast<size_t>(v) * f.width + u;
      if (mask && !in_mask(idx)) continue;
      const double b = boundary_px.at<float>(v - v0 + 1, u - u0 + 1);
      sampled.push_back({b, f.depth[idx] != 0});
      if (f.depth[idx] == 0) continue;
      const double z = f.depth[idx] * f.depth_scale;
      deepest = std::max(deepest, b);
      pts.push_back({f.world_T_camera * Eigen::Vector3d((u - f.cx) * z / f.fx, (v - f.cy) * z / f.fy, z), u, v, z, b});
    }
  }
  // Tiny or far-away segments give no usable 3D estimate.
  if (static_cast<int>(pts.size()) < options_.min_points) return false;
  // Trust in a pixel at `b` pixels from the boundary of a mask whose deepest pixel is at `deepest`.
  const auto interior_weight = [&](double b, double deepest_b) {
    return options_.mask_interior_power > 0 ? std::pow(b / deepest_b, options_.mask_interior_power) : 1.0;
  };
  if (options_.min_valid_depth_share > 0) {
    // An object beyond the sensor's range has no depth of its own; the depth its mask does hold
    // is bleed onto nearer surroundings. Its interior, weighted as below, must mostly have depth.
    double deepest_all = 0, valid = 0, all = 0;
    for (const auto& [b, ok] : sampled) deepest_all = std::max(deepest_all, b);
    for (const auto& [b, ok] : sampled) {
      const double w = interior_weight(b, deepest_all);
      all += w;
      valid += ok ? w : 0.0;
    }
    if (all > 0 && valid < options_.min_valid_depth_share * all) return false;
  }
  for (auto& p : pts) p.w = interior_weight(p.w, deepest);
  std::vector<std::pair<double, double>> xs, ys, zs, ds;  // (value, weight)
  for (auto* c : {&xs, &ys, &zs, &ds}) c->reserve(pts.size());
  for (const auto& p : pts) {
    xs.push_back({p.p.x(), p.w});
    ys.push_back({p.p.y(), p.w});
    zs.push_back({p.p.z(), p.w});
    ds.push_back({p.z, p.w});
  }
  out->label = d.label;
  out->score = d.score;
  out->truncated = d.u_min <= 0 || d.v_min <= 0 || d.u_max >= f.width - 1 || d.v_max >= f.height - 1;
  // The view's centre and range: weighted medians, so a thin object's interior outvotes the
  // wider rim of bleed around it.
  const Eigen::Vector3d median(WeightedMedian(std::move(xs)), WeightedMedian(std::move(ys)), WeightedMedian(std::move(zs)));
  out->center = median;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& p : pts) {
    const double dd = (p.p - out->center).squaredNorm();
    if (dd < best) {
      best = dd;
      out->u = p.u;
      out->v = p.v;
    }
  }
  out->depth = WeightedMedian(std::move(ds));
  out->extent_px = std::max(d.u_max - d.u_min, d.v_max - d.v_min) + 1;
  out->extent_m = out->extent_px * out->depth / f.fx;
  if (options_.depth_offset_share > 0) {
    const double width_m = (std::min(d.u_max - d.u_min, d.v_max - d.v_min) + 1) * out->depth / f.fx;
    const Eigen::Vector3d ray = (out->center - f.world_T_camera.translation()).normalized();
    out->center += ray * (options_.depth_offset_share * width_m);
  }
  out->sigma = options_.sigma_a_m + options_.sigma_b_per_m * out->depth * out->depth;
  // The view's evidence for the refinement: points spread evenly over the mask, moved by the
  // same offset as the centre. Each has the depth and pose uncertainty of the object's range in
  // this view (not of its own range: a bleed pixel on a nearer occluder is no better a
  // measurement of this object), inflated towards the mask's boundary by 1/sqrt(w).
  const Eigen::Vector3d shift = out->center - median;
  const double sd = options_.sigma_a_m + options_.sigma_b_per_m * out->depth * out->depth;
  const double sp = options_.pose_sigma_m + options_.pose_sigma_rad * out->depth;
  const double sigma = std::sqrt(sd * sd + sp * sp);
  const size_t n = std::min(pts.size(), static_cast<size_t>(std::max(1, options_.points_per_view)));
  out->points.clear();
  for (size_t k = 0; k < n; ++k) {
    const auto& p = pts[k * pts.size() / n];
    out->points.push_back({p.p + shift, sigma / std::sqrt(std::max(p.w, 1e-4))});
  }
  return true;
}

void GeometricProposer::KeepLastViews(Track* t) const {
  while (static_cast<int>(t->view_sizes.size()) > options_.max_observations) {
    t->observations.erase(t->observations.begin(), t->observations.begin() + t->view_sizes.front());
    t->view_sizes.erase(t->view_sizes.begin());
  }
}

void GeometricProposer::Observe(Track* t, const Segment& s) {
  // A view cut by the image border shows part of the object: its points pull the centre towards
  // the part in view. Such views place the entity only until a whole view arrives; after that
  // they still vote and keep it alive, but are no evidence of where its centre is.
  const bool use_points = !options_.whole_views_place || !s.truncated || t->whole_views == 0;
  if (options_.whole_views_place && !s.truncated && t->whole_views == 0 && !t->view_sizes.empty()) {
    t->observations.clear();  // every kept view so far was a partial one
    t->view_sizes.clear();
  }
  t->whole_views += !s.truncated;
  if (use_points) {
    t->observations.insert(t->observations.end(), s.points.begin(), s.points.end());
    t->view_sizes.push_back(static_cast<int>(s.points.size()));
  }
  KeepLastViews(t);
  t->votes[s.label] += 1.0 / std::max(0.3, s.depth);  // a closer view is more trustworthy
  const double score = std::clamp(static_cast<double>(s.score), 0.0, 1.0);
  t->scored[s.label] += score / std::max(0.3, s.depth);
  t->label_evidence[s.label] += std::pow(score, options_.label_score_power) / std::max(0.3, s.depth);
  t->apparent_size = s.extent_px * s.depth;
  t->largest_extent_m = std::max(t->largest_extent_m, s.extent_m);
  // The baseline's running mean: of each view's plain point mean (no robustness anywhere).
  const Eigen::Vector3d view_mean = s.points.empty() ? s.center : MeanCentroid(s.points);
  t->mean = (t->mean * t->mean_n + view_mean) / (t->mean_n + 1);
  ++t->mean_n;
}

void GeometricProposer::ActingOn(const Memory& memory, const std::string& name) {
  if (const Entity* e = memory.FindActedOn(name)) acting_on_.insert(e->id);
}

void GeometricProposer::Outvote(Memory* memory, uint32_t id, const std::string& label) {
  // Views' votes are 1/distance each (a few per metre): 10 more than all of them is as sure as
  // a detector gets.
  Track& t = tracks_[id];
  double total = 0;
  for (const auto& [l, v] : t.votes) total += v;
  double evidence = 0;
  for (const auto& [l, v] : t.label_evidence) evidence += v;
  t.votes[label] = total + 10.0;
  t.scored[label] = total + 10.0;
  t.label_evidence[label] = evidence + 10.0;
  memory->SetConfidence(id, Confidence(t));
}

std::string GeometricProposer::Category(const Track& t) const {
  if (!labels_) return ArgMax(t.label_evidence);
  std::map<std::string, double> posterior;  // category -> the evidence its labels lend it
  for (const auto& [label, v] : t.label_evidence) {
    labels_->ForEachTruth(label, [&](const std::string& category, double share) { posterior[category] += v * share; });
  }
  return ArgMax(posterior);
}

float GeometricProposer::Confidence(const Track& t) const {
  double total = 0;
  for (const auto& [label, v] : t.votes) total += v;
  if (total <= 0) return 1.0f;
  if (!labels_) {
    const auto it = t.scored.find(ArgMax(t.label_evidence));
    return static_cast<float>(std::clamp(it == t.scored.end() ? 0.0 : it->second / total, 0.0, 1.0));
  }
  // The score-weighted share of views whose labels turn out to be the category, times the chance
  // that an entity of that label is there at all.
  const std::string category = Category(t);
  double share = 0;
  for (const auto& [label, v] : t.scored) share += v * labels_->TruthShare(label, category);
  const double there = 1.0 - labels_->GoneRate(category).value_or(0.0);
  return static_cast<float>(std::clamp(share / total * there, 0.0, 1.0));
}

Eigen::Vector3d GeometricProposer::Estimate(const Memory& memory, const Track& t) const {
  if (!options_.refine_centroids) return MeanCentroid(t.observations);
  RefineOptions ro = options_.refine_options;
  if (options_.support_prior && !t.observations.empty()) {
    std::string rel, target;
    InferRelation(memory, t.observations.back().point, &rel, &target);
    const Furniture* f = rel == "on" ? memory.FindFurniture(target) : nullptr;
    if (f) {
      ro.support_prior = true;
      ro.support_z = f->box.max().z() + options_.support_offset_m;
      ro.support_sigma = options_.support_sigma_m;
    }
  }
  const auto r = RefineCentroid(t.observations, ro);
  return r.usable ? r.centroid : MeanCentroid(t.observations);
}

void GeometricProposer::InferRelation(const Memory& memory, const Eigen::Vector3d& p, std::string* relation,
                                      std::string* target) {
  relation->clear();
  target->clear();
  double best = std::numeric_limits<double>::infinity();
  for (const auto& f : memory.furniture()) {
    const auto& b = f.box;
    const double m = 0.08;
    if (p.x() < b.min().x() - m || p.x() > b.max().x() + m || p.y() < b.min().y() - m || p.y() > b.max().y() + m) continue;
    if (f.openable && p.z() >= b.min().z() && p.z() <= b.max().z() - 0.05) {
      *relation = "in";
      *target = f.id;
      return;
    }
    const double above = p.z() - b.max().z();
    if (above < -0.1 || above > 0.6) continue;
    if (std::abs(above) < best) {
      best = std::abs(above);
      *relation = "on";
      *target = f.id;
    }
  }
}

bool GeometricProposer::ExpectedVisible(const Memory& memory, const Entity& e, const Track& t, const FrameView& f) const {
  if (e.relation == "in") {
    const Furniture* c = memory.FindFurniture(e.target);
    if (c && !c->open) return false;  // inside a closed container: unseen, not gone
  }
  const Eigen::Vector3d pc = f.world_T_camera.inverse() * e.centroid;
  if (pc.z() < 0.4 || pc.z() > options_.negative_max_range_m) return false;
  const double u = f.fx * pc.x() / pc.z() + f.cx, v = f.fy * pc.y() / pc.z() + f.cy;
  const double expected_px = t.apparent_size > 0 ? t.apparent_size / pc.z() : 0.1 * f.fx / pc.z();
  if (expected_px < options_.min_expected_px) return false;
  const double margin = std::max(5.0, expected_px / 2);
  if (u < margin || v < margin || u > f.width - 1 - margin || v > f.height - 1 - margin) return false;
  std::vector<double> around;
  const int ui = static_cast<int>(u), vi = static_cast<int>(v);
  for (int dv = -2; dv <= 2; ++dv) {
    for (int du = -2; du <= 2; ++du) {
      const uint16_t d = f.depth[static_cast<size_t>(vi + dv) * f.width + (ui + du)];
      if (d) around.push_back(d * f.depth_scale);
    }
  }
  if (around.size() < 5) return false;
  // Something nearer than the entity covers it: occluded, no evidence either way.
  return Median(around) >= pc.z() - options_.occlusion_margin_m;
}

std::vector<GeometricProposer::Segment> GeometricProposer::Segments(const FrameView& frame,
                                                                   const std::vector<DetectionView>& detections,
                                                                   const uint16_t* mask) const {
  std::vector<Segment> single(detections.size());
  std::vector<bool> usable(detections.size(), false);
  for (size_t k = 0; k < detections.size(); ++k) {
    usable[k] = ExtractSegment(frame, detections[k], {detections[k].mask_value}, mask, &single[k]);
    single[k].detections = {static_cast<int>(k)};
  }
  // Fragments: union-find over pairs of one label whose boxes touch and whose centres are near.
  std::vector<size_t> root(detections.size());
  for (size_t k = 0; k < root.size(); ++k) root[k] = k;
  const auto find = [&](size_t k) {
    while (root[k] != k) k = root[k] = root[root[k]];
    return k;
  };
  const int gap = options_.fragment_gap_px;
  for (size_t a = 0; gap >= 0 && mask && a < detections.size(); ++a) {
    for (size_t b = a + 1; b < detections.size(); ++b) {
      const auto& da = detections[a];
      const auto& db = detections[b];
      if (!usable[a] || !usable[b] || da.label != db.label) continue;
      const bool touch = da.u_min <= db.u_max + gap && db.u_min <= da.u_max + gap && da.v_min <= db.v_max + gap &&
                         db.v_min <= da.v_max + gap;
      if (touch && (single[a].center - single[b].center).norm() < options_.fragment_gate_m) root[find(b)] = find(a);
    }
  }
  std::vector<Segment> out;
  for (size_t k = 0; k < detections.size(); ++k) {
    if (!usable[k] || find(k) != k) continue;
    std::vector<int> group;
    for (size_t j = 0; j < detections.size(); ++j) {  // the root need not be its set's first
      if (usable[j] && find(j) == k) group.push_back(static_cast<int>(j));
    }
    if (group.size() == 1) {
      out.push_back(single[k]);
      continue;
    }
    DetectionView fused = detections[k];
    std::vector<uint16_t> values;
    for (int j : group) {
      const auto& d = detections[j];
      fused.u_min = std::min(fused.u_min, d.u_min);
      fused.v_min = std::min(fused.v_min, d.v_min);
      fused.u_max = std::max(fused.u_max, d.u_max);
      fused.v_max = std::max(fused.v_max, d.v_max);
      fused.score = std::max(fused.score, d.score);
      values.push_back(d.mask_value);
    }
    Segment s;
    if (!ExtractSegment(frame, fused, values, mask, &s)) {
      // The union's interior weighting differs from its parts' and may find too little depth
      // where each part had enough: keep the parts rather than lose the object.
      for (int j : group) out.push_back(single[j]);
      continue;
    }
    s.detections = group;
    out.push_back(s);
  }
  return out;
}

bool GeometricProposer::ProcessFrame(Memory* memory, const FrameView& frame, const std::vector<DetectionView>& detections,
                                     const uint16_t* mask, FrameReport* report, std::string* error) {
  *report = FrameReport{};
  const std::vector<Segment> segs = Segments(frame, detections, mask);
  report->segments = static_cast<int>(segs.size());

  std::vector<const Entity*> ents;
  for (const auto& [id, e] : memory->entities()) {
    if (!e.is_static && e.state != EntityState::kHeld) ents.push_back(&e);
  }
  const double kForbidden = 1e9;
  std::vector<std::vector<double>> cost(segs.size(), std::vector<double>(ents.size(), kForbidden));
  for (size_t i = 0; i < segs.size(); ++i) {
    for (size_t j = 0; j < ents.size(); ++j) {
      const double d = (segs[i].center - ents[j]->centroid).norm();
      if (segs[i].label == ents[j]->category ? d < options_.association_gate_m : d < options_.relabel_gate_m) {
        cost[i][j] = segs[i].label == ents[j]->category ? d : d + 0.1;
      }
    }
  }
  const std::vector<int> assign = SolveAssignment(cost, kForbidden);

  std::vector<Op> ops;
  // After the batch is applied: per entity id, the centroid to set; per Add op index, the track.
  std::map<uint32_t, Eigen::Vector3d> refined;
  std::map<size_t, Track> new_tracks;
  std::map<size_t, std::vector<int>> add_detection;  // Add op index -> detection indices
  std::set<uint32_t> matched;
  for (size_t i = 0; i < segs.size(); ++i) {
    if (assign[i] < 0) continue;
    const Entity& e = *ents[assign[i]];
    matched.insert(e.id);
    ++report->matched;
    for (int d : segs[i].detections) report->detection_entity.push_back({d, e.id});
    Track& t = tracks_[e.id];
    const double gate = std::max(options_.moved_m, options_.moved_extent_share * t.largest_extent_m);
    const bool moved = (segs[i].center - e.centroid).norm() > gate;
    if (moved) t = Track{};
    Observe(&t, segs[i]);
    t.misses = 0;
    const std::string category = Category(t);
    const Eigen::Vector3d est = Estimate(*memory, t);
    std::string rel, target;
    InferRelation(*memory, est, &rel, &target);
    if (moved || category != e.category || rel != e.relation || target != e.target) {
      ops.push_back({OpKind::kUpdate, e.id, segs[i].u, segs[i].v, FormatDescription({category, EntityState::kNone, rel, target})});
    } else {
      memory->MarkSeen(e.id, frame.seq);
    }
    refined[e.id] = est;
  }

  // Negative evidence for the entities this frame should have shown.
  std::map<uint32_t, int> missing;  // id -> misses, for those absent where they should be
  for (const Entity* e : ents) {
    if (matched.count(e->id)) continue;
    Track& t = tracks_[e->id];
    if (acting_on_.count(e->id)) continue;
    if (!ExpectedVisible(*memory, *e, t, frame)) continue;
    ++t.misses;
    missing[e->id] = t.misses;
  }

  // New sightings: confirm candidates seen twice; a confirmed one that matches a missing entity of
  // its category is that entity, moved.
  std::set<uint32_t> moved_here;
  for (size_t i = 0; i < segs.size(); ++i) {
    if (assign[i] >= 0) continue;
    Candidate* c = nullptr;
    for (auto& cand : candidates_) {
      if (cand.segment.label == segs[i].label && (cand.segment.center - segs[i].center).norm() < options_.candidate_gate_m &&
          cand.last_frame != frame.seq) {
        c = &cand;
        break;
      }
    }
    if (c) {
      ++c->sightings;
      c->last_frame = frame.seq;
      c->segment = segs[i];
      c->views.push_back(segs[i]);
    } else {
      candidates_.push_back({segs[i], 1, frame.seq, {segs[i]}});
      c = &candidates_.back();
    }
    // A label the robot's checks often found nothing behind needs one more sighting.
    const bool doubtful = labels_ && labels_->GoneRate(segs[i].label).value_or(0.0) >= options_.gone_gate;
    if (c->sightings < options_.min_sightings + (doubtful ? 1 : 0)) continue;
    Track t;
    for (const auto& view : c->views) Observe(&t, view);
    uint32_t moved_id = 0;
    int most = 0;
    for (const auto& [id, misses] : missing) {
      const Entity* e = memory->Find(id);
      if (e && e->category == segs[i].label && !moved_here.count(id) && misses > most) {
        most = misses;
        moved_id = id;
      }
    }
    const Eigen::Vector3d est = Estimate(*memory, t);
    std::string rel, target;
    InferRelation(*memory, est, &rel, &target);
    // The candidate's views all carry its label; with a label model, what that label turns out to be.
    const std::string desc = FormatDescription({Category(t), EntityState::kNone, rel, target});
    if (moved_id) {
      for (int d : segs[i].detections) report->detection_entity.push_back({d, moved_id});
      moved_here.insert(moved_id);
      tracks_[moved_id] = t;
      refined[moved_id] = est;
      ops.push_back({OpKind::kUpdate, moved_id, segs[i].u, segs[i].v, desc});
    } else {
      new_tracks[ops.size()] = t;
      add_detection[ops.size()] = segs[i].detections;
      ops.push_back({OpKind::kAdd, 0, segs[i].u, segs[i].v, desc});
    }
    c->sightings = -1;  // consumed
  }
  for (const auto& [id, misses] : missing) {
    if (misses >= options_.remove_after_misses && !moved_here.count(id)) ops.push_back({OpKind::kRemove, id});
  }
  candidates_.erase(std::remove_if(candidates_.begin(), candidates_.end(),
                                   [&](const Candidate& c) {
                                     return c.sightings < 0 || frame.seq - c.last_frame > static_cast<uint64_t>(options_.candidate_ttl_frames);
                                   }),
                    candidates_.end());

  if (!ops.empty() && !memory->Apply(&ops, frame, error)) return false;
  for (size_t k = 0; k < ops.size(); ++k) {
    if (ops[k].kind == OpKind::kRemove) ForgetTrack(ops[k].id);
    if (ops[k].kind == OpKind::kAdd) {
      for (int d : add_detection[k]) report->detection_entity.push_back({d, ops[k].id});
      tracks_[ops[k].id] = new_tracks[k];
      refined[ops[k].id] = Estimate(*memory, new_tracks[k]);
    }
  }
  for (const auto& [id, c] : refined) {
    memory->SetCentroid(id, c);
    memory->SetConfidence(id, Confidence(tracks_[id]));
  }
  // Entities given segments of their own in one frame are distinct objects (see MergeTwins).
  std::set<uint32_t> given;
  for (const auto& [d, id] : report->detection_entity) given.insert(id);
  for (uint32_t a : given) {
    for (uint32_t b : given) {
      if (a != b) ++tracks_[a].codetected[b];
    }
  }
  report->ops = ops;
  return MergeTwins(memory, frame, given, report, error);
}

bool GeometricProposer::MergeTwins(Memory* memory, const FrameView& frame, const std::set<uint32_t>& given,
                                   FrameReport* report, std::string* error) {
  if (options_.merge_gate_m <= 0) return true;
  std::vector<const Entity*> ents;
  for (const auto& [id, e] : memory->entities()) {
    if (!e.is_static && e.state != EntityState::kHeld && !acting_on_.count(id)) ents.push_back(&e);
  }
  // Entities of one category merge: pairs are taken within each category's run (ids ascending
  // within it, as before grouping), not over every pair in the memory. With a label model, also
  // entities of two categories it says are confused (ProposerOptions::confused_share).
  std::stable_sort(ents.begin(), ents.end(), [](const Entity* a, const Entity* b) { return a->category < b->category; });
  const bool across = labels_ != nullptr;
  const auto confused = [&](const std::string& a, const std::string& b) {
    return std::max(labels_->TruthShare(a, b), labels_->TruthShare(b, a)) >= options_.confused_share;
  };
  const auto weight = [&](uint32_t id) {
    double w = 0;
    if (const Track* t = FindTrack(id))
      for (const auto& [label, v] : t->votes) w += v;
    return w;
  };
  std::vector<Op> ops;
  std::set<uint32_t> gone, kept;
  for (size_t a = 0; a < ents.size(); ++a) {
    for (size_t b = a + 1; b < ents.size() && (across || ents[b]->category == ents[a]->category); ++b) {
      const Entity& ea = *ents[a];
      const Entity& eb = *ents[b];
      if (gone.count(ea.id) || gone.count(eb.id)) continue;
      if (ea.category != eb.category && !confused(ea.category, eb.category)) continue;
      if ((ea.centroid - eb.centroid).norm() >= options_.merge_gate_m) continue;
      if (given.count(ea.id) && given.count(eb.id)) continue;  // two objects in this very view
      if (const Track* ta = FindTrack(ea.id)) {
        const auto it = ta->codetected.find(eb.id);
        if (it != ta->codetected.end() && it->second >= options_.merge_codetected_frames) continue;
      }
      // The entity with more evidence stays and takes the other's views and votes.
      const bool keep_a = weight(ea.id) >= weight(eb.id);
      const uint32_t keep = keep_a ? ea.id : eb.id, drop = keep_a ? eb.id : ea.id;
      Track& k = tracks_[keep];
      const Track& x = tracks_[drop];
      // As in Observe: views cut by the image border place nothing once a whole view exists.
      const bool partial_k = options_.whole_views_place && k.whole_views == 0 && x.whole_views > 0;
      const bool partial_x = options_.whole_views_place && x.whole_views == 0 && k.whole_views > 0;
      if (partial_k) {
        k.observations.clear();
        k.view_sizes.clear();
      }
      if (!partial_x) {
        k.observations.insert(k.observations.end(), x.observations.begin(), x.observations.end());
        k.view_sizes.insert(k.view_sizes.end(), x.view_sizes.begin(), x.view_sizes.end());
      }
      KeepLastViews(&k);
      k.whole_views += x.whole_views;
      for (const auto& [label, v] : x.votes) k.votes[label] += v;
      for (const auto& [label, v] : x.scored) k.scored[label] += v;
      for (const auto& [label, v] : x.label_evidence) k.label_evidence[label] += v;
      for (const auto& [id, n] : x.codetected) k.codetected[id] += n;
      k.misses = std::min(k.misses, x.misses);
      gone.insert(drop);
      kept.insert(keep);
      ops.push_back({OpKind::kRemove, drop});
      for (auto& [d, id] : report->detection_entity) {
        if (id == drop) id = keep;
      }
    }
  }
  if (ops.empty()) return true;
  if (!memory->Apply(&ops, frame, error)) return false;  // Removes of entities just listed: cannot fail
  for (uint32_t id : gone) ForgetTrack(id);
  for (uint32_t id : kept) {
    if (gone.count(id)) continue;  // kept once, then merged into a third
    const Track& t = tracks_[id];
    const Eigen::Vector3d est = Estimate(*memory, t);
    memory->SetCentroid(id, est);
    memory->SetConfidence(id, Confidence(t));
    // The merged views may put it on other furniture. No pixel: the position is the refinement's.
    const Entity& e = *memory->Find(id);
    // The merged votes may name another category (only when categories merged).
    Description d{across ? Category(t) : e.category, e.state, "", ""};
    InferRelation(*memory, est, &d.relation, &d.target);
    if (d.category != e.category || d.relation != e.relation || d.target != e.target) {
      memory->SetDescription(id, d);
      ops.push_back({OpKind::kUpdate, id, -1, -1, FormatDescription(d)});
    }
  }
  report->ops.insert(report->ops.end(), ops.begin(), ops.end());
  return true;
}

const GeometricProposer::Track* GeometricProposer::FindTrack(uint32_t id) const {
  const auto it = tracks_.find(id);
  return it == tracks_.end() ? nullptr : &it->second;
}

void GeometricProposer::ForgetTrack(uint32_t id) {
  tracks_.erase(id);
  for (auto& [other, t] : tracks_) t.codetected.erase(id);
}

std::vector<Op> GeometricProposer::ApplyFailedPick(Memory* memory, const std::string& name, const std::string& category) {
  const Entity* e = memory->FindActedOn(name);
  if (!e || category.empty() || category == e->category) return {};
  Outvote(memory, e->id, category);
  const Description d{category, e->state, e->relation, e->target};
  const uint32_t id = e->id;
  memory->SetDescription(id, d);
  return {{OpKind::kUpdate, id, -1, -1, FormatDescription(d)}};
}

std::vector<Op> GeometricProposer::ApplyAction(Memory* memory, const std::string& skill, const std::vector<std::string>& args) {
  std::vector<Op> out;
  auto update = [&](const Entity& e, const Description& d) {
    memory->SetDescription(e.id, d);
    out.push_back({OpKind::kUpdate, e.id, -1, -1, FormatDescription(d)});
  };
  if (skill == "pick" && !args.empty()) {
    // The entity picked, even if views renamed it while the pick was under way (its label
    // re-voted to a look-alike): losing it would leave the hand full and the memory empty.
    const Entity* e = memory->FindActedOn(args[0]);
    if (e) {
      Track& t = tracks_[e->id];
      t.misses = 0;
      // A pick succeeds only on an object of the commanded category (the simulator's arm; see
      // the simplifications in docs/world.md): the hand holds what the planner named (one of the
      // labels views voted for), whatever the views voted since.
      std::string category = e->category;
      for (const auto& [label, v] : t.votes) {
        if (label != category && Memory::EntityName(label, e->id) == args[0]) {
          category = label;
          break;
        }
      }
      if (category != e->category) Outvote(memory, e->id, category);
      update(*e, {category, EntityState::kHeld, "", ""});
    }
  } else if (skill == "place" && args.size() == 3) {
    const Entity* e = memory->FindActedOn(args[0]);
    if (!e || e->state != EntityState::kHeld) {
      for (const auto& [id, x] : memory->entities()) {
        if (x.state == EntityState::kHeld) e = &x;
      }
    }
    const Furniture* f = memory->FindFurniture(args[2]);
    if (e && f) {
      const bool in = args[1] != "on";
      // An arm puts things down on its own side: the top's point nearest the base, a little in.
      Eigen::Vector2d xy = f->box.center().head<2>();
      if (have_base_) {
        const Eigen::Vector2d lo = f->box.min().head<2>() + Eigen::Vector2d::Constant(0.15);
        const Eigen::Vector2d hi = f->box.max().head<2>() - Eigen::Vector2d::Constant(0.15);
        xy = last_base_.translation().head<2>().cwiseMax(lo.cwiseMin(hi)).cwiseMin(hi.cwiseMax(lo));
      }
      const Eigen::Vector3d c = in ? Eigen::Vector3d(f->box.center()) : Eigen::Vector3d(xy.x(), xy.y(), f->box.max().z() + 0.05);
      const uint32_t id = e->id;
      update(*e, {e->category, EntityState::kNone, in ? "in" : "on", f->id});
      memory->SetCentroid(id, c);
      tracks_[id] = Track{};  // its old observations were of another place
    }
  } else if ((skill == "open" || skill == "close") && !args.empty()) {
    const Entity* e = memory->FindByName(args[0]);
    if (e && e->is_static) {
      memory->SetFurnitureOpen(e->name, skill == "open");
      update(*e, {e->category, skill == "open" ? EntityState::kOpen : EntityState::kClosed, "", ""});
    }
  }
  if (!out.empty()) memory->BumpVersion();
  return out;
}

void GeometricProposer::OnRobotPose(Memory* memory, const Eigen::Isometry3d& world_T_base) {
  last_base_ = world_T_base;
  have_base_ = true;
  std::vector<uint32_t> held;
  for (const auto& [id, e] : memory->entities()) {
    if (e.state == EntityState::kHeld) held.push_back(id);
  }
  // The gripper holds things ahead of the base at arm height.
  for (uint32_t id : held) memory->SetCentroid(id, world_T_base * Eigen::Vector3d(0.3, 0.0, 0.8));
}

bool GeometricProposer::MedianCentroidOf(uint32_t id, Eigen::Vector3d* out) const {
  auto it = tracks_.find(id);
  if (it == tracks_.end() || it->second.observations.empty()) return false;
  *out = MedianCentroid(it->second.observations);
  return true;
}

bool GeometricProposer::MeanCentroidOf(uint32_t id, Eigen::Vector3d* out) const {
  auto it = tracks_.find(id);
  if (it == tracks_.end() || it->second.mean_n == 0) return false;
  *out = it->second.mean;
  return true;
}

}  // namespace mnemo::memory
