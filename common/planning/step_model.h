#pragma once
// The step-success (reward) model: P(a candidate step reaches its target state | what the robot
// knew when it chose it), logistic in the step's features. The trainer fits it from the judge's
// step values (one example per judged step) and from sibling preference pairs (Bradley-Terry:
// P(the step that succeeded from a state beats the one that failed from it) = sigma(w.(x_b -
// x_w))), both in one penalised likelihood, minimised with Ceres' L-BFGS. The planner scores its
// choices with it (which instance to fetch, whether a failed fetch is worth a second try, whether
// to look from the receptacle first). The features come from what the robot's memory held, never
// from the simulator's truth, and the trainer computes them from an EpisodeRecord exactly as the
// planner does from its memory view.
#include <map>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace mnemo::records {
class StepSuccessModel;
}

namespace mnemo::planning {

/// What a step does. The planner chooses searches (navigate to furniture), verifies (a look from
/// an object's receptacle before its fetch), fetches (navigate + pick), deliveries (+ place) and
/// done; a finder's step navigates to an object (find); the language-model planner's steps are
/// programs of its own (llm). kNone: a step no model scores (explore, wait).
enum class StepKind { kNone, kSearch, kVerify, kFetch, kDeliver, kFind, kDone, kLlm };
/// "search", "verify", "fetch", "deliver", "find", "done", "llm" ("" for kNone): the names the
/// step model's features ("kind:search") and the counters use.
const char* StepKindName(StepKind k);
std::ostream& operator<<(std::ostream& os, StepKind k);

/// A candidate step, as the planner sees it when it chooses.
struct StepFeatures {
  StepKind kind = StepKind::kFetch;  ///< fetch, deliver, search or find
  std::string category;      ///< the object's type ("Mug"), "" for a search
  int observations = 0;      ///< the memory entity's sightings (views that voted for it)
  double confidence = 1;     ///< the memory's certainty of its category, 0..1 (memory.h Entity)
  double distance_m = 0;     ///< travel to the step's goal, metres
  bool retry = false;        ///< an earlier step for this object failed in this episode
  bool looked = false;       ///< the robot stood at the object's receptacle earlier in this episode
  bool inside = false;       ///< in a container (relation "in")
  int clutter = 0;           ///< other objects the memory places on or in the same receptacle
};

/// The features' names and values (sparse; "bias" always 1). Fetch is the reference kind.
std::vector<std::pair<std::string, double>> Encode(const StepFeatures& f);

class StepSuccessModel {
 public:
  struct Example {
    StepFeatures x;
    bool success = false;
  };
  /// From one state: `better` reached its target, `worse` (tried first) did not.
  struct Pair {
    StepFeatures better, worse;
  };
  struct FitOptions {
    /// Gaussian priors (precisions) on the weights: the few structural features (retry,
    /// distance, ...) are shared by every step and need little; the many category features see
    /// a handful of steps each and are held nearer 0. The bias has none.
    double l2 = 0.1;
    double category_l2 = 1.0;
    double pair_weight = 1.0;   ///< a pair's log-likelihood against an example's
    int max_iterations = 200;
  };
  struct FitReport {
    bool converged = false;
    double mean_log_loss = 0;   ///< over the examples, nats
    int iterations = 0;
  };

  /// P(success) in (0, 1); an empty model says 0.5.
  double P(const StepFeatures& f) const;
  bool empty() const { return weights_.empty(); }
  double weight(const std::string& feature) const;
  const std::map<std::string, double>& weights() const { return weights_; }
  int examples() const { return examples_; }
  int pairs() const { return pairs_; }

  /// Maximum a posteriori fit; an empty model without examples or pairs.
  static StepSuccessModel Fit(const std::vector<Example>& examples, const std::vector<Pair>& pairs,
                              const FitOptions& options, FitReport* report = nullptr);

  void ToProto(records::StepSuccessModel* out) const;
  /// False with `error` (naming the feature) on an unknown format or a non-finite weight.
  bool FromProto(const records::StepSuccessModel& in, std::string* error);

 private:
  std::map<std::string, double> weights_;
  int examples_ = 0, pairs_ = 0;
  double mean_log_loss_ = 0;
};

}  // namespace mnemo::planning
