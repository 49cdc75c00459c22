#pragma once
// The feedback collector's core (no DDS, no SQLite): joins one robot episode's task, steps,
// results and the judge's step and task feedback into a records::EpisodeRecord, builds its
// feedback tree, and decides when it is complete.
//
// Events of one episode may arrive in any order across topics (a result before its action, the
// verdict before the last step value); the collector keys everything by episode_id and action_id.
// It is driven by one thread; times are seconds of the caller's clock (Unix time in the service).
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/failure_cause.h"
#include "mnemo/records/episode.pb.h"

namespace mnemo::feedback {

struct CollectorOptions {
  double completion_grace_s = 5.0;  ///< after the verdict, wait this long for missing parts
  double stale_after_s = 900.0;     ///< no event and no verdict this long: stored incomplete
  size_t max_in_flight = 256;
  size_t max_steps = 1000;
};

/// Builds the tree of `record` in place: node ids by step order, parents (the newest earlier step
/// that reached its target, else -1), task values (step value and task success). Steps are sorted
/// by node_id first.
void BuildTree(records::EpisodeRecord* record);

/// What is still missing for `record` to be complete ("" when nothing is): the verdict, a step's
/// action, result or step value.
std::string Missing(const records::EpisodeRecord& record);

class Collector {
 public:
  explicit Collector(CollectorOptions options) : options_(options) {}

  // Each On* returns false with `why` when the event is refused (too many episodes or steps, an
  // episode another robot started). At max_in_flight, a new episode takes the place of the
  // stalest one no judge has spoken for (Dropped::evicted); with none such it is refused. An episode leaves the collector when TakeFinished() returns it;
  // a later event of it would start a new entry, so the caller drops events of stored episodes
  // first (FeedbackService asks the store: idempotency lives there, not here).
  bool OnTask(double now, const std::string& robot, const std::string& episode, const std::string& task_id,
              const std::string& instruction, const std::vector<records::GoalRecord>& goals, std::string* why);
  bool OnAssignment(double now, const std::string& robot, const std::string& episode, uint64_t home_seed, std::string* why);
  /// `step` has action_id, program, calls, target_state and policy_version set; `step_index` orders it.
  bool OnAction(double now, const std::string& robot, const std::string& episode, uint32_t step_index,
                const records::StepRecord& step, std::string* why);
  bool OnResult(double now, const std::string& robot, const std::string& episode, const std::string& action_id,
                bool executed, uint32_t calls_executed, const std::string& failure_reason, double travel_m,
                uint32_t sim_steps, FailureCause cause, const std::string& seen_instead, std::string* why);
  bool OnStepFeedback(double now, const std::string& robot, const std::string& episode, const std::string& action_id,
                      bool reached, const std::string& reason, std::string* why);
  /// The episode's furniture (from its static map); replaces what was there.
  bool OnStaticMap(double now, const std::string& robot, const std::string& episode,
                   const std::vector<records::FurnitureRecord>& furniture, std::string* why);
  /// The memory's state once it included `action_id`'s result; only the first such state per
  /// step is kept (later ones already include the next step's frames). False with `why` only
  /// when refused; a state for a step not seen yet creates it, like a result would.
  bool OnMemoryAfter(double now, const std::string& robot, const std::string& episode, const std::string& action_id,
                     const std::vector<records::Sighting>& sightings, std::string* why);
  bool OnTaskFeedback(double now, const std::string& robot, const std::string& episode, const records::OutcomeRecord& o,
                      std::string* why);

  /// What left the collector without a record, for the caller to count, log and clear from its
  /// journal.
  struct Dropped {
    /// Never an episode: no task, assignment, step or verdict ever came (only a map, as an idle
    /// camera_source publishes at start-up).
    std::vector<std::string> never_tasked;
    /// Never judged: no judge event (map, result, step value or verdict) ever came before it
    /// went stale. What a judge never saw is not an episode of this stack: another writer's
    /// ghost actions or tasks for a robot no camera_source speaks for.
    std::vector<std::string> never_judged;
    /// Never judged and the stalest such, evicted to make room for a new episode while
    /// max_in_flight were in flight: a flood of ghosts cannot lock real episodes out.
    std::vector<std::string> evicted;
  };
  /// Episodes that are done now: complete ones, ones whose grace after the verdict ran out, and
  /// stale ones (incomplete, with the reason). Their trees are built; they leave the collector.
  /// What leaves without a record goes in `dropped`.
  std::vector<records::EpisodeRecord> TakeFinished(double now, Dropped* dropped = nullptr);

  /// The in-flight record of `episode` (for the journal), or nullptr.
  const records::EpisodeRecord* InFlight(const std::string& episode) const;
  /// Resumes an episode from the journal after a restart (its restart count goes up by one).
  void Resume(records::EpisodeRecord record, double now);
  /// When this collector started listening. For completion_grace_s after it, a complete episode
  /// with no assignment waits for one: a collector that comes back reads the journal topics again
  /// in no order across topics, so a whole episode run while it was down may come before its
  /// assignment (and would be stored without its home seed).
  void Started(double now) { started_at_ = now; }
  size_t in_flight() const { return episodes_.size(); }

 private:
  struct Entry {
    records::EpisodeRecord record;
    std::map<std::string, int> step_by_action;  // action_id -> index in record.steps
    double verdict_at = -1;                     // when the verdict came (collector clock)
    double last_event = 0;
    bool judged = false;  // a judge event (map, result, step value, verdict) came
    // The robot's judge started another episode before this one's verdict (its camera_source was
    // restarted, or the run moved on): this one is stored, incomplete, after the grace.
    std::string superseded_by;
    double superseded_at = -1;
  };
  // `judge`: the event is the judge's (map, result, step value, verdict).
  Entry* EntryFor(double now, const std::string& robot, const std::string& episode, std::string* why,
                  bool judge = false);
  records::StepRecord* StepFor(Entry& e, const std::string& action_id, std::string* why);

  CollectorOptions options_;
  double started_at_ = -1e300;             // collector clock; long ago unless Started()
  std::map<std::string, Entry> episodes_;  // by episode_id
  std::vector<std::string> evicted_;       // since the last TakeFinished
};

}  // namespace mnemo::feedback
