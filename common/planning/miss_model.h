#pragma once
// How often the robot's look at a piece of furniture misses an object on or in it, learned from
// what its looks from the other side found (records::PerceptionModel). The planner values a
// second look with it: a look at furniture expected to hold lambda more objects of a goal's type
// is expected to find rate x lambda that the first look missed.
//
// The estimate: the first look sees each of the lambda objects there with 1 - m, so it saw
// lambda (1 - m); a look from the other side, missing each with m too, finds lambda m (1 - m) of
// the rest. found / seen estimates m, without knowing lambda. (The other side is a viewpoint of
// its own; where it misses less, found / seen is lower than m and the estimate errs on the side
// of fewer second looks.)
#include <map>
#include <optional>
#include <string>

namespace mnemo::records {
class PerceptionModel;
}

namespace mnemo::planning {

class MissModel {
 public:
  struct Options {
    double prior = 0.05;          ///< the overall rate before any look
    double prior_strength = 4;    ///< ... worth this many objects seen
    double backoff_strength = 8;  ///< a furniture type's rate shrinks towards the overall with this many
  };
  MissModel() = default;
  explicit MissModel(const Options& o) : options_(o) {}

  /// One look from the other side at furniture of `receptacle_type`: `seen` objects the memory
  /// held there before it, `found` that it added.
  void ObserveLook(const std::string& receptacle_type, int seen, int found);
  /// The miss rate at furniture of the type, in [0, 1]; nullopt before any look was learned.
  std::optional<double> Rate(const std::string& receptacle_type) const;
  double looks() const { return overall_.looks; }

  void ToProto(records::PerceptionModel* out) const;
  /// False with `error` on an unknown format version, negative counts or non-positive strengths.
  bool FromProto(const records::PerceptionModel& in, std::string* error);

 private:
  struct Count {
    double looks = 0, seen = 0, found = 0;
  };
  Options options_;
  Count overall_;
  std::map<std::string, Count> by_type_;
};

}  // namespace mnemo::planning
