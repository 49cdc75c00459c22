#pragma once
// The feedback collector's service without DDS: the Collector (joining each episode's events)
// over the EpisodeStore (the journal of episodes in flight, and the finished ones, stored once by
// episode_id). Every event is journalled before On returns, so an event handed over survives a
// SIGKILL right after; each finished episode is stored and then published (FeedbackPort) for the
// trainer. A store that refuses a write for want of space turns the service DEGRADED until a
// write succeeds; the finished episodes it refused are kept (at most kMaxUnstored) and tried again
// on every Tick.
//
// Thread-safe: reader callbacks call On from their threads, the run loop Tick.
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "collector.h"
#include "feedback_config.h"
#include "core/service_context.h"
#include "mnemo/config/feedback.pb.h"
#include "mnemo/msg/feedback.h"
#include "store/episode_store.h"

namespace mnemo::feedback {

class FeedbackPort {
 public:
  virtual ~FeedbackPort() = default;
  /// A stored episode, for the trainer (mnemo/feedback/episodes).
  virtual void PublishRecord(const msg::EpisodeRecord& r) = 0;
  /// Out of space (true) or writable again (false): the service's health state.
  virtual void SetDegraded(bool degraded) = 0;
};

class FeedbackService {
 public:
  /// Opens the database (a damaged one is moved aside and a new one made) and resumes the episodes
  /// in flight when the last collector stopped. nullptr with `error` when it cannot be opened.
  static std::unique_ptr<FeedbackService> Create(const config::FeedbackConfig& config, ServiceContext& ctx,
                                                 FeedbackPort& port, std::string* error);

  /// One event of `episode` (`topic` names it in logs): `apply` adds it to the collector at `now`
  /// (Unix seconds), false with `why` when refused (counted as events_refused). Dropped, counted,
  /// when the episode is stored already: a replayed stream never stores an episode twice.
  using Apply = std::function<bool(Collector& collector, double now, std::string* why)>;
  void On(const char* topic, const std::string& robot, const std::string& episode, const Apply& apply);
  /// True the first time `action_id` is the memory's last applied result for `robot`: the memory
  /// publishes a state per frame too, and only the first that includes a step's result is the
  /// step's "memory after".
  bool FirstMemoryAfter(const std::string& robot, const std::string& action_id);
  /// Stores what finished (grace or staleness ran out), the refused ones first.
  void Tick();
  /// Finished episodes the store refused so far (kept to be tried again).
  size_t unstored() const;
  const std::string& path() const { return store_->path(); }

  static constexpr size_t kMaxUnstored = 256;

 private:
  FeedbackService(const config::FeedbackConfig& c, ServiceContext& ctx, FeedbackPort& port)
      : config_(c), ctx_(ctx), port_(port), collector_(CollectorOptionsFrom(c)) {}
  bool Open(std::string* error);
  /// Stores the episodes the collector finished; with `retry_unstored` (the tick, not every
  /// event: a full disk must not turn each event into hundreds of failed commits) the refused ones
  /// again first. Lock held.
  void StoreFinished(double now, bool retry_unstored);
  /// A write the store refused, counted under `counter`. Out of space (the disk, or the file's
  /// limit), the service turns DEGRADED and its last error names the database. Lock held.
  void WriteFailed(const std::string& counter, const std::string& what, const std::string& error);
  void WriteSucceeded();

  config::FeedbackConfig config_;
  ServiceContext& ctx_;
  FeedbackPort& port_;
  mutable std::mutex mutex_;
  Collector collector_;
  std::unique_ptr<store::EpisodeStore> store_;
  std::map<std::string, std::string> memory_step_;  // robot -> last_action_id already attached
  // Finished episodes the store refused (a full disk): committed again on every tick, never
  // dropped while they fit here; beyond kMaxUnstored the journal alone keeps them.
  std::vector<records::EpisodeRecord> unstored_;
  bool out_of_space_ = false;
};

}  // namespace mnemo::feedback
