#pragma once
// The trainer service's DDS edge: episode records in (mnemo/feedback/episodes), policy versions
// out (mnemo/trainer/policy, transient-local: a planner that starts later gets the newest). With
// `episodes` configured, workers' health and static maps in, assignments and tasks out. Every
// callback takes one lock and hands its sample to the TrainerService; the run loop ticks it five
// times a second.
#include <memory>
#include <mutex>
#include <string>

#include "dds/endpoint.h"
#include "mnemo/config/trainer.pb.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "service/service_runtime.h"
#include "trainer_service.h"

namespace mnemo::trainer {

class TrainerNode : private TrainerPort {
 public:
  static std::unique_ptr<TrainerNode> Create(const config::TrainerConfig& config, ServiceRuntime& runtime,
                                             std::string* error);
  /// The readers go first: their callbacks use the service and the writers.
  ~TrainerNode();
  int Run();

 private:
  TrainerNode(const config::TrainerConfig& c, ServiceRuntime& rt) : config_(c), rt_(rt) {}
  bool Init(std::string* error);
  void PublishPolicy(const msg::PolicyUpdate& u) override { policy_->Write(u); }
  void PublishAssignment(const msg::EpisodeAssignment& a) override { assignments_->Write(a); }
  void PublishTask(const msg::Task& t) override { tasks_->Write(t); }
  void DisposeTask(const msg::Task& t) override { tasks_->Dispose(t); }
  /// The stack's readers of the assignments: a tool's (mnemo record, echo) are not counted, or
  /// wait_for_readers would be met before a worker listened.
  size_t AssignmentReaders() const override;
  size_t RecordWriters() const override { return records_ ? records_->matched() : 0; }
  uint64_t RecordWriterMatchesTotal() const override { return records_ ? records_->writers_matched_total() : 0; }
  double Now() const override;

  config::TrainerConfig config_;
  ServiceRuntime& rt_;
  std::mutex mutex_;  // the service's: every callback and the run loop
  std::unique_ptr<dds::Writer<msg::PolicyUpdatePubSubType>> policy_;
  std::unique_ptr<dds::Writer<msg::EpisodeAssignmentPubSubType>> assignments_;  // episodes only
  std::unique_ptr<dds::Writer<msg::TaskPubSubType>> tasks_;                     // episodes only
  std::unique_ptr<TrainerService> service_;
  // The collector (key "records") and, per robot, the worker process; outlive the readers.
  ServiceRuntime::ProcessOwnership collectors_, workers_;
  std::unique_ptr<dds::Reader<msg::EpisodeRecordPubSubType>> records_;
  std::unique_ptr<dds::Reader<msg::HealthPubSubType>> health_;      // episodes only
  std::unique_ptr<dds::Reader<msg::StaticMapPubSubType>> maps_;     // episodes only
};

}  // namespace mnemo::trainer
