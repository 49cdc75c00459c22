#pragma once
// The feedback service's DDS edge. Subscribes tasks, assignments, actions, action results, static
// maps, memory states and the judge's step and task feedback, turns each into the collector's
// terms (feedback_msg.h) and hands it to the FeedbackService from the reader's thread (journalled
// before the callback returns); publishes each stored episode on mnemo/feedback/episodes. The main
// thread ticks the service five times a second.
#include <memory>
#include <string>

#include "dds/endpoint.h"
#include "feedback_service.h"
#include "mnemo/config/feedback.pb.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "service/service_runtime.h"

namespace mnemo::feedback {

class FeedbackNode : private FeedbackPort {
 public:
  static std::unique_ptr<FeedbackNode> Create(const config::FeedbackConfig& config, ServiceRuntime& runtime,
                                              std::string* error);
  /// The readers go first: their callbacks use everything else (a replay arriving while the
  /// collector exits once corrupted the heap when the service went before them).
  ~FeedbackNode();
  /// Exits 1 when episodes could not be stored to the end, or after a stop longer than the lease
  /// (to be restarted as a new participant).
  int Run();

 private:
  FeedbackNode(const config::FeedbackConfig& c, ServiceRuntime& rt) : config_(c), rt_(rt) {}
  bool Subscribe(std::string* error);  ///< the record writer and every event reader
  /// Whether `writer`'s process speaks for `robot` on `topic` (ServiceRuntime::FromOwner); `role`
  /// names the owner in the refusal.
  bool From(ServiceRuntime::ProcessOwnership& owners, const dds::TopicSpec& topic, const std::string& robot,
            const std::string& writer, const char* role);
  void PublishRecord(const msg::EpisodeRecord& r) override { records_->Write(r); }
  void SetDegraded(bool degraded) override {
    rt_.health().SetState(degraded ? msg::SERVICE_DEGRADED : msg::SERVICE_RUNNING);
  }

  config::FeedbackConfig config_;
  ServiceRuntime& rt_;
  std::unique_ptr<dds::Writer<msg::EpisodeRecordPubSubType>> records_;
  std::unique_ptr<FeedbackService> service_;
  std::unique_ptr<dds::Reader<msg::TaskPubSubType>> tasks_;
  std::unique_ptr<dds::Reader<msg::EpisodeAssignmentPubSubType>> assignments_;
  std::unique_ptr<dds::Reader<msg::ActionPubSubType>> actions_;
  std::unique_ptr<dds::Reader<msg::ActionResultPubSubType>> results_;
  std::unique_ptr<dds::Reader<msg::StepFeedbackPubSubType>> step_feedback_;
  std::unique_ptr<dds::Reader<msg::TaskFeedbackPubSubType>> task_feedback_;
  std::unique_ptr<dds::Reader<msg::StaticMapPubSubType>> maps_;
  std::unique_ptr<dds::Reader<msg::MemoryStatePubSubType>> memory_;
  // Per robot, the process each kind of event must come from (its map, results and verdicts: the
  // camera_source that judges it; its tasks and assignments: the commander, as camera_source
  // pins it). Outlive the readers: ~FeedbackNode resets those first.
  ServiceRuntime::ProcessOwnership judges_, planners_, memories_, commanders_;
};

}  // namespace mnemo::feedback
