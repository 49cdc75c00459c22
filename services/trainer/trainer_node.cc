#include "trainer_node.h"

#include <chrono>

#include "core/shutdown.h"
#include "core/stall_watch.h"
#include "dds/topics.h"

namespace mnemo::trainer {

TrainerNode::~TrainerNode() {
  maps_.reset();
  health_.reset();
  records_.reset();
}

std::unique_ptr<TrainerNode> TrainerNode::Create(const config::TrainerConfig& config, ServiceRuntime& runtime,
                                                 std::string* error) {
  std::unique_ptr<TrainerNode> n(new TrainerNode(config, runtime));
  if (!n->Init(error)) return nullptr;
  return n;
}

size_t TrainerNode::AssignmentReaders() const {
  if (!assignments_) return 0;
  size_t n = 0;
  for (const auto& reader : assignments_->matched_readers()) {
    const auto origin = rt_.participant().OriginOf(reader);
    n += !origin || !origin->observer;
  }
  return n;
}

double TrainerNode::Now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool TrainerNode::Init(std::string* error) {
  using namespace dds::topics;
  auto& p = rt_.participant();
  if (!(policy_ = dds::Writer<msg::PolicyUpdatePubSubType>::Create(p, kPolicy, error))) return false;
  if (config_.has_episodes() && (!(assignments_ = dds::Writer<msg::EpisodeAssignmentPubSubType>::Create(p, kAssignments, error)) ||
                                 !(tasks_ = dds::Writer<msg::TaskPubSubType>::Create(p, kTasks, error)))) {
    return false;
  }
  // What a restarted trainer knew goes in before any reader can deliver something new; a record
  // stored meanwhile is looked up in feedback_database once the reader matches (Tick).
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!(service_ = TrainerService::Create(config_, rt_.context(), *this, error))) return false;
  }
  // What it learns comes from one collector, and a worker's health and maps from the worker's
  // own process (FromOwner): another process on the domain cannot feed it records, make it
  // believe a worker restarted, or start an episode for it. A trainer that hands out episodes
  // takes its collector to be the first process to send the record of an episode a worker holds:
  // a stranger's records of other episodes, sent before the collector's first, do not make it
  // the collector.
  records_ = rt_.SubscribeWithMeta<msg::EpisodeRecordPubSubType>(kEpisodeRecords, [this](const msg::EpisodeRecord& r,
                                                                                        const dds::SampleMeta& meta) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string may_not_claim =
        service_->hands_out() && !service_->Holds(r.episode_id()) ? "its record is not of an episode this trainer handed out" : "";
    if (!rt_.FromOwner(collectors_, kEpisodeRecords.name, "records", meta.writer, "the collector this trainer learns from",
                       may_not_claim)) {
      return;
    }
    service_->OnRecord(r);
  }, error);
  if (!records_) return false;
  if (!service_->hands_out()) return true;
  health_ = dds::Reader<msg::HealthPubSubType>::CreateWithMeta(p, kHealth, [this](const msg::Health& h, const dds::SampleMeta& meta) {
    if (!TrainerService::IsWorkerHealth(h)) return;  // its robot id is bounded before it keys the table
    if (!rt_.BoundTo(kHealth.name, meta.writer, h.robot_id()) ||
        !rt_.FromOwner(workers_, kHealth.name, h.robot_id(), meta.writer, "the worker of " + h.robot_id())) {
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    service_->OnHealth(h);
  }, error);
  maps_ = rt_.SubscribeWithMeta<msg::StaticMapPubSubType>(kStaticMap, [this](const msg::StaticMap& m, const dds::SampleMeta& meta) {
    if (!rt_.FromOwner(workers_, kStaticMap.name, m.robot_id(), meta.writer, "the worker of " + m.robot_id())) return;
    std::lock_guard<std::mutex> lock(mutex_);
    service_->OnStaticMap(m);
  }, error);
  return health_ && maps_;
}

int TrainerNode::Run() {
  rt_.AnnounceReady();
  // Stopped past its lease, its peers dropped it, and Fast DDS 2.9 does not always match it again
  // when it resumes: an assignment it then wrote reached no worker for 30 s (the Stop test, 1 run
  // in 5 under load). It exits to be restarted as a new participant, and resumes from state_db.
  const StallWatch stall(rt_.participant().LeaseDurationS(), rt_.context());
  if (!service_->hands_out()) {
    WaitForShutdown();
    return stall.stalled() ? kExitFailure : kExitOk;
  }
  // Lost workers, timeouts and idle workers are checked five times a second.
  while (!ShutdownRequested()) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      service_->Tick();
    }
    WaitForShutdown(std::chrono::milliseconds(200));
  }
  return stall.stalled() ? kExitFailure : kExitOk;  // stalled past the lease: to be restarted
}

}  // namespace mnemo::trainer
