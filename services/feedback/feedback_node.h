#pragma once
// The feedback service's DDS edge. Subscribes tasks, assignments, actions, action results and the
// judge's step and task feedback; keeps each in-flight episode in the collector and its journal
// row; stores each finished episode once (by episode_id) and publishes it on
// mnemo/feedback/episodes for the trainer.
//
// Threads: every reader callback takes one lock, updates the collector and journals the episode
// to SQLite before it returns, so an event Fast DDS has handed over survives a SIGKILL right
// after. The main thread stores episodes whose verdict grace or staleness ran out.
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "collector.h"
#include "dds/endpoint.h"
#include "feedback_config.h"
#include "store/episode_store.h"
#include "mnemo/config/feedback.pb.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "service/service_runtime.h"

namespace mnemo::feedback {

class FeedbackNode {
 public:
  static std::unique_ptr<FeedbackNode> Create(const config::FeedbackConfig& config, ServiceRuntime& runtime,
                                              std::string* error);
  /// The readers go first: their callbacks use everything else (a replay arriving while the
  /// collector exits once corrupted the heap when memory_step_ went before them).
  ~FeedbackNode();
  int Run();

 private:
  FeedbackNode(const config::FeedbackConfig& c, ServiceRuntime& rt);
  bool Init(std::string* error);
  bool OpenStore(std::string* error);  ///< the database, and the episodes in flight when the last collector stopped
  bool Subscribe(std::string* error);  ///< the record writer and every event reader
  // Runs `apply` on the collector for `episode` under the lock, unless the episode is stored
  // already (then counted as a duplicate), and journals the episode after it.
  template <class F>
  void OnEvent(const char* topic, const std::string& robot, const std::string& episode, F apply);
  /// Stores the episodes the collector finished; with `retry_unstored` (the run loop's tick, not
  /// every event: a full disk must not turn each event into hundreds of failed commits) the
  /// refused ones again first. Lock held.
  void StoreFinished(double now, bool retry_unstored = false);
  /// A write the store refused, counted under `counter`. Out of space (the disk, or the file's
  /// limit), the service turns DEGRADED and its health's last error names the database, until a
  /// write succeeds again (WriteSucceeded).
  void WriteFailed(const std::string& counter, const std::string& what, const std::string& error);
  void WriteSucceeded();

  config::FeedbackConfig config_;
  ServiceRuntime& rt_;
  std::mutex mutex_;
  Collector collector_;
  std::unique_ptr<store::EpisodeStore> store_;
  std::unique_ptr<dds::Writer<msg::EpisodeRecordPubSubType>> records_;
  std::unique_ptr<dds::Reader<msg::TaskPubSubType>> tasks_;
  std::unique_ptr<dds::Reader<msg::EpisodeAssignmentPubSubType>> assignments_;
  std::unique_ptr<dds::Reader<msg::ActionPubSubType>> actions_;
  std::unique_ptr<dds::Reader<msg::ActionResultPubSubType>> results_;
  std::unique_ptr<dds::Reader<msg::StepFeedbackPubSubType>> step_feedback_;
  std::unique_ptr<dds::Reader<msg::TaskFeedbackPubSubType>> task_feedback_;
  std::unique_ptr<dds::Reader<msg::StaticMapPubSubType>> maps_;
  std::unique_ptr<dds::Reader<msg::MemoryStatePubSubType>> memory_;
  std::map<std::string, std::string> memory_step_;  // robot -> last_action_id already attached
  // Finished episodes the store refused (a full disk): committed again on every tick (200 ms), never
  // dropped while they fit here; beyond kMaxUnstored the journal alone keeps them.
  static constexpr size_t kMaxUnstored = 256;
  std::vector<records::EpisodeRecord> unstored_;
  bool out_of_space_ = false;
};

}  // namespace mnemo::feedback
