#pragma once
// The planner core (no DDS): task goals + what the memory knows -> the next step (a short program
// of skill calls with its target state), until the goals hold or nothing is left to try.
// Rearrangement and multi-object goals: find each needed object (model-based search over the
// unsearched receptacles), pick it, bring it, open closed containers, place it. A receptacle
// searched once is not searched again.
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/entity_state.h"
#include "core/failure_cause.h"
#include "planning/likelihood.h"
#include "planning/object_search.h"
#include "planning/program.h"
#include "planning/receptacle_map.h"
#include "planning/step_model.h"

namespace mnemo::planner {

using planning::StepKind;  // the planner's steps are what the step-success model scores

/// A goal predicate: on/within(subject type, target type), found(subject type); `all`: every
/// instance of the subject.
struct Goal {
  std::string predicate;
  std::string subject;
  std::string target;
  bool all = false;
};

/// What the planner reads from the memory.
struct KnownObject {
  std::string name;       ///< memory entity name, "mug_12"
  std::string category;   ///< "Mug"
  Eigen::Vector3d centroid;
  EntityState state = EntityState::kNone;  ///< kHeld when in the hand
  std::string relation;   ///< "on" | "in" | ""
  std::string target;     ///< receptacle id
  int observations = 0;   ///< views that voted for the entity
  double confidence = 1;  ///< the memory's certainty of the category, 0..1
};

struct MemoryView {
  std::vector<KnownObject> objects;
  std::map<std::string, bool> open;  ///< openable receptacle id -> open
};

struct Step {
  std::vector<planning::Call> calls;
  std::vector<planning::Call> target;  ///< predicates the step should make true
  StepKind kind = StepKind::kNone;     ///< search, verify, fetch, deliver, done (llm: the LLM planner's)
  /// Receptacle index this step searches: a search's, or a delivery's that succeeds (it stood at
  /// the receptacle's approach point and saw what it holds); -1 none. A pick is no search: it
  /// stood by the object and saw only part of a large receptacle.
  int searched = -1;
  std::string object;                  ///< the object a fetch (or its verify) is for
  std::string category;                ///< its type, as the memory had it
  /// The map's path estimate from the robot to where the step goes (metres; -1 none): the
  /// step-success model's distance feature as the planner saw it (Action::planned_distance_m).
  double planned_distance_m = -1;
  /// Objects the step-success model gave up on while this step was chosen (their retry was
  /// predicted to fail), for the planner's counters.
  int given_up = 0;
};

/// When an "all the X" goal stops searching once at least one X was found.
enum class AllStop {
  kExpectedValue,  ///< the stopping model when the likelihoods have one, else all_search_mass
  kExhaustive,     ///< every reachable receptacle (the baseline the stopping model is measured against)
};

struct PlannerOptions {
  planning::SearchStrategy strategy = planning::SearchStrategy::kLsp;
  planning::SearchPolicyOptions search;
  double search_cost_m = 0.5;  ///< metres-equivalent per search
  /// "all" goals: keep searching while the expected number of further instances in the
  /// unsearched receptacles is at least this.
  double all_search_mass = 0.03;
  AllStop all_stop = AllStop::kExpectedValue;
  /// The stopping model's worth of one more instance of an "all" goal, metres of travel. A task
  /// done is worth far more than a walk across a home: 2000 m drops only receptacles almost sure
  /// to hold none; lower values stop searches that would still have found instances (bench
  /// train's sweep, --all-instance-values).
  double all_instance_value_m = 2000.0;
  /// ...and once no receptacle is worth a first search, one is looked at again from its other
  /// side (ReceptacleMap::OtherSide) while this share of the instances it was expected to hold,
  /// valued as above, pays for the walk (0.01 x 2000 m: 20 m per expected instance; planner.proto
  /// says how it was chosen). 0: none.
  double all_second_look_share = 0.01;
  /// A detector misses things: when every receptacle was searched in vain, search them all once
  /// more (a second look is no re-search of a place known empty, just of one looked at badly).
  int search_passes = 2;
  int max_steps = 60;
  /// Fetches of one object before it is given up (the second comes from its receptacle's side).
  int fetch_attempts = 2;
  int max_consecutive_failures = 6;
  /// With a step-success model (SetStepModel): a fetch's expected cost is its distance plus
  /// (1 - P(success)) times this (metres: a failed pick costs the walk, a step and a second try).
  double step_failure_cost_m = 15.0;
  /// ...a failed fetch is tried again only while the model expects the retry to succeed more
  /// often than not (the records of 60 homes, faulty detector: none of 14 retries of a failed
  /// pick succeeded).
  double step_retry_below = 0.5;
  /// ...and an object not yet seen from its receptacle is looked at from there first when its
  /// fetch is predicted below step_verify_below and the look raises the prediction by step_verify_gain.
  double step_verify_below = 0.6;
  double step_verify_gain = 0.1;
};

/// The step that ends a task: done().
Step DoneStep();

/// What the planner service drives per robot: the model-based TaskPlanner or the llm program
/// planner (llm_planner.h). Both keep a task's run the same way (steps taken, consecutive
/// failures, how it ended), here once.
class StepPlanner {
 public:
  virtual ~StepPlanner() = default;
  virtual void Reset(const std::vector<Goal>& goals) = 0;
  /// The next step; a Done step when the goals hold (per memory) or nothing is left to try.
  virtual Step Next(const MemoryView& memory, const Eigen::Vector2d& robot_xy) = 0;
  /// The outcome of the last step from Next().
  virtual void OnResult(const Step& step, bool success, FailureCause cause, const std::string& reason) = 0;
  int steps() const { return steps_; }
  bool done() const { return done_; }
  /// "goals hold" when the planner believes the task done, else why it stopped or last failed.
  const std::string& last_reason() const { return reason_; }
  /// Whether it ended believing, from its memory, that the goals hold (the judge's verdict is
  /// the world's): a planner's own claim, typed, so no one reads it from last_reason's words.
  bool believes_goals_hold() const { return believes_; }

 protected:
  /// A new task: no steps, failures or ending.
  void ResetRun();
  /// Ends the task with `why`; the step that says so.
  Step Done(const std::string& why, bool believes_goals_hold = false);
  /// A step's outcome: a success clears the consecutive failures; a failure counts one and is
  /// the reason given until the next.
  void CountOutcome(bool success, const std::string& reason);
  int steps_ = 0;
  int failures_ = 0;  ///< consecutive failed steps
  bool done_ = false;
  std::string reason_;
  bool believes_ = false;  ///< believes_goals_hold()
};

class TaskPlanner : public StepPlanner {
 public:
  /// `map` and `likelihood` are borrowed and must outlive the planner.
  TaskPlanner(const planning::ReceptacleMap& map, const planning::LikelihoodProvider& likelihood,
              const PlannerOptions& options = {});

  void Reset(const std::vector<Goal>& goals) override;
  Step Next(const MemoryView& memory, const Eigen::Vector2d& robot_xy) override;
  void OnResult(const Step& step, bool success, FailureCause cause, const std::string& reason) override;

  /// The step-success model to choose fetches with (borrowed; null: nearest first, a fixed
  /// number of attempts, no verification).
  void SetStepModel(const planning::StepSuccessModel* model) { step_model_ = model; }
  /// Oracle search needs the truth: receptacle indices holding each object type.
  void SetOracleTruth(std::map<std::string, std::vector<int>> truth) { truth_ = std::move(truth); }

 private:
  Step Choose(const MemoryView& memory, const Eigen::Vector2d& robot_xy);
  bool Satisfies(const KnownObject& o, const Goal& g) const;
  int NearestOfType(const std::string& type, const std::vector<double>& from_robot) const;
  std::optional<Step> Deliver(const KnownObject& held, const MemoryView& m, const std::vector<double>& from_robot);
  /// A "found" goal's step: go to the object and end the task there.
  Step FindStep(const KnownObject& o);
  /// The instance a goal's fetch goes for, with what the step model said of it.
  struct FetchChoice {
    const KnownObject* object = nullptr;
    double p = 1;                    ///< the step model's P(success), 1 without it
    planning::StepFeatures features; ///< as the model saw the fetch
    double distance_m = -1;          ///< the map's estimate to it
  };
  std::optional<FetchChoice> ChooseFetch(const std::vector<const KnownObject*>& pending, const MemoryView& m,
                                         const std::vector<double>& from_robot, const Eigen::Vector2d& robot_xy);
  /// A look from the chosen object's receptacle before its fetch, when the step model expects it
  /// to raise the fetch's odds enough; nullopt otherwise.
  std::optional<Step> VerifyStep(const FetchChoice& c, const MemoryView& m, const std::vector<double>& from_robot);
  Step FetchStep(const FetchChoice& c, const MemoryView& m) const;
  planning::StepFeatures FetchFeatures(const KnownObject& o, const MemoryView& m, double distance_m) const;
  std::optional<Step> Search(const std::string& type, const std::vector<double>& from_robot, bool all, const MemoryView& m);
  /// "All" goals past the first search of every receptacle worth one: the second look worth most.
  std::optional<Step> SecondLook(const std::string& type, const std::vector<double>& from_robot, double value_per_p,
                                 const MemoryView& m);
  /// Searching receptacle `i`: go there (to `side` of it when set), open it unless known open.
  Step SearchStep(int i, double distance_m, const std::optional<Eigen::Vector2d>& side, const MemoryView& m) const;

  const planning::ReceptacleMap& map_;
  const planning::LikelihoodProvider& likelihood_;
  PlannerOptions options_;
  std::vector<Goal> goals_;
  std::set<int> searched_;
  int pass_ = 1;
  // Per receptacle stood at: the other side to look at it from, away from where the robot stood
  // the first time (nullopt: none); and the ones looked at a second time this way. Map, metres.
  std::map<int, std::optional<Eigen::Vector2d>> other_side_;
  std::set<int> second_looked_;
  std::set<std::string> unreachable_objects_;  // picks that failed fetch_attempts times
  std::map<std::string, int> fetch_failures_;
  std::map<std::string, std::vector<int>> truth_;
  const planning::StepSuccessModel* step_model_ = nullptr;
  std::set<int> looked_;              // receptacles stood at this episode (kept across passes)
  std::set<std::string> verified_;    // objects already looked at from their receptacle
  int given_up_ = 0;                  // by the step model, while the step being chosen was
  // What the gripper holds since a pick succeeded, until a place did (or the hand was found
  // empty): the robot's own knowledge, not the memory's. The memory can lose an object it
  // carries (a confused label re-voted, an entity merged with one seen elsewhere); the planner
  // then still brings it, instead of trying to pick something else with a full hand.
  std::optional<KnownObject> holding_;
  int at_ = -1;  // receptacle the robot stands at after the last step, -1 unknown
};

}  // namespace mnemo::planner
