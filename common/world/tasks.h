#pragma once
// Tasks on a home (object search, rearrangement, multi-object) with their goal predicates, and
// the environment's judgement of predicates: percent complete and success (PARTNR).
#include <string>
#include <vector>

#include "world/world.h"

namespace mnemo::world {

/// on(subject, target), within(subject, target), found(subject), holding(subject), open(target),
/// closed(target), at(target). Subject/target: a type ("Mug", "DiningTable") or an entity id
/// ("mug_3", "dining_table_1"); `all` asks every instance of a subject type to satisfy it.
struct Predicate {
  std::string predicate;
  std::string subject;
  std::string target;
  bool all = false;
};

enum class TaskKind { kSearch, kRearrange, kMultiObject };

struct Task {
  std::string id;
  TaskKind kind = TaskKind::kSearch;
  std::string instruction;
  std::vector<Predicate> goals;
};

struct Evaluation {
  int satisfied = 0;
  int total = 0;
  double percent_complete = 0;  ///< satisfied / total, 0..1 (every instance of an `all` goal counts)
  bool success = false;
  std::string unknown;          ///< a subject/target that names nothing in this home, if any
};

Evaluation Evaluate(const World& world, const std::vector<Predicate>& predicates);

/// A task of `kind` drawn for `home`; false when the home has nothing to build one from.
bool GenerateTask(const Home& home, TaskKind kind, Rng& rng, Task* task);

/// The task a training or evaluation episode gives home `seed` (`mnemo run`, the trainer's
/// pool, the benches): a rearrangement on even seeds, an "all the X" task on odd ones, drawn from
/// the seed. False when the home offers no such task.
bool TaskForHome(uint64_t seed, Task* task);

/// The task an instruction asks for in `home`, in the phrasings tasks are generated with: "Find a
/// <object>.", "Move the <object> to the <receptacle>.", "Put all the <objects> on|in the
/// <receptacle>." (any case, the final period optional). Types are matched by their words in this
/// home ("counter top" -> CounterTop, "knives" -> Knife). False with what did not match in
/// `error` (and the types the home has) otherwise.
bool ParseInstruction(const Home& home, const std::string& instruction, Task* task, std::string* error);

/// "CounterTop" -> "counter top"; an acronym stays as it is ("CD").
std::string TypeWords(const std::string& type);
/// The plural for an instruction: "Knife" -> "knives", "Box" -> "boxes", "Bread" -> "loaves of bread".
std::string PluralWords(const std::string& type);

/// A receptacle type the ProcTHOR statistics put this object type on or in with at least
/// kMinPlausibleP (a garbage can is never a target). Tasks only ask for plausible placements.
constexpr double kMinPlausibleP = 0.03;
bool PlausibleTarget(const std::string& object_type, const std::string& receptacle_type);

/// "on(Mug, DiningTable)", "within(Fork*, Drawer)" for all.
std::string FormatPredicate(const Predicate& p);

/// Why a task the judge failed was left unmet, as an evaluation reads it from the truth (the
/// simulator's, never the robot's): where the goal objects were at the start against where the
/// robot stood. For benchmarks that say what limits success; a planner never sees it.
enum class FailureCause {
  kBudget,             ///< the planner gave up: step budget spent or too many failed steps
  kNotSearched,        ///< every goal object left undone was on a receptacle the robot never stood at
  kMissedWhereSearched,  ///< one left undone was on a receptacle the robot stood at: the detector
                         ///< missed it from there (or what it saw there could not be picked)
};
const char* FailureCauseName(FailureCause c);  // "budget", "not_searched", "missed_where_searched"

/// `visited`: furniture ids the robot navigated to and reached. `planner_gave_up_on_budget`: its
/// final status said the step budget or the failed steps ran out. `percent_complete`: the judge's.
/// The goal objects left undone are counted from percent complete; which ones they were is not
/// known, so they are taken to be on unvisited receptacles first (kMissedWhereSearched only when
/// that cannot account for them all).
FailureCause DiagnoseFailure(const Home& home, const Task& task, const std::vector<std::string>& visited,
                             double percent_complete, bool planner_gave_up_on_budget);

}  // namespace mnemo::world
