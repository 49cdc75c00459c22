#include "perception_metrics.h"

#include "core/hungarian.h"

namespace mnemo::memory {

GraphScores ScoreGraph(const Memory& memory, const std::vector<GroundTruthObject>& gt, double max_distance_m,
                       GraphMatch* match) {
  GraphScores s;
  std::vector<const Entity*> pred;
  for (const auto& [id, e] : memory.entities()) {
    if (!e.is_static) pred.push_back(&e);
  }
  s.gt_nodes = static_cast<int>(gt.size());
  s.pred_nodes = static_cast<int>(pred.size());
  const double kForbidden = 1e9;
  std::vector<std::vector<double>> cost(gt.size(), std::vector<double>(pred.size(), kForbidden));
  for (size_t i = 0; i < gt.size(); ++i) {
    for (size_t j = 0; j < pred.size(); ++j) {
      const double d = (gt[i].position - pred[j]->centroid).norm();
      if (gt[i].type == pred[j]->category && d < max_distance_m) cost[i][j] = d;
    }
  }
  const auto assign = SolveAssignment(cost, kForbidden);
  if (match) {
    match->entity_ids.clear();
    for (const Entity* e : pred) match->entity_ids.push_back(e->id);
    match->gt_to_pred.assign(assign.begin(), assign.end());
  }
  for (size_t i = 0; i < gt.size(); ++i) {
    const bool gt_edge = !gt[i].parent.empty() && gt[i].relation != "held";
    s.gt_edges += gt_edge;
    if (assign[i] < 0) continue;
    ++s.tp_nodes;
    const Entity& e = *pred[assign[i]];
    if (gt_edge && !e.relation.empty() && e.target == gt[i].parent && e.relation == gt[i].relation) ++s.tp_edges;
  }
  for (const Entity* e : pred) s.pred_edges += !e->relation.empty();
  return s;
}

void MetricsOverTime::Add(const GraphScores& s) {
  if (s.gt_nodes > 0 || s.pred_nodes > 0) {
    ++steps_;
    np_ += s.node_precision();
    nr_ += s.node_recall();
    nf_ += s.node_f1();
  }
  if (s.gt_edges > 0 || s.pred_edges > 0) {
    ++edge_steps_;
    ep_ += s.edge_precision();
    er_ += s.edge_recall();
    ef_ += s.edge_f1();
  }
}

}  // namespace mnemo::memory
