#pragma once
// The trainer service's DDS edge. Reads the feedback collector's episode records, adds what each
// one's searches revealed to the experience likelihood, and after every round of
// `round_episodes` records publishes the refitted model as the next policy version on
// mnemo/trainer/policy (transient-local: a planner that starts later gets the newest). Planners
// switch to a new version between episodes.
//
// Not yet here (issue 10): handing out episode assignments (DDAFT's pool in ddaft.h is ready for
// it), the step-success and stopping models, demonstrations.
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include "dds/endpoint.h"
#include "mnemo/config/trainer.pb.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "planning/likelihood.h"
#include "service/service_runtime.h"

namespace mnemo::trainer {

bool ValidateConfig(const config::TrainerConfig& c, const ConfigLoader& loader, ConfigError* error);

class TrainerNode {
 public:
  static std::unique_ptr<TrainerNode> Create(const config::TrainerConfig& config, ServiceRuntime& runtime,
                                             std::string* error);
  int Run();

 private:
  TrainerNode(const config::TrainerConfig& c, ServiceRuntime& rt);
  bool Init(std::string* error);
  void OnRecord(const msg::EpisodeRecord& r);
  void Publish();  // lock held

  config::TrainerConfig config_;
  ServiceRuntime& rt_;
  std::mutex mutex_;
  planning::LearnedLikelihood likelihood_;
  std::set<std::string> seen_;  // episode ids already learned from (a record is learned once)
  int in_round_ = 0;
  uint32_t version_ = 0;
  std::unique_ptr<dds::Writer<msg::PolicyUpdatePubSubType>> policy_;
  std::unique_ptr<dds::Reader<msg::EpisodeRecordPubSubType>> records_;
};

}  // namespace mnemo::trainer
