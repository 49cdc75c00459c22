#include "feedback_service.h"

#include <chrono>

#include "feedback_msg.h"

namespace mnemo::feedback {
namespace {

double UnixNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

std::unique_ptr<FeedbackService> FeedbackService::Create(const config::FeedbackConfig& config, ServiceContext& ctx,
                                                         FeedbackPort& port, std::string* error) {
  std::unique_ptr<FeedbackService> s(new FeedbackService(config, ctx, port));
  if (!s->Open(error)) return nullptr;
  return s;
}

bool FeedbackService::Open(std::string* error) {
  std::string quarantined;
  store_ = store::EpisodeStore::Open(config_.database(), error, &quarantined);
  if (!store_) return false;
  if (config_.max_database_mib() > 0 && !store_->LimitSize(config_.max_database_mib(), error)) return false;
  if (!quarantined.empty()) {
    // Its episodes are in the file moved aside, for a user to recover with sqlite3's .recover.
    ctx_.counters().Add("databases_quarantined");
    ctx_.log().error("{} was damaged; moved aside to {}; storing into a new one", config_.database(), quarantined);
  }
  // Episodes in flight when the last collector stopped go on collecting; the ones whose events
  // were missed while it was down are stored as incomplete when their grace or staleness runs out.
  std::vector<std::string> bad;
  const double now = UnixNow();
  collector_.Started(now);
  for (auto& r : store_->InFlight(&bad)) {
    ctx_.log().info("resuming episode {} of {} ({} steps so far{})", r.episode_id(), r.robot_id(), r.steps_size(),
                    r.has_outcome() ? ", verdict in" : "");
    collector_.Resume(std::move(r), now);
    ctx_.counters().Add("episodes_resumed");
  }
  for (const auto& b : bad) ctx_.Reject("journal_rejected", config_.database(), b);
  return true;
}

bool FeedbackService::FirstMemoryAfter(const std::string& robot, const std::string& action_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (action_id.empty() || memory_step_[robot] == action_id) return false;
  memory_step_[robot] = action_id;
  return true;
}

void FeedbackService::On(const char* topic, const std::string& robot, const std::string& episode, const Apply& apply) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double now = UnixNow();
  const std::string what = std::string(topic) + " of episode " + episode + " (" + robot + ")";
  if (!collector_.InFlight(episode) && store_->Has(episode)) {
    ctx_.counters().Add("events_of_stored_episodes");
    return;
  }
  std::string why;
  if (!apply(collector_, now, &why)) {
    ctx_.Reject("events_refused", what, why);
    return;
  }
  ctx_.counters().Add("events");
  std::string error;
  if (const auto* r = collector_.InFlight(episode); r && !store_->Journal(*r, now, &error)) {
    WriteFailed("journal_errors", what, error);
  }
  StoreFinished(now, false);
}

void FeedbackService::Tick() {
  std::lock_guard<std::mutex> lock(mutex_);
  StoreFinished(UnixNow(), true);
}

size_t FeedbackService::unstored() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return unstored_.size();
}

void FeedbackService::StoreFinished(double now, bool retry_unstored) {
  Collector::Dropped dropped;
  auto finished = collector_.TakeFinished(now, &dropped);
  auto discard = [&](const std::string& episode) {
    if (std::string error; !store_->Discard(episode, &error)) WriteFailed("journal_errors", episode, error);
  };
  for (const auto& episode : dropped.never_tasked) {
    ctx_.counters().Add("episodes_never_tasked");
    ctx_.log().debug("{}: no task, step or verdict ever came (an idle start-up's map): not an episode", episode);
    discard(episode);
  }
  for (const auto& episode : dropped.never_judged) {
    ctx_.counters().Add("episodes_never_judged");
    ctx_.log().warn("{}: dropped, not stored: no judge (map, result, step value or verdict) ever spoke for it; "
                    "its events came from another writer only", episode);
    discard(episode);
  }
  for (const auto& episode : dropped.evicted) {
    ctx_.counters().Add("episodes_evicted_unjudged");
    ctx_.log().warn("{}: evicted unstored to make room (max_in_flight episodes in flight): no judge ever spoke for it",
                    episode);
    discard(episode);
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
        ctx_.counters().Add("episodes_left_to_the_journal");
      }
      continue;
    }
    WriteSucceeded();
    if (!inserted) {
      ctx_.counters().Add("duplicate_episodes");
      continue;
    }
    ctx_.counters().Add(r.complete() ? "episodes_stored" : "episodes_incomplete");
    if (!r.complete()) ctx_.log().warn("episode {} stored as incomplete: {}", r.episode_id(), r.incomplete_reason());
    ctx_.log().info("stored episode {} of {}: {} steps, {}", r.episode_id(), r.robot_id(), r.steps_size(),
                    r.has_outcome() ? (r.outcome().success() ? "success" : "failure") : "no verdict");
    port_.PublishRecord(ToMsg(r));
  }
}

void FeedbackService::WriteFailed(const std::string& counter, const std::string& what, const std::string& error) {
  if (!store_->last_error_was_full()) {
    ctx_.Reject(counter, what, error);
    return;
  }
  ctx_.counters().Add("out_of_space");
  // The last error first: a health sample that says DEGRADED also says why.
  ctx_.Reject(counter, what, "no space left for " + store_->path() + ": " + error);
  if (!out_of_space_) {
    out_of_space_ = true;
    port_.SetDegraded(true);
    ctx_.log().error("{}: no space left (the disk, or the file's size limit): episodes wait in memory until it has some",
                     store_->path());
  }
}

void FeedbackService::WriteSucceeded() {
  if (!out_of_space_) return;
  out_of_space_ = false;
  port_.SetDegraded(false);
  ctx_.log().info("{}: writable again; {} episodes still to store", store_->path(), unstored_.size());
}

}  // namespace mnemo::feedback
