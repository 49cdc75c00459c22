#pragma once
// Hands out training episodes to rollout workers and takes back the ones a lost worker leaves:
// the trainer's side of "roll out where the policy fails most". No DDS: the node feeds it what it
// hears (health, static maps, episode records) with the time, and writes what Poll() returns.
//
// A worker holds at most one episode. Its next comes once the feedback collector's record of the
// last one is in, so every rollout the pool counts is one the collector stored. A worker is lost
// when its health goes silent for worker_lost_s or it comes back as another process (a restart:
// its world was reset); its episode then goes back to the front of the queue and is handed out
// again, to whichever worker is idle first, under a new episode id (the collector stores the
// dead one as incomplete, so no episode id is stored twice and none is lost).
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "ddaft.h"
#include "mnemo/records/trainer_state.pb.h"

namespace mnemo::trainer {

struct AssignerOptions {
  std::string run_id = "run";
  bool sequential = false;          ///< each pool episode once, in order; else drawn from the pool
  uint32_t max_rollouts = 0;        ///< new rollouts to hand out; 0: the pool once (sequential) or no end
  double worker_lost_s = 5;         ///< silent this long: lost
  double start_timeout_s = 10;      ///< handed out, not started this long: sent again
  double episode_timeout_s = 600;   ///< started, no record this long: given back
  uint32_t max_retries = 3;         ///< given back more often: dropped
  /// Polls further apart than this mean the assigner itself did not run (its process stopped or
  /// starved): the gap is not held against the workers. 0: every gap counts (tests that step time).
  double stall_s = 0;
};

/// One assignment to send (or to send again: `resend`).
struct Handout {
  std::string robot_id;
  std::string episode_id;  ///< also the assignment id
  size_t index = 0;        ///< into the pool
  uint32_t retry = 0;      ///< 0 for a first hand-out
  bool resend = false;
  std::string retry_of;    ///< the first hand-out of the episode this one repeats ("" for a first hand-out)
};

class Assigner {
 public:
  /// `pool` is borrowed (results are recorded into it) and must outlive the assigner.
  Assigner(EpisodePool* pool, AssignerOptions options, uint64_t rng_seed);

  /// A worker's health at `now_s`. `instance` names its process; a new one for a robot that held
  /// an episode means the episode is gone. `stopping`: its last sample (a clean stop).
  void Heard(const std::string& robot_id, const std::string& instance, bool stopping, double now_s);
  /// The worker published the static map of `episode_id`: the episode started.
  void Started(const std::string& robot_id, const std::string& episode_id, double now_s);
  /// The collector's record of `episode_id`. A complete one counts as a rollout of its pool
  /// episode and frees the worker; an incomplete one of an episode still held gives it back.
  /// False for an episode this assigner does not hold (another run's, or one already given back).
  bool Finished(const std::string& episode_id, bool complete, bool success, const std::string& why, double now_s);

  /// Gives back what lost or timed-out workers held, and returns what to send now. `events`
  /// collects one line per give-back, re-send or drop, for the log.
  std::vector<Handout> Poll(double now_s, std::vector<std::string>* events);

  /// Every rollout the budget allows was handed out and finished (never, without a budget).
  bool Done() const;

  struct Counts {
    uint64_t handed_out = 0;   ///< new rollouts handed out
    uint64_t finished = 0;     ///< complete records counted
    uint64_t given_back = 0;   ///< episodes a lost worker or a timeout returned to the queue
    uint64_t resent = 0;       ///< assignments sent again (not started in time)
    uint64_t dropped = 0;      ///< given back more than max_retries times
    size_t workers = 0;        ///< known and not lost
    size_t in_flight = 0;
  };
  Counts counts() const;
  /// The worker holding `episode_id`, or "".
  std::string HolderOf(const std::string& episode_id) const;
  /// Every episode a worker holds: (robot, episode id, pool index).
  struct HeldBy {
    std::string robot_id, episode_id;
    size_t index = 0;
  };
  std::vector<HeldBy> HeldEpisodes() const;

  /// What a restarted trainer needs to go on: names used, queue, who holds what, counts, the
  /// random stream. Times are not kept (they are this process's steady clock).
  records::AssignerState Save() const;
  /// Resumes from Save()'s state at `now_s`: every held episode's clocks start again now, and its
  /// worker counts as heard now (it is lost if it stays silent for worker_lost_s). False, with
  /// `error`, when the state does not fit this pool.
  bool Restore(const records::AssignerState& state, double now_s, std::string* error);

 private:
  struct Held {
    std::string episode_id;
    size_t index = 0;
    uint32_t retry = 0;
    std::string retry_of;
    double handed_s = 0;
    std::optional<double> started_s;
  };
  struct Worker {
    std::string instance;
    double heard_s = 0;
    bool lost = false;
    std::optional<Held> held;
  };
  struct Queued {
    size_t index = 0;
    uint32_t retry = 0;
    std::string retry_of;  // the given-up episode, for a retry
  };
  void GiveBack(Worker& w, const std::string& robot, const std::string& why, std::vector<std::string>* events);
  std::optional<Queued> NextEpisode();
  std::string EpisodeName(const Queued& q);

  EpisodePool* pool_;
  AssignerOptions options_;
  std::mt19937_64 rng_;
  std::map<std::string, Worker> workers_;  // by robot id; ordered, so hand-outs are deterministic
  std::deque<Queued> queue_;               // given back, handed out before anything new
  std::vector<std::string> pending_events_;  // from Heard/Finished, returned by the next Poll
  size_t next_sequential_ = 0;
  std::optional<double> last_poll_s_;
  uint64_t serial_ = 0;  // rollouts named so far (ids stay unique across re-assignments)
  Counts counts_;
};

}  // namespace mnemo::trainer
