#pragma once
// The trainer without DDS. It learns from the feedback collector's episode records: what each
// one's searches revealed goes to the experience likelihood (with the stopping model for "all the
// X" and the perception model), its judged steps to the step-success model's evidence; after
// every round of `round_episodes` records the refitted models go out as the next policy version.
// Planners switch to a new version between episodes.
//
// With `episodes` configured it also hands out the episodes (assigner.h): it finds the rollout
// workers by their health, sends each an EpisodeAssignment and its Task, counts each stored record
// into the DDAFT pool, and gives a lost worker's episode to the next idle one.
//
// With `initial_records` it starts from a feedback database (demonstrations): its complete
// episodes are learned first and published as version 1. With `state_db` it survives a restart:
// the records learned, the pool's counts and the assigner's state are saved as they change.
//
// Not thread-safe: the node calls it under one lock.
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "assigner.h"
#include "core/service_context.h"
#include "ddaft.h"
#include "mnemo/config/trainer.pb.h"
#include "mnemo/msg/feedback.h"
#include "mnemo/msg/health.h"
#include "mnemo/msg/planning.h"
#include "mnemo/msg/training.h"
#include "mnemo/msg/world.h"
#include "mnemo/records/trainer_state.pb.h"
#include "policy_learner.h"
#include "trainer_store.h"

namespace mnemo::trainer {

/// Where the trainer's messages go (the node: DDS writers), and what it needs to know of its
/// readers and clock.
class TrainerPort {
 public:
  virtual ~TrainerPort() = default;
  virtual void PublishPolicy(const msg::PolicyUpdate& u) = 0;
  virtual void PublishAssignment(const msg::EpisodeAssignment& a) = 0;
  virtual void PublishTask(const msg::Task& t) = 0;
  /// The task's instance is over: a planner that starts later must not take it up.
  virtual void DisposeTask(const msg::Task& t) = 0;
  /// Readers of the assignments now (rollout workers that can hear one).
  virtual size_t AssignmentReaders() const = 0;
  /// Record writers (collectors) matched now, and matches ever: a new match means records may have
  /// gone out while no reader listened.
  virtual size_t RecordWriters() const = 0;
  virtual uint64_t RecordWriterMatchesTotal() const = 0;
  /// Seconds of a monotonic clock.
  virtual double Now() const = 0;
};

class TrainerService {
 public:
  /// Resumes `state_db`, learns `initial_records` and makes the episode pool. nullptr with `error`
  /// (naming the file) when one does not load or belongs to another run.
  static std::unique_ptr<TrainerService> Create(const config::TrainerConfig& config, ServiceContext& ctx, TrainerPort& port,
                                                std::string* error);

  /// A record of the collector's (mnemo/feedback/episodes); refused, counted, when it does not parse.
  void OnRecord(const msg::EpisodeRecord& r);
  /// A service's health: a simulated camera_source's names a rollout worker.
  void OnHealth(const msg::Health& h);
  /// A rollout worker's health: a simulated camera_source's, naming its robot, with short ids
  /// (Health has no entry in the validation layer: only these strings are used, bounded here).
  static bool IsWorkerHealth(const msg::Health& h) {
    return h.service() == "camera_source" && !h.robot_id().empty() && h.robot_id().size() <= 63 && h.instance().size() <= 256;
  }
  /// A static map: its worker started the episode.
  void OnStaticMap(const msg::StaticMap& m);
  /// Lost workers, timeouts, idle workers, records stored while none reached this trainer.
  void Tick();

  bool hands_out() const { return assigner_ != nullptr; }
  /// A worker holds `episode_id`, handed out by this trainer: its record is due.
  bool Holds(const std::string& episode_id) const { return assigner_ && !assigner_->HolderOf(episode_id).empty(); }
  uint32_t policy_version() const { return version_; }

 private:
  TrainerService(const config::TrainerConfig& c, ServiceContext& ctx, TrainerPort& port);
  bool Init(std::string* error);
  void Publish();
  bool InitEpisodes(std::string* error);
  bool LearnInitialRecords(std::string* error);
  void HandOut(double now_s);
  /// Pool episode `index`'s task, as handed out to `robot_id` under `episode_id`.
  msg::Task TaskOf(size_t index, const std::string& robot_id, const std::string& episode_id) const;
  void CountAssigner();
  /// A parsed record of the collector's, from the topic or (after a restart) its database.
  void TakeRecord(const records::EpisodeRecord& r);
  /// The state database (config state_db): opened, and what it holds kept to resume.
  bool OpenState(std::string* error);
  bool ResumeEpisodes(std::string* error);  // after InitEpisodes made the pool and the assigner
  /// Writes the state when it changed (or `learned` is given). A failed write is counted and
  /// logged: the trainer goes on, a restart then resumes from the last good one.
  void SaveState(const records::EpisodeRecord* learned = nullptr);
  records::TrainerState State() const;
  /// After a restart, or whenever a collector (re)matches, the episodes held whose records may
  /// have gone out while no reader listened: looked up in feedback_database, once a second for
  /// kLookUpWindowS.
  void LookUpMissedRecords();

  config::TrainerConfig config_;
  ServiceContext& ctx_;
  TrainerPort& port_;
  PolicyLearner learner_;       // every record learned: the policy Publish() sends
  std::set<std::string> seen_;  // episode ids already learned from (a record is learned once)
  int in_round_ = 0;
  uint32_t version_ = 0;
  // The state database, and what it held at start (resumed once the pool exists).
  std::unique_ptr<TrainerStore> state_;
  std::optional<records::TrainerState> saved_;
  std::string last_saved_;  // the state last written, serialised
  static constexpr double kLookUpWindowS = 30;
  uint64_t records_matches_seen_ = 0;              // RecordWriterMatchesTotal() last looked at
  double lookup_until_s_ = 0, last_lookup_s_ = 0;  // port clock, s
  std::string run_id_;
  // Handing out episodes (config `episodes`): the pool, its tasks by pool index, the assigner,
  // and each robot's current Task (disposed when its episode is over).
  std::unique_ptr<EpisodePool> pool_;
  std::vector<msg::Task> pool_tasks_;
  std::unique_ptr<Assigner> assigner_;
  std::map<std::string, msg::Task> current_task_;
  bool readers_waited_ = false;
};

}  // namespace mnemo::trainer
