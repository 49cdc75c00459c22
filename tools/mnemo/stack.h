#pragma once
// The stack users run, as separate processes: camera_source (the simulated robot and judge),
// memory and planner, started on one DDS domain and driven over DDS the way `mnemo run` does.
// Every command that runs episodes (`mnemo run`, `mnemo bench tasks`) goes through this one
// path, so what a benchmark measures is what ships.
//
// The CLI's own participant publishes assignments and tasks and listens to what the services
// say; it keeps only the current episode's samples (bounded), never the whole run's.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/domain_lease.h"
#include "core/shutdown.h"
#include "core/subprocess.h"
#include "dds/endpoint.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "world/tasks.h"

namespace CLI {
class App;
}

namespace mnemo::tools {

struct StackOptions {
  int domain = -1;                 ///< -1: lease a free one
  std::string robot_id = "robot_0";
  std::string detector = "faulty"; ///< camera_source sim.detector: "gt" | "faulty" | "hard"
  double person_rate = 0;
  bool planner = true;             ///< false: camera_source and memory only (exploration tours)
  std::string strategy = "lsp";
  std::string likelihood_file;     ///< a LikelihoodModel (text format) for the planner; "" uniform
  std::string log_level = "warn";
  bool echo_services = true;       ///< services' log lines on stderr, prefixed
  /// The feedback service's SQLite database; "" runs no feedback service.
  std::string feedback_db;
  /// Runs the trainer too, and the planner on its published likelihoods (needs feedback_db).
  bool learn = false;
  int round_episodes = 1;          ///< the trainer refits after this many episodes
  /// The trainer hands out the episodes (homes first_seed..last_seed, drawn by `sampling`) and
  /// the CLI follows them (FollowNext); needs feedback_db. Otherwise the CLI does (RunTask).
  bool trainer_assigns = false;
  uint64_t first_seed = 0, last_seed = 0;
  /// With trainer_assigns, how the trainer draws the episodes (trainer.proto EpisodeSource):
  /// "sequential" (each home once, in order: mnemo run), "ddaft" or "uniform" (max_rollouts
  /// draws, the trainer's DDAFT temperature and random seed; mnemo bench train).
  std::string sampling = "sequential";
  double temperature = 0.3;
  uint32_t max_rollouts = 0;
  uint64_t rng_seed = 1;
  /// With trainer_assigns: readers of mnemo/feedback/episodes already on the domain besides this
  /// CLI (an attached driver: the running trainer and the drivers started before it). The CLI
  /// waits until the feedback collector's writer has matched it too.
  int other_record_readers = 0;
  std::chrono::milliseconds episode_timeout{180000};
  /// camera_source also publishes mnemo/camera/frames_compressed (JPEG + PNG: for remote viewers).
  bool compressed = false;
  /// Fast DDS participant profile of every service and of the CLI; "" the services' default
  /// (mnemo.participant.local). mnemo.participant.network reaches other hosts and vendors, and a
  /// discovery server named by ROS_DISCOVERY_SERVER.
  std::string participant_profile;
  /// Every service publishes Fast DDS statistics (for Fast DDS Monitor).
  bool statistics = false;
  /// Start no service: join the ones already running on `domain` (`mnemo task` beside `mnemo up`).
  bool attach = false;
  /// A user's config file per service ("planner" -> planner.pbtxt) and field overrides
  /// ("planner.likelihood=llm"): how a backend is switched on from the config alone. Applied
  /// after the stack's own settings, so they win.
  std::map<std::string, std::string> service_configs;
  std::vector<std::string> service_overrides;
  /// A launch description's processes for this host (launch.h): exactly these are started, each
  /// with its own arguments, and the stack is only a supervisor (no CLI participant: the rest of
  /// the deployment may run elsewhere). Empty: the usual services of mnemo run / mnemo up.
  struct Process {
    std::string service;
    std::vector<std::string> args;
  };
  std::vector<Process> launch;
  /// Added to every service's environment (ROS_DISCOVERY_SERVER for a discovery-server client).
  std::vector<std::pair<std::string, std::string>> env;
  /// "ip:port": this stack also runs the Fast DDS discovery server (`fastdds discovery`) there.
  std::string discovery_server_listen;
};

/// Checks `--config SERVICE=FILE` and `--set SERVICE.field=value` arguments and fills `so`;
/// false with `error` naming the argument (an unknown service, a missing '=', no such file).
bool ParseServiceSettings(const std::vector<std::string>& configs, const std::vector<std::string>& sets, StackOptions* so,
                          std::string* error);
/// The --config and --set options of `mnemo run` and `mnemo up`.
void AddServiceSettings(CLI::App* cmd, std::vector<std::string>* configs, std::vector<std::string>* sets);

/// One step as the CLI saw it: the planner's program and the world's verdict.
struct StepLine {
  uint32_t index = 0;
  std::string action_id;
  std::string program;
  bool success = false;
  std::string failure_reason;
  /// The judge's step value. A line printed before it arrived carries the result's success;
  /// the episode's result replaces it with the judge's once that is in (see Stack::Collect).
  bool target_reached = false;
};

struct EpisodeResult {
  std::string episode_id;
  std::string instruction;
  uint64_t home_seed = 0;
  bool finished = false;          ///< the judge's TaskFeedback arrived
  /// With the trainer handing out episodes: the id it handed this episode out again under, when
  /// it gave it up before a verdict (its worker was lost). Empty otherwise.
  std::string superseded_by;
  /// With the trainer: the episode this one replaces (EpisodeAssignment::retry_of), whose verdict,
  /// if it came anyway, does not count. Empty for a first hand-out.
  std::string retry_of;
  std::string error;              ///< why not, when not
  msg::TaskFeedback outcome;      ///< the judge's verdict
  std::string planner_belief;     ///< the planner's final status message ("believes goals hold")
  std::vector<StepLine> steps;
  uint64_t memory_updates = 0;
  /// The longest the CLI waited for the memory's next update (from following the episode on), s.
  double longest_memory_update_wait_s = 0;
  /// When the CLI heard the episode's first memory update (Unix time, s; 0: none): what a bench
  /// that killed a process at a known time measures the recovery to.
  double first_memory_update_unix_s = 0;
  uint64_t op_stream_hash = 0;    ///< FNV-1a over every op of the episode, in order
  double seconds = 0;
  std::optional<msg::GroundTruth> final_truth;   ///< the judge's truth after the last step
  std::optional<msg::MemoryState> final_memory;  ///< the memory's newest state
  /// The feedback service's stored record of the episode (with a feedback service).
  std::optional<msg::EpisodeRecord> stored;
  uint32_t policy_version = 0;    ///< the newest policy version the planner's steps carried
  /// With the trainer: the policy version it handed the episode out for (Task::min_policy_version);
  /// an episode that ran an older one (policy_version below it) ran a stale policy.
  uint32_t assigned_policy_version = 0;
  /// Distinct writers of this robot's actions in the episode: 1 when one planner commanded it.
  size_t action_writers = 0;
  /// Where the robot really went (the judge's truth; world frame, metres), for the report's maps.
  std::vector<Eigen::Vector2d> path;
};

/// Prints one step as `mnemo run` and `mnemo task` show it (stderr): index, program, verdict.
void PrintStepLine(const StepLine& l);

/// Whether an episode followed from the trainer (FollowNext) is a rollout as the trainer counts
/// it: not when the trainer gave it up before its verdict (`superseded_by`) or the feedback
/// collector stored it incomplete; the trainer hands such an episode out again. False with
/// `why_not` saying which (the stored record's reason for an incomplete one).
bool CountsAsRollout(const EpisodeResult& r, std::string* why_not);
/// Whether `retry` (a hand-out with EpisodeAssignment::retry_of) replaces the episode counted as
/// `counted_id`, itself a retry of `counted_retry_of` ("" for a first hand-out): the verdict
/// that came anyway for an episode the trainer gave up is no rollout.
inline bool RetryReplaces(const EpisodeResult& retry, const std::string& counted_id, const std::string& counted_retry_of) {
  return !retry.retry_of.empty() && (counted_id == retry.retry_of || counted_retry_of == retry.retry_of);
}

using world::TaskForHome;  // the task each home's episode gives (world/tasks.h)

class Stack {
 public:
  /// Starts the processes and waits until each is ready and matched. nullptr with `error` (which
  /// carries a child's own last lines when it failed to start).
  static std::unique_ptr<Stack> Start(const StackOptions& options, std::string* error);
  ~Stack();

  int domain() const { return domain_; }
  /// Episode ids of this run are "<run id>/<name>": unique across runs, so a feedback database
  /// that outlives runs stores each episode once and never mistakes a new one for a replay.
  std::string EpisodeId(const std::string& name) const { return run_id_ + "/" + name; }
  /// With `learn`: the trainer's newest likelihood version once it is at least `min_version`.
  std::optional<msg::PolicyUpdate> WaitForPolicy(uint32_t min_version, std::chrono::milliseconds timeout);
  /// Runs `task` in home `seed` as episode `episode_id` until the judge's verdict (or the
  /// timeout). `on_step` sees each step as its result comes in.
  EpisodeResult RunTask(uint64_t seed, const std::string& episode_id, const world::Task& task,
                        const std::function<void(const StepLine&)>& on_step = {});
  /// With trainer_assigns: follows the next episode the trainer hands this robot, waiting up to
  /// `wait` for it to be handed out (nullopt if none was), until its verdict, the timeout, or
  /// the trainer giving it up (then `superseded_by` names the episode it became).
  /// `on_begin` sees its home seed and instruction as it starts.
  std::optional<EpisodeResult> FollowNext(std::chrono::milliseconds wait,
                                          const std::function<void(const StepLine&)>& on_step = {},
                                          const std::function<void(uint64_t, const std::string&)>& on_begin = {});
  /// Each service's newest health counters, summed over its processes (waits up to `wait` for
  /// samples newer than now from every process heard).
  nlohmann::json ServiceCounters(std::chrono::milliseconds wait = std::chrono::milliseconds(2500));
  /// Stops the services; 0 when each exited cleanly.
  int Stop();

  /// What one of the services this stack started has used so far, from /proc (Linux).
  struct Usage {
    std::string service;
    int pid = 0;
    double cpu_s = 0;      ///< user + system CPU time since it started, seconds
    double rss_mb = 0;     ///< resident set now, MiB
    double peak_rss_mb = 0;  ///< its high-water mark (VmHWM), MiB
  };
  /// One entry per running service, in start order.
  std::vector<Usage> ServiceUsage();

  // Lower-level access for the exploration tour.
  dds::Writer<msg::EpisodeAssignmentPubSubType>& assignments() { return *assignments_; }
  /// Health and assignments from processes this CLI did not start, ignored (OwnProcess).
  int64_t strangers_ignored() const { return strangers_ignored_.load(); }
  dds::Writer<msg::ActionPubSubType>& actions() { return *actions_; }
  /// Starts collecting samples of `episode_id` (dropping the previous episode's).
  void BeginEpisode(const std::string& episode_id);
  /// The robot's true path in the current episode so far (world xy, m; a point per 5 cm).
  std::vector<Eigen::Vector2d> Path();
  std::optional<msg::StaticMap> WaitForMap(std::chrono::milliseconds timeout);
  std::optional<msg::ActionResult> WaitForResult(const std::string& action_id, std::chrono::milliseconds timeout);
  std::optional<msg::GroundTruth> WaitForGroundTruth(std::chrono::milliseconds timeout);
  std::optional<msg::MemoryState> WaitForMemory(uint64_t min_frame_seq, std::chrono::milliseconds timeout);

 private:
  Stack() = default;
  bool StartService(const std::string& name, std::vector<std::string> args, std::string* error);
  std::vector<std::string> TrainerArgs() const;

  // The current episode's samples, filled by reader callbacks.
  struct Episode {
    std::string id;
    std::optional<msg::StaticMap> map;
    std::optional<msg::GroundTruth> truth;
    std::optional<msg::MemoryState> memory;
    std::optional<msg::TaskFeedback> outcome;
    std::optional<msg::TaskStatus> status;
    std::optional<msg::EpisodeRecord> stored;
    uint32_t policy_version = 0;
    std::map<std::string, std::string> programs;   // action_id -> program text
    std::set<std::string> action_writers;          // who commanded the robot (at most 16 kept)
    std::map<std::string, msg::ActionResult> results;
    std::map<std::string, bool> target_reached;
    std::vector<std::string> result_order;
    uint64_t updates = 0;
    // The CLI's steady clock: when it began following the episode or last heard an update, and
    // the longest wait for the next (a memory restart shows here).
    std::optional<std::chrono::steady_clock::time_point> last_update;
    double longest_update_wait_s = 0;
    double first_update_unix_s = 0;  // the system clock's, at the first update heard
    uint64_t hash = 1469598103934665603ull;
    std::vector<Eigen::Vector2d> path;  // the robot's true xy (world, m), a point per 5 cm moved
  };
  /// Waits until `pred` (read under mutex_) holds, `timeout` passes or shutdown is requested;
  /// whether it holds.
  template <class P>
  bool WaitUntil(std::chrono::milliseconds timeout, P pred) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return pred() || ShutdownRequested(); }) && pred();
  }
  // Start()'s steps once the services run (each false with `error`):
  bool OpenParticipant(std::string* error);        ///< the CLI's participant; match_wait_
  bool Observe(std::string* error);                ///< the readers an episode is followed by
  bool CreateCommandWriters(std::string* error);   ///< assignments and tasks (unless the trainer hands out), actions (a tour)
  bool WaitForCommandReaders(std::string* error);  ///< every service that must hear a command matched
  bool WaitForObservedWriters(std::string* error); ///< every observed topic matched a writer
  bool FollowTrainer(std::string* error);          ///< trainer_assigns: its hand-outs, followed from the first
  /// How long the CLI waits for the services to match it (longer with DDS-Security).
  std::chrono::seconds match_wait_{20};
  /// match_wait_ for an error message: "20 s".
  std::string MatchWaitText() const { return std::to_string(match_wait_.count()) + " s"; }
  /// The episode a sample of (robot, episode) belongs to: the current one or one handed out
  /// already but not yet followed; nullptr for anything else. mutex_ held.
  Episode* Find(const std::string& robot_id, const std::string& episode_id);
  /// Reports the current episode's steps until its verdict, the timeout or it was superseded.
  void Follow(std::chrono::steady_clock::time_point t0, const std::function<void(const StepLine&)>& on_step,
              EpisodeResult* out);
  /// Waits for the stored record and copies what the current episode said into `out`.
  void Collect(std::chrono::steady_clock::time_point t0, EpisodeResult* out);

  StackOptions options_;
  std::unique_ptr<DomainLease> lease_;
  int domain_ = -1;
  std::string run_id_;
  /// The restartable trainer's state file of this run (`mnemo run` with a database), or "".
  std::string TrainerStatePath() const;
  struct Service {
    std::string name;
    std::vector<std::string> args;     // as started, for a restart
    std::unique_ptr<Subprocess> proc;  // null once given up on
    int restarts = 0;
  };
  std::unique_ptr<Subprocess> Launch(const std::string& name, const std::vector<std::string>& args, std::string* error);
  bool StartDiscoveryServer(std::string* error);
  std::unique_ptr<Subprocess> discovery_server_;
  void Supervise();
  bool StartServices(std::string* error);
  void StopServices();  // stop_rc_: 0 when each exited cleanly
  int stop_rc_ = 0;
  std::mutex services_mutex_;  // services_ and stopping_: the supervisor replaces dead processes
  std::vector<Service> services_;
  bool stopping_ = false;
  std::condition_variable supervisor_cv_;
  std::thread supervisor_;
  std::unique_ptr<dds::Participant> participant_;
  // The pids of the services this CLI started (restarts included): unless attached, it follows
  // only their health and assignments, so another process on the domain (a `mnemo play` of an
  // earlier run, a second stack) cannot hand it an episode or speak for its services.
  mutable std::mutex pids_mutex_;
  std::set<int> own_pids_;
  bool OwnProcess(const std::string& writer) const;
  std::atomic<int64_t> strangers_ignored_{0};
  std::mutex mutex_;
  std::condition_variable cv_;
  Episode ep_;
  // trainer_assigns: episodes handed out to this robot but not yet followed, in order, and what
  // they said so far (the CLI may still be finishing the one before). At most 16.
  std::deque<msg::EpisodeAssignment> queued_;
  std::map<std::string, Episode> early_;
  std::unique_ptr<dds::Reader<msg::EpisodeAssignmentPubSubType>> assignment_reader_;
  std::map<std::string, msg::Health> health_;  // by service name: the newest
  std::map<std::pair<std::string, std::string>, msg::Health> health_by_instance_;  // by (service, instance)
  std::unique_ptr<dds::Writer<msg::EpisodeAssignmentPubSubType>> assignments_;
  std::unique_ptr<dds::Writer<msg::TaskPubSubType>> tasks_;
  std::unique_ptr<dds::Writer<msg::ActionPubSubType>> actions_;
  std::unique_ptr<dds::Reader<msg::StaticMapPubSubType>> maps_;
  std::unique_ptr<dds::Reader<msg::GroundTruthPubSubType>> truth_;
  std::unique_ptr<dds::Reader<msg::MemoryStatePubSubType>> memory_;
  std::unique_ptr<dds::Reader<msg::MemoryUpdatePubSubType>> updates_;
  std::unique_ptr<dds::Reader<msg::ActionPubSubType>> action_reader_;
  std::unique_ptr<dds::Reader<msg::ActionResultPubSubType>> results_;
  std::unique_ptr<dds::Reader<msg::StepFeedbackPubSubType>> step_feedback_;
  std::unique_ptr<dds::Reader<msg::TaskFeedbackPubSubType>> task_feedback_;
  std::unique_ptr<dds::Reader<msg::TaskStatusPubSubType>> status_;
  std::unique_ptr<dds::Reader<msg::HealthPubSubType>> health_reader_;
  std::unique_ptr<dds::Reader<msg::EpisodeRecordPubSubType>> records_;
  std::unique_ptr<dds::Reader<msg::PolicyUpdatePubSubType>> policy_;
  std::optional<msg::PolicyUpdate> latest_policy_;
};


/// What the stack's services counted about frames, waits and policies over its life: the figures
/// that say whether anything was lost, waited out or run on a stale policy (JSON for the benches).
nlohmann::json PipelineFigures(Stack& stack);

}  // namespace mnemo::tools
