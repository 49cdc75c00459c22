#include "trainer_service.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>

#include "dds/convert.h"
#include "dds/world_msg.h"
#include "experience.h"
#include "trainer_config.h"
#include "store/episode_store.h"
#include "mnemo/records/episode.pb.h"
#include "mnemo/records/likelihood.pb.h"
#include "world/tasks.h"

namespace mnemo::trainer {

TrainerService::TrainerService(const config::TrainerConfig& c, ServiceContext& ctx, TrainerPort& port)
    : config_(c), ctx_(ctx), port_(port), learner_(LikelihoodOptionsFrom(c)) {}

std::unique_ptr<TrainerService> TrainerService::Create(const config::TrainerConfig& config, ServiceContext& ctx,
                                                       TrainerPort& port, std::string* error) {
  std::unique_ptr<TrainerService> s(new TrainerService(config, ctx, port));
  if (!s->Init(error)) return nullptr;
  return s;
}

bool TrainerService::Init(std::string* error) {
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
    ctx_.counters().Get("records_resumed") = relearned;
    ctx_.log().info("resumed from {}: {} records learned again, policy version {} before the restart", config_.state_db(),
                   relearned, version_);
  }
  if (config_.has_episodes() && !InitEpisodes(error)) return false;
  // Resumed models go out as the next version: versions only go up, across restarts too.
  if (saved_ && !seen_.empty()) Publish();
  SaveState();
  return true;
}

bool TrainerService::OpenState(std::string* error) {
  std::string quarantined;
  state_ = TrainerStore::Open(config_.state_db(), error, &quarantined);
  if (!state_) {
    *error = "state_db: " + *error;
    return false;
  }
  if (!quarantined.empty()) {
    ctx_.counters().Add("state_quarantined");
    ctx_.log().error("state_db {} failed its check and was moved aside to {}: starting over", config_.state_db(), quarantined);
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

bool TrainerService::LearnInitialRecords(std::string* error) {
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
  ctx_.counters().Get("initial_records") = learned;
  ctx_.log().info("learned {} episodes from {} ({} incomplete or repeated skipped)", learned, config_.initial_records(), skipped);
  if (learned > 0 && !saved_) Publish();  // version 1: the policy the first rollout plans with (resumed: Init publishes)
  return true;
}

bool TrainerService::InitEpisodes(std::string* error) {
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
  ctx_.log().info("handing out episodes: {} homes with a task in seeds {}-{}, sampling {}, run id {}", pool_->size(),
                 e.first_seed(), e.last_seed(), e.sampling(), ao.run_id);
  return true;
}

msg::Task TrainerService::TaskOf(size_t index, const std::string& robot_id, const std::string& episode_id) const {
  msg::Task t = pool_tasks_[index];
  t.robot_id(robot_id);
  t.episode_id(episode_id);
  t.task_id(episode_id);  // one task per episode, as `mnemo run` names them
  return t;
}

bool TrainerService::ResumeEpisodes(std::string* error) {
  const auto& s = *saved_;
  if (static_cast<size_t>(s.pool_size()) != pool_->size()) {
    *error = "state_db " + config_.state_db() + ": its pool has " + std::to_string(s.pool_size()) + " homes, this one " +
             std::to_string(pool_->size());
    return false;
  }
  for (size_t i = 0; i < pool_->size(); ++i) pool_->SetCounts(i, s.pool(static_cast<int>(i)).attempts(), s.pool(static_cast<int>(i)).successes());
  std::string why;
  if (!assigner_->Restore(s.assigner(), port_.Now(), &why)) {
    *error = "state_db " + config_.state_db() + ": " + why;
    return false;
  }
  // Their tasks were written by the trainer that died: kept to be disposed of when they end.
  for (const auto& h : assigner_->HeldEpisodes()) {
    current_task_[h.robot_id] = TaskOf(h.index, h.robot_id, h.episode_id);
  }
  const auto c = assigner_->counts();
  ctx_.log().info("resumed run {}: {} handed out, {} finished, {} held by workers", run_id_, c.handed_out, c.finished,
                 c.in_flight);
  return true;
}

records::TrainerState TrainerService::State() const {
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

void TrainerService::SaveState(const records::EpisodeRecord* learned) {
  if (!state_) return;
  const records::TrainerState s = State();
  std::string bytes;
  s.SerializeToString(&bytes);
  if (!learned && bytes == last_saved_) return;
  std::string error;
  if (!state_->Save(s, learned, &error)) {
    ctx_.counters().Add("state_write_errors");
    ctx_.log().error("cannot save the trainer's state (a restart resumes from the last one saved): {}", error);
    return;
  }
  last_saved_ = std::move(bytes);
}

void TrainerService::LookUpMissedRecords() {
  if (port_.RecordWriters() == 0 || !assigner_ || config_.feedback_database().empty()) return;
  const double now = port_.Now();
  // A collector (re)matched, or this trainer restarted: a record published while this reader did
  // not listen, or before the collector's side of the match was in (matching is not symmetric),
  // went to no one. The held episodes are looked up in the collector's database once a second
  // for a while; records that come by the topic meanwhile end the episodes first.
  const uint64_t matches = port_.RecordWriterMatchesTotal();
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
    ctx_.log().warn("cannot look up the episodes held: {}", error);
    return;
  }
  for (const auto& h : held) {
    records::EpisodeRecord r;
    bool found = false;
    if (!db->Get(h.episode_id, &r, &found, &error)) {
      ctx_.log().warn("{}", error);
    } else if (found && !seen_.count(h.episode_id)) {
      ctx_.counters().Add("records_recovered");
      ctx_.log().info("{} was stored without its record reaching this trainer: taken from {}", h.episode_id, path);
      TakeRecord(r);
    }
  }
}

void TrainerService::HandOut(double now_s) {
  if (!readers_waited_) {
    if (port_.AssignmentReaders() < static_cast<size_t>(config_.episodes().wait_for_readers())) return;
    readers_waited_ = true;
  }
  std::vector<std::string> events;
  const auto out = assigner_->Poll(now_s, &events);
  for (const auto& line : events) ctx_.log().warn("{}", line);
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
    port_.PublishAssignment(a);
    port_.PublishTask(t);
    current_task_[h.robot_id] = t;
    ctx_.log().info("{} {} to {}: home {}: {}", h.resend ? "sent again" : "handed out", h.episode_id, h.robot_id,
                   a.home_seed(), t.instruction());
  }
  CountAssigner();
}

void TrainerService::CountAssigner() {
  const auto c = assigner_->counts();
  auto& n = ctx_.counters();
  n.Get("workers") = static_cast<int64_t>(c.workers);
  n.Get("episodes_handed_out") = static_cast<int64_t>(c.handed_out);
  n.Get("episodes_finished") = static_cast<int64_t>(c.finished);
  n.Get("episodes_given_back") = static_cast<int64_t>(c.given_back);
  n.Get("episodes_in_flight") = static_cast<int64_t>(c.in_flight);
  n.Get("episodes_dropped") = static_cast<int64_t>(c.dropped);
  n.Get("assignments_resent") = static_cast<int64_t>(c.resent);
  n.Get("episodes_done") = assigner_->Done() ? 1 : 0;
}

void TrainerService::OnRecord(const msg::EpisodeRecord& m) {
  records::EpisodeRecord r;
  if (!r.ParseFromArray(m.record().data(), static_cast<int>(m.record().size())) || r.episode_id() != m.episode_id()) {
    ctx_.Reject("records_rejected", "episode record " + m.episode_id(), "its record field is not an EpisodeRecord of it");
    return;
  }
  TakeRecord(r);
}

void TrainerService::TakeRecord(const records::EpisodeRecord& r) {
  if (!seen_.insert(r.episode_id()).second) {
    ctx_.counters().Add("duplicate_records");
    return;
  }
  const auto learned = learner_.Learn(r);
  const ExperienceCounts& n = learned.counts;
  ctx_.counters().Add("step_examples", learned.step_examples);
  ctx_.counters().Add("step_pairs", learned.step_pairs);
  ctx_.counters().Add("records");
  ctx_.counters().Add("searches", n.searches);
  ctx_.counters().Add("found_observations", n.found);
  ctx_.counters().Add("not_found_observations", n.not_found);
  ctx_.counters().Add("instance_count_tasks", n.instance_tasks);
  ctx_.counters().Add("other_side_looks", n.looks);
  ctx_.counters().Add("other_side_looks_found", n.look_found);
  ctx_.counters().Add("label_checks", n.label_checks);
  ctx_.counters().Add("label_checks_gone", n.label_gone);
  ctx_.counters().Add("label_truths", n.label_truths);
  ctx_.log().info("learned from {}: {} searches ({} found, {} not found), {} looks from the other side ({} of {} seen added), "
                  "{} entity checks ({} gone, {} said what it was)",
                  r.episode_id(), n.searches, n.found, n.not_found, n.looks, n.look_found, n.look_seen, n.label_checks,
                  n.label_gone, n.label_truths);
  if (++in_round_ >= config_.round_episodes()) {
    in_round_ = 0;
    Publish();
  }
  // After the refit: the worker's next episode is planned with the version this record made.
  std::string robot;
  bool finished = false;
  if (assigner_) {
    robot = assigner_->HolderOf(r.episode_id());
    finished = assigner_->Finished(r.episode_id(), r.complete(), r.outcome().success(), r.incomplete_reason(), port_.Now());
  }
  // The record learned and its count in the pool go in together: a KILL after this point leaves
  // both, before it neither (and the record is looked up again after the restart).
  SaveState(&r);
  if (finished) {
    // Its episode is over: a planner that starts later must not take its task up.
    auto it = current_task_.find(robot);
    if (it != current_task_.end() && it->second.episode_id() == r.episode_id()) {
      port_.DisposeTask(it->second);
      current_task_.erase(it);
    }
    HandOut(port_.Now());  // its next episode now, not at the next tick
  }
}

void TrainerService::Publish() {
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
  port_.PublishPolicy(u);
  ctx_.counters().Get("policy_version") = version_;
  ctx_.log().info("published policy version {} ({} likelihood counts, {} records; step model from {} steps and {} pairs, "
                 "log loss {:.3f}{})",
                 version_, learner_.likelihood_counts(), seen_.size(), learner_.step_examples(), learner_.step_pairs(),
                 fit.mean_log_loss, fit.converged || !proto.has_step_success() ? "" : ", not converged");
}

void TrainerService::OnHealth(const msg::Health& h) {
  // A worker's instance changes when it restarts.
  if (!assigner_ || !IsWorkerHealth(h)) return;
  assigner_->Heard(h.robot_id(), h.instance(), h.state() == msg::SERVICE_STOPPING, port_.Now());
}

void TrainerService::OnStaticMap(const msg::StaticMap& m) {
  if (assigner_) assigner_->Started(m.robot_id(), m.episode_id(), port_.Now());  // its worker started the episode
}

void TrainerService::Tick() {
  if (!assigner_) return;
  LookUpMissedRecords();
  HandOut(port_.Now());
}

}  // namespace mnemo::trainer
