#pragma once
// What an entity the memory holds under a label turns out to be, learned from the robot's own
// checks of its entities (records::LabelCount), never from the simulator's truth: how often
// nothing of it is there when the robot comes to look (a phantom, or an object a look from there
// misses), and, when something is, which category it is. The trainer fits it from the feedback
// records and publishes it inside the policy's perception model; the memory reads it for its
// label posteriors, its Add evidence and its confidence.
//
// Both are shrinkage estimates. A label's gone share = (gone + k p) / (checked + k), with p the
// overall share shrunk in turn towards a prior; a label's truth share for category c =
// (n(c) + k [c = label]) / (n + k): with no evidence, an entity is what its label says.
#include <functional>
#include <map>
#include <optional>
#include <string>

namespace mnemo::records {
class PerceptionModel;
}

namespace mnemo::planning {

class LabelModel {
 public:
  struct Options {
    double gone_prior = 0.1;           ///< the overall gone share before any check
    double gone_prior_strength = 4;    ///< ... worth this many checks
    double gone_backoff_strength = 8;  ///< a label's share shrinks towards the overall with this many
    double truth_prior_strength = 4;   ///< picks' worth of "it is what its label says"
  };
  LabelModel() = default;
  explicit LabelModel(const Options& o) : options_(o) {}

  /// The robot checked an entity held under `label` (a visit to its furniture, or a pick):
  /// `gone` when nothing of it was there.
  void ObserveCheck(const std::string& label, bool gone);
  /// A pick or a relabel said an entity held under `label` was a `category` (`label` itself when
  /// the pick ran).
  void ObserveTruth(const std::string& label, const std::string& category);

  /// P(nothing there | the memory holds an entity under `label`), in [0, 1]; nullopt before any
  /// check was learned.
  std::optional<double> GoneRate(const std::string& label) const;
  /// P(it is a `category` | held under `label`, and something is there), in [0, 1]; sums to 1
  /// over `label` and the categories ForEachTruth names.
  double TruthShare(const std::string& label, const std::string& category) const;
  /// Calls `f(category, share)` for `label` itself and every category its picks and relabels named.
  void ForEachTruth(const std::string& label, const std::function<void(const std::string&, double)>& f) const;

  bool empty() const { return overall_checked_ <= 0 && truths_.empty(); }
  double checks() const { return overall_checked_; }
  /// Picks and relabels that said what an entity was, over all labels.
  double truths() const;

  /// Writes the label counts and options into `out` (its miss counts untouched; format version 1).
  void ToProto(records::PerceptionModel* out) const;
  /// False with `error` on negative or non-finite counts (naming the label), gone > checked or
  /// non-positive strengths. An unknown format version is the miss model's to refuse.
  bool FromProto(const records::PerceptionModel& in, std::string* error);

 private:
  struct Count {
    double checked = 0, gone = 0;
    std::map<std::string, double> truth;  // category -> picks and relabels that said it
    double truth_total = 0;
  };
  Options options_;
  double overall_checked_ = 0, overall_gone_ = 0;
  std::map<std::string, Count> truths_;  // by label
};

}  // namespace mnemo::planning
