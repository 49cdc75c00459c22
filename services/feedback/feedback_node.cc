#include "feedback_node.h"

#include <algorithm>
#include <chrono>

#include "core/shutdown.h"
#include "dds/skills.h"
#include "dds/topics.h"
#include "feedback_msg.h"

namespace mnemo::feedback {
namespace {

double UnixNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

FeedbackNode::FeedbackNode(const config::FeedbackConfig& c, ServiceRuntime& rt)
    : config_(c),
      rt_(rt),
      collector_(CollectorOptionsFrom(c)) {}

FeedbackNode::~FeedbackNode() {
  memory_.reset();
  maps_.reset();
  task_feedback_.reset();
  step_feedback_.reset();
  results_.reset();
  actions_.reset();
  assignments_.reset();
  tasks_.reset();
}

std::unique_ptr<FeedbackNode> FeedbackNode::Create(const config::FeedbackConfig& config, ServiceRuntime& runtime,
                                                   std::string* error) {
  std::unique_ptr<FeedbackNode> n(new FeedbackNode(config, runtime));
  if (!n->Init(error)) return nullptr;
  return n;
}

bool FeedbackNode::Init(std::string* error) {
  return OpenStore(error) && Subscribe(error);
}

bool FeedbackNode::OpenStore(std::string* error) {
  std::string quarantined;
  store_ = store::EpisodeStore::Open(config_.database(), error, &quarantined);
  if (!store_) return false;
  if (config_.max_database_mib() > 0 && !store_->LimitSize(config_.max_database_mib(), error)) return false;
  if (!quarantined.empty()) {
    // Its episodes are in the file moved aside, for a user to recover with sqlite3's .recover.
    rt_.counters().Add("databases_quarantined");
    rt_.log().error("{} was damaged; moved aside to {}; storing into a new one", config_.database(), quarantined);
  }
  {
    // Episodes in flight when the last collector stopped go on collecting; the ones whose events
    // were missed while it was down are stored as incomplete when their grace or staleness runs out.
    std::vector<std::string> bad;
    const double now = UnixNow();
    for (auto& r : store_->InFlight(&bad)) {
      rt_.log().info("resuming episode {} of {} ({} steps so far{})", r.episode_id(), r.robot_id(), r.steps_size(),
                     r.has_outcome() ? ", verdict in" : "");
      collector_.Resume(std::move(r), now);
      rt_.counters().Add("episodes_resumed");
    }
    for (const auto& b : bad) rt_.Reject("journal_rejected", config_.database(), b);
  }
  return true;
}

bool FeedbackNode::Subscribe(std::string* error) {
  using namespace dds::topics;
  auto& p = rt_.participant();
  records_ = dds::Writer<msg::EpisodeRecordPubSubType>::Create(p, kEpisodeRecords, error);
  if (!records_) return false;
  // The journal topics' writers keep their recent events for this reader (QosClass::kJournal): a
  // collector that comes back reads them again, and what it stored already is counted and dropped.
  const auto replay = p.JournalReplayQos();
  tasks_ = rt_.Subscribe<msg::TaskPubSubType>(kTasks, [this](const msg::Task& t) {
    std::vector<records::GoalRecord> goals;
    for (const auto& g : t.goals()) goals.push_back(ToRecord(g));
    OnEvent("task", t.robot_id(), t.episode_id(), [&](double now, std::string* why) {
      return collector_.OnTask(now, t.robot_id(), t.episode_id(), t.task_id(), t.instruction(), goals, why);
    });
  }, error);
  assignments_ = rt_.Subscribe<msg::EpisodeAssignmentPubSubType>(kAssignments, [this](const msg::EpisodeAssignment& a) {
    OnEvent("assignment", a.robot_id(), a.episode_id(), [&](double now, std::string* why) {
      return collector_.OnAssignment(now, a.robot_id(), a.episode_id(), a.home_seed(), why);
    });
  }, error, &replay);
  actions_ = rt_.Subscribe<msg::ActionPubSubType>(kActions, [this](const msg::Action& a) {
    const records::StepRecord s = ToRecord(a);
    OnEvent("action", a.robot_id(), a.episode_id(), [&](double now, std::string* why) {
      return collector_.OnAction(now, a.robot_id(), a.episode_id(), a.step_index(), s, why);
    });
  }, error, &replay);
  results_ = rt_.Subscribe<msg::ActionResultPubSubType>(kActionResults, [this](const msg::ActionResult& r) {
    OnEvent("result", r.robot_id(), r.episode_id(), [&](double now, std::string* why) {
      return collector_.OnResult(now, r.robot_id(), r.episode_id(), r.action_id(), r.success(), r.calls_executed(),
                                 r.failure_reason(), r.travel_m(), r.sim_steps(), why);
    });
  }, error, &replay);
  step_feedback_ = rt_.Subscribe<msg::StepFeedbackPubSubType>(kStepFeedback, [this](const msg::StepFeedback& f) {
    OnEvent("step feedback", f.robot_id(), f.episode_id(), [&](double now, std::string* why) {
      return collector_.OnStepFeedback(now, f.robot_id(), f.episode_id(), f.action_id(), f.target_reached(), f.reason(), why);
    });
  }, error, &replay);
  task_feedback_ = rt_.Subscribe<msg::TaskFeedbackPubSubType>(kTaskFeedback, [this](const msg::TaskFeedback& f) {
    const records::OutcomeRecord o = ToRecord(f);
    OnEvent("task feedback", f.robot_id(), f.episode_id(), [&](double now, std::string* why) {
      return collector_.OnTaskFeedback(now, f.robot_id(), f.episode_id(), o, why);
    });
  }, error, &replay);
  maps_ = rt_.Subscribe<msg::StaticMapPubSubType>(kStaticMap, [this](const msg::StaticMap& m) {
    const std::vector<records::FurnitureRecord> furniture = FurnitureOf(m);
    OnEvent("static map", m.robot_id(), m.episode_id(), [&](double now, std::string* why) {
      return collector_.OnStaticMap(now, m.robot_id(), m.episode_id(), furniture, why);
    });
  }, error);
  memory_ = rt_.Subscribe<msg::MemoryStatePubSubType>(kMemoryState, [this](const msg::MemoryState& m) {
    // The memory publishes a state per frame too; only the first one that includes a new step's
    // result is the step's "memory after".
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (m.last_action_id().empty() || memory_step_[m.robot_id()] == m.last_action_id()) return;
      memory_step_[m.robot_id()] = m.last_action_id();
    }
    const std::vector<records::Sighting> seen = SightingsOf(m);
    OnEvent("memory state", m.robot_id(), m.episode_id(), [&](double now, std::string* why) {
      return collector_.OnMemoryAfter(now, m.robot_id(), m.episode_id(), m.last_action_id(), seen, why);
    });
  }, error);
  return tasks_ && assignments_ && actions_ && results_ && step_feedback_ && task_feedback_ && maps_ && memory_;
}

template <class F>
void FeedbackNode::OnEvent(const char* topic, const std::string& robot, const std::string& episode, F apply) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double now = UnixNow();
  const std::string what = std::string(topic) + " of episode " + episode + " (" + robot + ")";
  if (!collector_.InFlight(episode) && store_->Has(episode)) {
    // Idempotent by episode_id: a replayed or duplicated stream never stores an episode twice.
    rt_.counters().Add("events_of_stored_episodes");
    return;
  }
  std::string why;
  if (!apply(now, &why)) {
    rt_.Reject("events_refused", what, why);
    return;
  }
  rt_.counters().Add("events");
  std::string error;
  if (const auto* r = collector_.InFlight(episode); r && !store_->Journal(*r, now, &error)) {
    WriteFailed("journal_errors", what, error);
  }
  StoreFinished(now);
}

void FeedbackNode::StoreFinished(double now, bool retry_unstored) {
  std::vector<std::string> never_tasked;
  auto finished = collector_.TakeFinished(now, &never_tasked);
  for (const auto& episode : never_tasked) {
    rt_.counters().Add("episodes_never_tasked");
    rt_.log().debug("{}: no task, step or verdict ever came (an idle start-up's map): not an episode", episode);
    if (std::string error; !store_->Discard(episode, &error)) WriteFailed("journal_errors", episode, error);
  }
  if (retry_unstored) {
    // What the store refused before goes first, in the order it finished.
    finished.insert(finished.begin(), std::make_move_iterator(unstored_.begin()), std::make_move_iterator(unstored_.end()));
    unstored_.clear();
  }
  for (auto& r : finished) {
    bool inserted = false;
    std::string error;
    if (!store_->Commit(r, now, &inserted, &error)) {
      WriteFailed("store_errors", "episode " + r.episode_id(), error);
      // Tried again on the next tick; past the bound, the journal keeps it for the next start
      // (when its journal row was written).
      if (unstored_.size() < kMaxUnstored) {
        unstored_.push_back(std::move(r));
      } else {
        rt_.counters().Add("episodes_left_to_the_journal");
      }
      continue;
    }
    WriteSucceeded();
    if (!inserted) {
      rt_.counters().Add("duplicate_episodes");
      continue;
    }
    rt_.counters().Add(r.complete() ? "episodes_stored" : "episodes_incomplete");
    if (!r.complete()) rt_.log().warn("episode {} stored as incomplete: {}", r.episode_id(), r.incomplete_reason());
    rt_.log().info("stored episode {} of {}: {} steps, {}", r.episode_id(), r.robot_id(), r.steps_size(),
                   r.has_outcome() ? (r.outcome().success() ? "success" : "failure") : "no verdict");
    records_->Write(ToMsg(r));
  }
}

void FeedbackNode::WriteFailed(const std::string& counter, const std::string& what, const std::string& error) {
  if (!store_->last_error_was_full()) {
    rt_.Reject(counter, what, error);
    return;
  }
  rt_.counters().Add("out_of_space");
  // The last error first: a health sample that says DEGRADED also says why.
  rt_.Reject(counter, what, "no space left for " + store_->path() + ": " + error);
  if (!out_of_space_) {
    out_of_space_ = true;
    rt_.health().SetState(msg::SERVICE_DEGRADED);
    rt_.log().error("{}: no space left (the disk, or the file's size limit): episodes wait in memory until it has some",
                    store_->path());
  }
}

void FeedbackNode::WriteSucceeded() {
  if (!out_of_space_) return;
  out_of_space_ = false;
  rt_.health().SetState(msg::SERVICE_RUNNING);
  rt_.log().info("{}: writable again; {} episodes still to store", store_->path(), unstored_.size());
}

int FeedbackNode::Run() {
  rt_.AnnounceReady();
  // Not below 3 s: a loaded machine (a sanitizer build, -j2) can hold a loop for a second, and
  // short leases are the tests' own.
  const double lease_s = std::max(3.0, rt_.participant().LeaseDurationS());
  auto last_tick = std::chrono::steady_clock::now();
  bool rejoin = false;
  while (!WaitForShutdown(std::chrono::milliseconds(200))) {
    const auto tick = std::chrono::steady_clock::now();
    const double away_s = std::chrono::duration<double>(tick - last_tick).count();
    last_tick = tick;
    if (away_s > lease_s) {
      // The process was stopped (SIGSTOP, a frozen host) longer than the lease: every peer has
      // dropped it, and Fast DDS 2.9 did not always match it again (Stop.AFeedbackCollector...
      // lost the episode judged meanwhile under load: the collector heard nothing after it
      // resumed). A new process is matched like any restart, the journal topics' writers replay
      // what it missed, and its journal holds what it had: exit for the launcher to restart it.
      rt_.log().warn("this collector was stopped for {:.1f} s, longer than its lease ({:.1f} s, 3 s at least): its peers dropped it; "
                     "exiting to be restarted as a new participant", away_s, lease_s);
      rt_.counters().Add("stalls_past_lease");
      rejoin = true;
      break;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    StoreFinished(UnixNow(), /*retry_unstored=*/true);
    // Readers this writer knows (its side of the match): a launcher waits on it before any
    // episode starts, since a volatile record written before then never reaches that reader.
    rt_.counters().Get("record_readers") = static_cast<int64_t>(records_->matched());
  }
  std::lock_guard<std::mutex> lock(mutex_);
  StoreFinished(UnixNow(), /*retry_unstored=*/true);
  if (!unstored_.empty()) {
    // Never silently: what the store refused to the end, and where its events still are.
    rt_.log().error("stopping with {} finished episodes not stored ({}): their events are in the journal where it "
                    "had room; the next start resumes those", unstored_.size(), store_->path());
    return kExitFailure;
  }
  return rejoin ? kExitFailure : kExitOk;  // non-zero: a launcher (mnemo, systemd's on-failure) restarts it
}

}  // namespace mnemo::feedback
