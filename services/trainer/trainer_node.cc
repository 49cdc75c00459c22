#include "trainer_node.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>

#include "core/shutdown.h"
#include "dds/convert.h"
#include "dds/topics.h"
#include "dds/world_msg.h"
#include "experience.h"
#include "store/episode_store.h"
#include "mnemo/records/episode.pb.h"
#include "mnemo/records/likelihood.pb.h"
#include "world/tasks.h"

namespace mnemo::trainer {

TrainerNode::TrainerNode(const config::TrainerConfig& c, ServiceRuntime& rt)
    : config_(c), rt_(rt), learner_(LikelihoodOptionsFrom(c)) {}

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

bool TrainerNode::Init(std::string* error) {
  using namespace dds::topics;
  policy_ = dds::Writer<msg::PolicyUpdatePubSubType>::Create(rt_.participant(), kPolicy, error);
  if (!policy_) return false;
  // What a restarted trainer knew, before any reader can deliver something new: the initial
  // records first, then the rollouts' records in the order they were learned, as in its first life.
  if (!config_.state_db().empty() && !OpenState(error)) return false;
  if (!config_.initial_records().empty() && !LearnInitialRecords(error)) return false;
  if (state_ && saved_) {
    int relearned = 0;
    const bool ok = state_->ForEachLearned([&](const records::EpisodeRecord& r) {
      if (seen_.insert(r.episode_id()).second) {
        learner_.Learn(r);
        ++relearned;
      }
      return true;
    }, error);
    if (!ok) {
      *error = "state_db: " + *error;
      return false;
    }
    rt_.counters().Get("records_resumed") = relearned;
    rt_.log().info("resumed from {}: {} records learned again, policy version {} before the restart", config_.state_db(),
                   relearned, version_);
  }
  records_ = rt_.Subscribe<msg::EpisodeRecordPubSubType>(kEpisodeRecords, [this](const msg::EpisodeRecord& r) {
    OnRecord(r);
  }, error);
  if (!records_) return false;
  if (config_.has_episodes() && !InitEpisodes(error)) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  // Resumed models go out as the next version: versions only go up, across restarts too.
  if (saved_ && !seen_.empty()) Publish();
  SaveState();
  return true;
}

bool TrainerNode::OpenState(std::string* error) {
  std::string quarantined;
  state_ = TrainerStore::Open(config_.state_db(), error, &quarantined);
  if (!state_) {
    *error = "state_db: " + *error;
    return false;
  }
  if (!quarantined.empty()) {
    rt_.counters().Add("state_quarantined");
    rt_.log().error("state_db {} failed its check and was moved aside to {}: starting over", config_.state_db(), quarantined);
  }
  records::TrainerState s;
  bool found = false;
  if (!state_->Load(&s, &found, error)) {
    *error = "state_db: " + *error;
    return false;
  }
  if (!found) return true;
  // Another pool's state is not this trainer's to resume, nor to overwrite.
  const auto& e = config_.episodes();
  const bool same = config_.has_episodes() == s.has_assigner() &&
                    (!config_.has_episodes() || (s.first_seed() == e.first_seed() && s.last_seed() == e.last_seed() &&
                                                 s.sampling() == e.sampling() && (e.run_id().empty() || e.run_id() == s.run_id())));
  if (!same) {
    *error = "state_db " + config_.state_db() + ": holds " +
             (s.has_assigner() ? "run '" + s.run_id() + "' of seeds " + std::to_string(s.first_seed()) + "-" +
                                     std::to_string(s.last_seed()) + " (" + s.sampling() + ")"
                               : std::string("a trainer that handed out no episodes")) +
             ", not this configuration's: give it another state_db, or remove the file to start over";
    return false;
  }
  version_ = s.policy_version();
  run_id_ = s.run_id();
  saved_ = std::move(s);
  return true;
}

bool TrainerNode::LearnInitialRecords(std::string* error) {
  if (access(config_.initial_records().c_str(), R_OK) != 0) {  // Open would create an empty one
    *error = "initial_records: cannot read " + config_.initial_records();
    return false;
  }
  auto store = store::EpisodeStore::Open(config_.initial_records(), error);
  if (!store) {
    *error = "initial_records: " + *error;
    return false;
  }
  int learned = 0, skipped = 0;
  std::lock_guard<std::mutex> lock(mutex_);
  const bool ok = store->ForEachEpisode([&](const records::EpisodeRecord& r) {
    // Only what the judge finished: an incomplete record's steps lack their values.
    if (!r.complete() || !seen_.insert(r.episode_id()).second) {
      ++skipped;
      return true;
    }
    learner_.Learn(r);
    ++learned;
    return true;
  }, error);
  if (!ok) {
    *error = "initial_records " + config_.initial_records() + ": " + *error;
    return false;
  }
  rt_.counters().Get("initial_records") = learned;
  rt_.log().info("learned {} episodes from {} ({} incomplete or repeated skipped)", learned, config_.initial_records(), skipped);
  if (learned > 0 && !saved_) Publish();  // version 1: the policy the first rollout plans with (resumed: Init publishes)
  return true;
}

namespace {

double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

bool TrainerNode::InitEpisodes(std::string* error) {
  using namespace dds::topics;
  const auto& e = config_.episodes();
  std::vector<EpisodeSpec> specs;
  for (uint64_t seed = e.first_seed(); seed <= e.last_seed(); ++seed) {
    world::Task task;
    if (!world::TaskForHome(seed, &task)) continue;  // a home without a task of its kind
    specs.push_back({seed, static_cast<int>(task.kind)});
    pool_tasks_.push_back(dds::TaskToMsg(task, "", ""));
  }
  if (specs.empty()) {
    *error = "episodes: no home in seeds " + std::to_string(e.first_seed()) + "-" + std::to_string(e.last_seed()) +
             " has a task";
    return false;
  }
  pool_ = std::make_unique<EpisodePool>(std::move(specs), SamplerOptionsFrom(e));
  std::string run_id = !run_id_.empty() ? run_id_ : e.run_id();  // a resumed run keeps its ids
  if (run_id.empty()) {
    run_id = "t" + std::to_string(std::chrono::duration_cast<std::chrono::seconds>(
                                      std::chrono::system_clock::now().time_since_epoch()).count()) +
             "-" + std::to_string(getpid());
  }
  const AssignerOptions ao = AssignerOptionsFrom(e, run_id);
  assigner_ = std::make_unique<Assigner>(pool_.get(), ao, e.rng_seed());
  run_id_ = ao.run_id;
  if (saved_ && !ResumeEpisodes(error)) return false;
  readers_waited_ = e.wait_for_readers() == 0;
  auto& p = rt_.participant();
  assignments_ = dds::Writer<msg::EpisodeAssignmentPubSubType>::Create(p, kAssignments, error);
  if (!assignments_) return false;
  tasks_ = dds::Writer<msg::TaskPubSubType>::Create(p, kTasks, error);
  if (!tasks_) return false;
  // Workers: a simulated camera_source's health names its robot; its instance changes when it restarts.
  // (Health has no entry in the validation layer: only these two short strings are used, bounded here.)
  health_ = dds::Reader<msg::HealthPubSubType>::Create(p, kHealth, [this](const msg::Health& h) {
    if (h.service() != "camera_source" || h.robot_id().empty() || h.robot_id().size() > 63 || h.instance().size() > 256) return;
    std::lock_guard<std::mutex> lock(mutex_);
    assigner_->Heard(h.robot_id(), h.instance(), h.state() == msg::SERVICE_STOPPING, SteadySeconds());
  }, error);
  if (!health_) return false;
  // An episode started when its worker published its static map.
  maps_ = rt_.Subscribe<msg::StaticMapPubSubType>(kStaticMap, [this](const msg::StaticMap& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    assigner_->Started(m.robot_id(), m.episode_id(), SteadySeconds());
  }, error);
  if (!maps_) return false;
  rt_.log().info("handing out episodes: {} homes with a task in seeds {}-{}, sampling {}, run id {}", pool_->size(),
                 e.first_seed(), e.last_seed(), e.sampling(), ao.run_id);
  return true;
}

msg::Task TrainerNode::TaskOf(size_t index, const std::string& robot_id, const std::string& episode_id) const {
  msg::Task t = pool_tasks_[index];
  t.robot_id(robot_id);
  t.episode_id(episode_id);
  t.task_id(episode_id);  // one task per episode, as `mnemo run` names them
  return t;
}

bool TrainerNode::ResumeEpisodes(std::string* error) {
  const auto& s = *saved_;
  if (static_cast<size_t>(s.pool_size()) != pool_->size()) {
    *error = "state_db " + config_.state_db() + ": its pool has " + std::to_string(s.pool_size()) + " homes, this one " +
             std::to_string(pool_->size());
    return false;
  }
  for (size_t i = 0; i < pool_->size(); ++i) pool_->SetCounts(i, s.pool(static_cast<int>(i)).attempts(), s.pool(static_cast<int>(i)).successes());
  std::string why;
  if (!assigner_->Restore(s.assigner(), SteadySeconds(), &why)) {
    *error = "state_db " + config_.state_db() + ": " + why;
    return false;
  }
  // Their tasks were written by the trainer that died: kept to be disposed of when they end.
  for (const auto& h : assigner_->HeldEpisodes()) {
    current_task_[h.robot_id] = TaskOf(h.index, h.robot_id, h.episode_id);
  }
  const auto c = assigner_->counts();
  rt_.log().info("resumed run {}: {} handed out, {} finished, {} held by workers", run_id_, c.handed_out, c.finished,
                 c.in_flight);
  return true;
}

records::TrainerState TrainerNode::State() const {
  records::TrainerState s;
  s.set_run_id(run_id_);
  s.set_policy_version(version_);
  if (!assigner_) return s;
  const auto& e = config_.episodes();
  s.set_first_seed(e.first_seed());
  s.set_last_seed(e.last_seed());
  s.set_sampling(e.sampling());
  *s.mutable_assigner() = assigner_->Save();
  for (size_t i = 0; i < pool_->size(); ++i) {
    auto* p = s.add_pool();
    p->set_attempts(pool_->attempts(i));
    p->set_successes(pool_->successes(i));
  }
  return s;
}

void TrainerNode::SaveState(const records::EpisodeRecord* learned) {
  if (!state_) return;
  const records::TrainerState s = State();
  std::string bytes;
  s.SerializeToString(&bytes);
  if (!learned && bytes == last_saved_) return;
  std::string error;
  if (!state_->Save(s, learned, &error)) {
    rt_.counters().Add("state_write_errors");
    rt_.log().error("cannot save the trainer's state (a restart resumes from the last one saved): {}", error);
    return;
  }
  last_saved_ = std::move(bytes);
}

void TrainerNode::LookUpMissedRecords() {
  if (!records_ || records_->matched() == 0 || !assigner_ || config_.feedback_database().empty()) return;
  const double now = SteadySeconds();
  // A collector (re)matched, or this trainer restarted: a record published while this reader did
  // not listen, or before the collector's side of the match was in (matching is not symmetric),
  // went to no one. The held episodes are looked up in the collector's database once a second
  // for a while; records that come by the topic meanwhile end the episodes first.
  const uint64_t matches = records_->writers_matched_total();
  if (matches != records_matches_seen_) {
    records_matches_seen_ = matches;
    lookup_until_s_ = now + kLookUpWindowS;
  }
  if (now > lookup_until_s_ || now - last_lookup_s_ < 1.0) return;
  last_lookup_s_ = now;
  const auto held = assigner_->HeldEpisodes();
  if (held.empty()) return;
  const std::string& path = config_.feedback_database();
  if (access(path.c_str(), R_OK) != 0) return;  // not made yet: the collector has stored nothing
  std::string error;
  auto db = store::EpisodeStore::Open(path, &error);  // a reader: never moves the collector's file
  if (!db) {
    rt_.log().warn("cannot look up the episodes held: {}", error);
    return;
  }
  for (const auto& h : held) {
    records::EpisodeRecord r;
    bool found = false;
    if (!db->Get(h.episode_id, &r, &found, &error)) {
      rt_.log().warn("{}", error);
    } else if (found && !seen_.count(h.episode_id)) {
      rt_.counters().Add("records_recovered");
      rt_.log().info("{} was stored without its record reaching this trainer: taken from {}", h.episode_id, path);
      TakeRecord(r);
    }
  }
}

void TrainerNode::HandOut(double now_s) {
  if (!readers_waited_) {
    if (assignments_->matched() < config_.episodes().wait_for_readers()) return;
    readers_waited_ = true;
  }
  std::vector<std::string> events;
  const auto out = assigner_->Poll(now_s, &events);
  for (const auto& line : events) rt_.log().warn("{}", line);
  // Written ahead of the assignments: a trainer KILLed after sending one resumes holding it (and
  // finds its record); one KILLed before sends it again once start_timeout_s passes.
  SaveState();
  for (const auto& h : out) {
    msg::Task t = TaskOf(h.index, h.robot_id, h.episode_id);
    t.min_policy_version(version_);  // run with the newest model, which went out before this task
    msg::EpisodeAssignment a;
    a.robot_id(h.robot_id);
    a.assignment_id(h.episode_id);
    a.episode_id(h.episode_id);
    a.home_seed(pool_->episode(h.index).home_seed);
    a.task(t);
    a.policy_version(version_);
    a.retry_of(h.retry_of);
    // The assignment first: camera_source takes a task for an episode it does not know as a new
    // episode in the home it is in (`mnemo task`), so the task must find the new home already set.
    assignments_->Write(a);
    tasks_->Write(t);
    current_task_[h.robot_id] = t;
    rt_.log().info("{} {} to {}: home {}: {}", h.resend ? "sent again" : "handed out", h.episode_id, h.robot_id,
                   a.home_seed(), t.instruction());
  }
  CountAssigner();
}

void TrainerNode::CountAssigner() {
  const auto c = assigner_->counts();
  auto& n = rt_.counters();
  n.Get("workers") = static_cast<int64_t>(c.workers);
  n.Get("episodes_handed_out") = static_cast<int64_t>(c.handed_out);
  n.Get("episodes_finished") = static_cast<int64_t>(c.finished);
  n.Get("episodes_given_back") = static_cast<int64_t>(c.given_back);
  n.Get("episodes_in_flight") = static_cast<int64_t>(c.in_flight);
  n.Get("episodes_dropped") = static_cast<int64_t>(c.dropped);
  n.Get("assignments_resent") = static_cast<int64_t>(c.resent);
  n.Get("episodes_done") = assigner_->Done() ? 1 : 0;
}

void TrainerNode::OnRecord(const msg::EpisodeRecord& m) {
  records::EpisodeRecord r;
  if (!r.ParseFromArray(m.record().data(), static_cast<int>(m.record().size())) || r.episode_id() != m.episode_id()) {
    rt_.Reject("records_rejected", "episode record " + m.episode_id(), "its record field is not an EpisodeRecord of it");
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  TakeRecord(r);
}

void TrainerNode::TakeRecord(const records::EpisodeRecord& r) {
  if (!seen_.insert(r.episode_id()).second) {
    rt_.counters().Add("duplicate_records");
    return;
  }
  const auto learned = learner_.Learn(r);
  const ExperienceCounts& n = learned.counts;
  rt_.counters().Add("step_examples", learned.step_examples);
  rt_.counters().Add("step_pairs", learned.step_pairs);
  rt_.counters().Add("records");
  rt_.counters().Add("searches", n.searches);
  rt_.counters().Add("found_observations", n.found);
  rt_.counters().Add("not_found_observations", n.not_found);
  rt_.counters().Add("instance_count_tasks", n.instance_tasks);
  rt_.counters().Add("other_side_looks", n.looks);
  rt_.counters().Add("other_side_looks_found", n.look_found);
  rt_.log().info("learned from {}: {} searches ({} found, {} not found), {} looks from the other side ({} of {} seen added)",
                 r.episode_id(), n.searches, n.found, n.not_found, n.looks, n.look_found, n.look_seen);
  if (++in_round_ >= config_.round_episodes()) {
    in_round_ = 0;
    Publish();
  }
  // After the refit: the worker's next episode is planned with the version this record made.
  std::string robot;
  bool finished = false;
  if (assigner_) {
    robot = assigner_->HolderOf(r.episode_id());
    finished = assigner_->Finished(r.episode_id(), r.complete(), r.outcome().success(), r.incomplete_reason(), SteadySeconds());
  }
  // The record learned and its count in the pool go in together: a KILL after this point leaves
  // both, before it neither (and the record is looked up again after the restart).
  SaveState(&r);
  if (finished) {
    // Its episode is over: a planner that starts later must not take its task up.
    auto it = current_task_.find(robot);
    if (it != current_task_.end() && it->second.episode_id() == r.episode_id()) {
      tasks_->Dispose(it->second);
      current_task_.erase(it);
    }
    HandOut(SteadySeconds());  // its next episode now, not at the next tick
  }
}

void TrainerNode::Publish() {
  planning::StepSuccessModel::FitOptions fo;
  fo.l2 = config_.step_model_l2();
  fo.category_l2 = config_.step_model_category_l2();
  planning::StepSuccessModel::FitReport fit;
  const records::LikelihoodModel proto = learner_.Policy(fo, &fit);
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
  rt_.log().info("published policy version {} ({} likelihood counts, {} records; step model from {} steps and {} pairs, "
                 "log loss {:.3f}{})",
                 version_, learner_.likelihood_counts(), seen_.size(), learner_.step_examples(), learner_.step_pairs(),
                 fit.mean_log_loss, fit.converged || !proto.has_step_success() ? "" : ", not converged");
}

int TrainerNode::Run() {
  rt_.AnnounceReady();
  if (!assigner_) {
    WaitForShutdown();
    return kExitOk;
  }
  // Lost workers, timeouts and idle workers are checked five times a second.
  while (!ShutdownRequested()) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      LookUpMissedRecords();
      HandOut(SteadySeconds());
    }
    WaitForShutdown(std::chrono::milliseconds(200));
  }
  return kExitOk;
}

}  // namespace mnemo::trainer
