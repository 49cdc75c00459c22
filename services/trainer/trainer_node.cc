#include "trainer_node.h"

#include "core/shutdown.h"
#include "dds/convert.h"
#include "dds/topics.h"
#include "experience.h"
#include "mnemo/records/episode.pb.h"
#include "mnemo/records/likelihood.pb.h"

namespace mnemo::trainer {

bool ValidateConfig(const config::TrainerConfig& c, const ConfigLoader& loader, ConfigError* error) {
  if (c.round_episodes() < 1 || c.round_episodes() > 100000) {
    *error = loader.ErrorAt(c, "round_episodes", "must be in [1, 100000]");
    return false;
  }
  if (!(c.backoff_strength() > 0 && c.backoff_strength() <= 1000)) {
    *error = loader.ErrorAt(c, "backoff_strength", "must be in (0, 1000]");
    return false;
  }
  return true;
}

TrainerNode::TrainerNode(const config::TrainerConfig& c, ServiceRuntime& rt)
    : config_(c), rt_(rt), likelihood_(planning::LearnedLikelihood::Options{c.backoff_strength()}) {}

std::unique_ptr<TrainerNode> TrainerNode::Create(const config::TrainerConfig& config, ServiceRuntime& runtime,
                                                 std::string* error) {
  std::unique_ptr<TrainerNode> n(new TrainerNode(config, runtime));
  if (!n->Init(error)) return nullptr;
  return n;
}

bool TrainerNode::Init(std::string* error) {
  using namespace dds::topics;
  policy_ = dds::Writer<msg::PolicyUpdatePubSubType>::Create(rt_.participant(), kPolicy, error);
  if (!policy_) return false;
  records_ = rt_.Subscribe<msg::EpisodeRecordPubSubType>(kEpisodeRecords, [this](const msg::EpisodeRecord& r) {
    OnRecord(r);
  }, error);
  return records_ != nullptr;
}

void TrainerNode::OnRecord(const msg::EpisodeRecord& m) {
  records::EpisodeRecord r;
  if (!r.ParseFromArray(m.record().data(), static_cast<int>(m.record().size())) || r.episode_id() != m.episode_id()) {
    rt_.Reject("records_rejected", "episode record " + m.episode_id(), "its record field is not an EpisodeRecord of it");
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (!seen_.insert(r.episode_id()).second) {
    rt_.counters().Add("duplicate_records");
    return;
  }
  const auto n = LearnFromRecord(r, &likelihood_);
  rt_.counters().Add("records");
  rt_.counters().Add("searches", n.searches);
  rt_.counters().Add("found_observations", n.found);
  rt_.counters().Add("not_found_observations", n.not_found);
  rt_.log().info("learned from {}: {} searches ({} found, {} not found)", r.episode_id(), n.searches, n.found, n.not_found);
  if (++in_round_ >= config_.round_episodes()) {
    in_round_ = 0;
    Publish();
  }
}

void TrainerNode::Publish() {
  records::LikelihoodModel proto;
  likelihood_.ToProto(&proto);
  std::string bytes;
  proto.SerializeToString(&bytes);
  msg::PolicyUpdate u;
  u.model("likelihood");
  u.version(++version_);
  u.stamp(dds::NowTime());
  u.format("mnemo.records.LikelihoodModel");
  u.payload(std::vector<uint8_t>(bytes.begin(), bytes.end()));
  msg::KeyValue kv;
  kv.key("records");
  kv.value(std::to_string(seen_.size()));
  u.metrics().push_back(kv);
  policy_->Write(u);
  rt_.counters().Get("policy_version") = version_;
  rt_.log().info("published likelihood version {} ({} counts, {} records)", version_, likelihood_.size(), seen_.size());
}

int TrainerNode::Run() {
  rt_.AnnounceReady();
  WaitForShutdown();
  return kExitOk;
}

}  // namespace mnemo::trainer
