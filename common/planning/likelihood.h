#pragma once
// Success probabilities P_S for object search: the chance that a receptacle of a type, in a room
// of a type, holds an object of a type. Providers: learned (Beta-Bernoulli counts with back-off,
// fitted from what searches revealed), table (a user's prior file), uniform. The planner never
// reads the simulator's generating tables.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>

#include "planning/label_model.h"
#include "planning/miss_model.h"

namespace mnemo::records {
class LikelihoodModel;
}

namespace mnemo::planning {

class LikelihoodProvider {
 public:
  virtual ~LikelihoodProvider() = default;
  /// In [0, 1].
  virtual double P(const std::string& room_type, const std::string& receptacle_type, const std::string& object_type) const = 0;
  virtual std::string name() const = 0;
  /// "All the X" goals: the expected number of instances of X in a home that has at least one,
  /// when the provider has learned it (the stopping model); nullopt otherwise.
  virtual std::optional<double> ExpectedInstances(const std::string& object_type) const {
    (void)object_type;
    return std::nullopt;
  }
  /// The policy's perception model: the share of what is on or in furniture of this type that
  /// one look misses (MissModel), when it has learned one; nullopt otherwise.
  virtual std::optional<double> MissRate(const std::string& receptacle_type) const {
    (void)receptacle_type;
    return std::nullopt;
  }
};

/// Beta-Bernoulli counts per (room, receptacle, object), (receptacle, object) and (object), each
/// level shrunk towards the coarser one: p = (found + k p_coarser) / (searched + k).
class LearnedLikelihood : public LikelihoodProvider {
 public:
  struct Options {
    double backoff_strength = 2.0;
    double prior_found = 0.5, prior_searched = 5.0;  ///< the object-level prior: 0.1
    /// Pseudo-observations (one per object type per search) pulling a receptacle type's
    /// richness towards the average; 0 turns the richness level off.
    double richness_strength = 30.0;
    double instance_prior_tasks = 2.0;
  };
  LearnedLikelihood() = default;
  explicit LearnedLikelihood(const Options& o) : options_(o) {}

  /// One search outcome: the receptacle did (found) or did not hold the object type.
  void Observe(const std::string& room_type, const std::string& receptacle_type, const std::string& object_type, bool found);
  double P(const std::string& room_type, const std::string& receptacle_type, const std::string& object_type) const override;
  std::string name() const override { return "learned"; }

  /// One "all" task's outcome: the home held `instances` of the type.
  void ObserveInstances(const std::string& object_type, double instances);
  /// Gamma-Poisson shrinkage of the type's mean count towards the mean over all types
  /// (instance_prior_tasks pseudo-tasks); nullopt before any "all" task was learned from.
  std::optional<double> ExpectedInstances(const std::string& object_type) const override;
  /// The perception model that travels with the policy (records::LikelihoodModel.perception).
  MissModel& miss() { return miss_; }
  const MissModel& miss() const { return miss_; }
  std::optional<double> MissRate(const std::string& receptacle_type) const override { return miss_.Rate(receptacle_type); }
  /// The perception model's labels: what the memory's entities turned out to be (the memory reads it).
  LabelModel& labels() { return labels_; }
  const LabelModel& labels() const { return labels_; }

  void ToProto(records::LikelihoodModel* out) const;
  /// False with `error` on an unknown format version or bad counts.
  bool FromProto(const records::LikelihoodModel& in, std::string* error);
  size_t size() const { return counts_.size(); }
  size_t instance_types() const { return instances_.size(); }

 private:
  struct Count {
    double found = 0, searched = 0;
  };
  using Key = std::tuple<std::string, std::string, std::string>;
  void DeriveRichness();

  Options options_;
  std::map<Key, Count> counts_;
  // Derived from counts_ (never stored): per receptacle type over all object types, and overall.
  std::map<std::string, Count> richness_;
  Count overall_;
  struct Instances {
    double tasks = 0, instances = 0;
  };
  std::map<std::string, Instances> instances_;
  MissModel miss_;
  LabelModel labels_;
};

/// A policy file: a LikelihoodModel in protobuf text format (a planner's likelihood_file, a
/// memory's perception_file), read into `model` and `learned`. False with `error` naming the
/// file and what is wrong (it cannot be opened, does not parse, or holds bad counts).
bool LoadPolicyText(const std::string& path, records::LikelihoodModel* model, LearnedLikelihood* learned, std::string* error);

/// A user's prior: text lines "ReceptacleType ObjectType p" ('#' comments); unknown pairs get
/// `default_p`.
class TableLikelihood : public LikelihoodProvider {
 public:
  /// nullptr with `error` ("file:line: ...") on a malformed file.
  static std::unique_ptr<TableLikelihood> Load(const std::string& path, double default_p, std::string* error);
  double P(const std::string&, const std::string& receptacle_type, const std::string& object_type) const override;
  std::string name() const override { return "table"; }

 private:
  std::map<std::pair<std::string, std::string>, double> p_;
  double default_p_ = 0.05;
};

class UniformLikelihood : public LikelihoodProvider {
 public:
  explicit UniformLikelihood(double p = 0.1) : p_(p) {}
  double P(const std::string&, const std::string&, const std::string&) const override { return p_; }
  std::string name() const override { return "uniform"; }

 private:
  double p_;
};

}  // namespace mnemo::planning
