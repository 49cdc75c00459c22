#pragma once
// The trainer service's DDS edge. Reads the feedback collector's episode records, adds what each
// one's searches revealed to the experience likelihood (with the stopping model for "all the
// X") and its judged steps to the step-success model's evidence, and after every round of
// `round_episodes` records publishes the refitted models as the next policy version on
// mnemo/trainer/policy (transient-local: a planner that starts later gets the newest). Planners
// switch to a new version between episodes.
//
// With `episodes` configured it also hands out the episodes (assigner.h): it finds the rollout
// workers by their health, sends each an EpisodeAssignment and its Task on mnemo/trainer/assignments
// and mnemo/planner/tasks, counts each stored record into the DDAFT pool, and gives a lost worker's
// episode to the next idle one.
//
// With `initial_records` it starts from a feedback database (demonstrations, below): its complete
// episodes are learned first and published as version 1.
#include <memory>
#include <optional>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "dds/endpoint.h"
#include "mnemo/config/trainer.pb.h"
#include "assigner.h"
#include "ddaft.h"
#include "experience.h"
#include "policy_learner.h"
#include "trainer_config.h"
#include "trainer_store.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "planning/likelihood.h"
#include "service/service_runtime.h"

namespace mnemo::trainer {

class TrainerNode {
 public:
  static std::unique_ptr<TrainerNode> Create(const config::TrainerConfig& config, ServiceRuntime& runtime,
                                             std::string* error);
  /// The readers go first: a record's callback uses the pool, the assigner and the writers,
  /// declared after its reader.
  ~TrainerNode();
  int Run();

 private:
  TrainerNode(const config::TrainerConfig& c, ServiceRuntime& rt);
  bool Init(std::string* error);
  void OnRecord(const msg::EpisodeRecord& r);
  void Publish();  // lock held
  bool InitEpisodes(std::string* error);
  bool LearnInitialRecords(std::string* error);
  void HandOut(double now_s);  // lock held
  /// Pool episode `index`'s task, as handed out to `robot_id` under `episode_id`.
  msg::Task TaskOf(size_t index, const std::string& robot_id, const std::string& episode_id) const;
  void CountAssigner();        // lock held
  /// A parsed record of the collector's, from the topic or (after a restart) its database (lock held).
  void TakeRecord(const records::EpisodeRecord& r);
  /// The state database (config state_db): opened, and what it holds resumed (before any reader).
  bool OpenState(std::string* error);
  bool ResumeEpisodes(std::string* error);  // after InitEpisodes made the pool and the assigner
  /// Writes the state when it changed (or `learned` is given); lock held. A failed write is
  /// counted and logged: the trainer goes on, a restart then resumes from the last good one.
  void SaveState(const records::EpisodeRecord* learned = nullptr);
  records::TrainerState State() const;  // lock held
  /// After a restart, or whenever a collector (re)matches, the episodes held whose records may
  /// have gone out while this reader did not listen: looked up in feedback_database, once a
  /// second for kLookUpWindowS (lock held).
  void LookUpMissedRecords();

  config::TrainerConfig config_;
  ServiceRuntime& rt_;
  std::mutex mutex_;
  PolicyLearner learner_;  // every record learned: the policy Publish() sends
  std::set<std::string> seen_;  // episode ids already learned from (a record is learned once)
  int in_round_ = 0;
  uint32_t version_ = 0;
  // The state database, and what it held at start (resumed once the pool exists).
  std::unique_ptr<TrainerStore> state_;
  std::optional<records::TrainerState> saved_;
  std::string last_saved_;                   // the state last written, serialised
  // Looking held episodes up in feedback_database (LookUpMissedRecords): after every new match of
  // the record reader (a restart's first included), once a second for kLookUpWindowS.
  static constexpr double kLookUpWindowS = 30;
  uint64_t records_matches_seen_ = 0;        // the record reader's writers_matched_total() last looked at
  double lookup_until_s_ = 0, last_lookup_s_ = 0;  // steady clock, s
  std::string run_id_;
  std::unique_ptr<dds::Writer<msg::PolicyUpdatePubSubType>> policy_;
  std::unique_ptr<dds::Reader<msg::EpisodeRecordPubSubType>> records_;
  // Handing out episodes (config `episodes`): the pool, its tasks by pool index, the assigner,
  // and each robot's current Task (disposed when its episode is over).
  std::unique_ptr<EpisodePool> pool_;
  std::vector<msg::Task> pool_tasks_;
  std::unique_ptr<Assigner> assigner_;
  std::map<std::string, msg::Task> current_task_;
  bool readers_waited_ = false;
  std::unique_ptr<dds::Writer<msg::EpisodeAssignmentPubSubType>> assignments_;
  std::unique_ptr<dds::Writer<msg::TaskPubSubType>> tasks_;
  std::unique_ptr<dds::Reader<msg::HealthPubSubType>> health_;
  std::unique_ptr<dds::Reader<msg::StaticMapPubSubType>> maps_;
};

}  // namespace mnemo::trainer
