#pragma once
// Perception metrics of the EPM paper (§5.1): at each time t the graph of M^t (nodes: entities,
// edges: object-furniture relations) against the ground-truth graph of what has been observable
// so far; nodes matched one-to-one (Hungarian on distance) when names match and they are closer
// than 0.5 m; precision, recall and F1 for nodes and edges, averaged over time.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "memory.h"

namespace mnemo::memory {

struct GroundTruthObject {
  std::string id;
  std::string type;        ///< compared with Entity::category
  Eigen::Vector3d position;
  std::string relation;    ///< "on" | "in" | "held"
  std::string parent;      ///< furniture id; empty when held
};

struct GraphScores {
  int gt_nodes = 0, pred_nodes = 0, tp_nodes = 0;
  int gt_edges = 0, pred_edges = 0, tp_edges = 0;
  double node_precision() const { return pred_nodes ? double(tp_nodes) / pred_nodes : 1.0; }
  double node_recall() const { return gt_nodes ? double(tp_nodes) / gt_nodes : 1.0; }
  double edge_precision() const { return pred_edges ? double(tp_edges) / pred_edges : 1.0; }
  double edge_recall() const { return gt_edges ? double(tp_edges) / gt_edges : 1.0; }
  static double F1(double p, double r) { return p + r > 0 ? 2 * p * r / (p + r) : 0.0; }
  double node_f1() const { return F1(node_precision(), node_recall()); }
  double edge_f1() const { return F1(edge_precision(), edge_recall()); }
};

/// Which entity each ground-truth object was matched to (for explaining the errors).
struct GraphMatch {
  std::vector<uint32_t> entity_ids;  ///< the movable entities scored, in the order `gt_to_pred` indexes
  std::vector<int> gt_to_pred;       ///< per ground-truth object: index into entity_ids, -1 unmatched
};

/// Scores M^t against the observable ground truth. Objects only: the furniture of M^0 comes from
/// the static map and would match trivially. `max_distance_m` is the paper's 0.5 m.
GraphScores ScoreGraph(const Memory& memory, const std::vector<GroundTruthObject>& observable,
                       double max_distance_m = 0.5, GraphMatch* match = nullptr);

/// Mean of P/R/F1 over the time steps added (steps with neither ground truth nor predictions are
/// skipped: nothing to score).
class MetricsOverTime {
 public:
  void Add(const GraphScores& s);
  int steps() const { return steps_; }
  double node_precision() const { return steps_ ? np_ / steps_ : 0; }
  double node_recall() const { return steps_ ? nr_ / steps_ : 0; }
  double node_f1() const { return steps_ ? nf_ / steps_ : 0; }
  double edge_precision() const { return edge_steps_ ? ep_ / edge_steps_ : 0; }
  double edge_recall() const { return edge_steps_ ? er_ / edge_steps_ : 0; }
  double edge_f1() const { return edge_steps_ ? ef_ / edge_steps_ : 0; }

 private:
  int steps_ = 0, edge_steps_ = 0;
  double np_ = 0, nr_ = 0, nf_ = 0, ep_ = 0, er_ = 0, ef_ = 0;
};

}  // namespace mnemo::memory
