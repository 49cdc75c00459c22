// How the CLI drives episodes: its command writers and their readers' matching, a task handed out
// by the CLI (RunTask) or one followed from the trainer (FollowNext), and the steps reported as
// their results come in.
#include "stack.h"

#include <cstdio>

#include "core/shutdown.h"
#include "dds/topics.h"
#include "dds/world_msg.h"
#include "mnemo/records/episode.pb.h"

namespace mnemo::tools {

using namespace std::chrono_literals;

bool Stack::CreateCommandWriters(std::string* error) {
  auto& p = *participant_;
  using namespace dds::topics;
  if (!options_.trainer_assigns) {
    assignments_ = dds::Writer<msg::EpisodeAssignmentPubSubType>::Create(p, kAssignments, error);
    tasks_ = dds::Writer<msg::TaskPubSubType>::Create(p, kTasks, error);
    if (!assignments_ || !tasks_) return false;
  }
  // Only a tour without a planner needs the CLI to act (with security on, only the planner's
  // identity may publish actions, so a tour is then refused here with that reason).
  if (!options_.planner) actions_ = dds::Writer<msg::ActionPubSubType>::Create(p, kActions, error);
  return options_.planner || actions_;
}

bool Stack::WaitForCommandReaders(std::string* error) {
  // Commands go out only once their readers matched: a sample written before that is lost.
  size_t feedback = options_.feedback_db.empty() ? 0 : 1;
  if (options_.attach && feedback == 0 && tasks_) {
    // Attached (`mnemo task` beside `mnemo up`), the CLI runs no collector but one may be on the
    // domain: it must match the task writer too, or a short episode is over, and its task
    // disposed, before the collector's late match (stored "no task"). Health is state: each
    // service's latest arrives as its writer matches. The collector is discovered with the
    // planner and the camera but its health may come after theirs, so it gets a moment more
    // (kCollectorGrace, an event wait: a domain with no collector pays it once per CLI).
    constexpr auto kCollectorGrace = std::chrono::seconds(1);
    const size_t needed = options_.planner ? 2 : 1;
    if (tasks_->WaitForMatched(needed, match_wait_) &&
        WaitUntil(match_wait_, [&] { return health_.count("camera_source") && (!options_.planner || health_.count("planner")); })) {
      feedback = WaitUntil(kCollectorGrace, [&] { return health_.count("feedback") > 0; }) ? 1 : 0;
    }
  }
  const size_t task_readers = (options_.planner ? 2 : 1) + feedback;  // the planner, camera_source (the judge), feedback
  if ((assignments_ && !assignments_->WaitForMatched(1 + feedback, match_wait_)) ||
      (actions_ && !actions_->WaitForMatched(2 + feedback, match_wait_)) ||  // camera_source, memory (and feedback)
      (tasks_ && !tasks_->WaitForMatched(task_readers, match_wait_))) {
    *error = "the services did not match the CLI's writers within " + MatchWaitText();
    return false;
  }
  return true;
}

bool Stack::FollowTrainer(std::string* error) {
  auto& p = *participant_;
  Stack* self = this;
  const std::string robot = options_.robot_id;
  using namespace dds::topics;
  // The episodes start as soon as the trainer hands them out, so everything the CLI reports
  // must reach it from then on: its readers matched (above) and, for the one writer that says
  // so, the writer's side too (a volatile record written before it knew the CLI is not sent).
  if (!WaitUntil(match_wait_, [&] {
        auto it = health_.find("feedback");
        if (it == health_.end()) return false;
        for (const auto& c : it->second.counters()) {
          if (c.name() == "record_readers") return c.value() >= 1 + options_.other_record_readers;
        }
        return false;
      })) {
    *error = "the feedback service's record writer did not match the CLI within " + MatchWaitText();
    return false;
  }
  // The trainer hands out the episodes: the CLI follows its robot's, in the order they come.
  // Created last, once the CLI hears everything an episode says: a trainer that is already
  // running (bench scale's drivers attach to one) hands out as soon as this reader matches.
  assignment_reader_ = dds::Reader<msg::EpisodeAssignmentPubSubType>::CreateWithMeta(p, kAssignments,
      [=](const msg::EpisodeAssignment& a, const dds::SampleMeta& meta) {
        if (!self->OwnProcess(meta.writer)) {  // only its own trainer hands it episodes
          ++self->strangers_ignored_;
          return;
        }
        std::lock_guard<std::mutex> lock(self->mutex_);
        // A re-sent assignment (same id) or one of another robot is not a new episode.
        if (a.robot_id() != robot || a.episode_id().empty() || a.episode_id() == self->ep_.id ||
            self->early_.count(a.episode_id())) {
          return;
        }
        if (self->queued_.size() >= 16) {  // bounded: a CLI that stopped following keeps the newest
          self->early_.erase(self->queued_.front().episode_id());
          self->queued_.pop_front();
        }
        self->early_[a.episode_id()].id = a.episode_id();
        self->queued_.push_back(a);
        self->cv_.notify_all();
      }, error);
  if (!assignment_reader_) return false;
  // Attached (bench scale's drivers), the trainer is the deployment's own.
  if (!options_.attach && !StartService("trainer", TrainerArgs(), error)) return false;
  if (!assignment_reader_->WaitForMatched(1, match_wait_)) {
    *error = "the trainer's assignment writer did not match the CLI within " + MatchWaitText();
    return false;
  }
  return true;
}

EpisodeResult Stack::RunTask(uint64_t seed, const std::string& episode_id, const world::Task& task,
                             const std::function<void(const StepLine&)>& on_step) {
  EpisodeResult out;
  out.episode_id = episode_id;
  out.instruction = task.instruction;
  out.home_seed = seed;
  BeginEpisode(episode_id);
  const msg::Task t = dds::TaskToMsg(task, options_.robot_id, episode_id);
  msg::EpisodeAssignment a;
  a.robot_id(options_.robot_id);
  a.assignment_id(episode_id);
  a.episode_id(episode_id);
  a.home_seed(seed);
  a.task(t);
  const auto t0 = std::chrono::steady_clock::now();
  assignments_->Write(a);
  tasks_->Write(t);
  Follow(t0, on_step, &out);
  tasks_->Dispose(t);  // no longer the robot's current task: a planner started later must not take it up
  Collect(t0, &out);
  return out;
}

std::optional<EpisodeResult> Stack::FollowNext(std::chrono::milliseconds wait,
                                               const std::function<void(const StepLine&)>& on_step,
                                               const std::function<void(uint64_t, const std::string&)>& on_begin) {
  if (!WaitUntil(wait, [&] { return !queued_.empty(); })) return std::nullopt;
  msg::EpisodeAssignment a;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    a = queued_.front();
    queued_.pop_front();
  }
  EpisodeResult out;
  out.episode_id = a.episode_id();
  out.retry_of = a.retry_of();
  out.assigned_policy_version = a.task().min_policy_version();
  out.instruction = a.task().instruction();
  out.home_seed = a.home_seed();
  BeginEpisode(a.episode_id());
  if (on_begin) on_begin(out.home_seed, out.instruction);
  const auto t0 = std::chrono::steady_clock::now();
  Follow(t0, on_step, &out);
  Collect(t0, &out);
  return out;
}

void Stack::Follow(std::chrono::steady_clock::time_point t0, const std::function<void(const StepLine&)>& on_step,
                   EpisodeResult* out) {
  size_t reported = 0;
  std::optional<std::chrono::steady_clock::time_point> next_seen;  // when a next episode was handed out
  const auto deadline = t0 + options_.episode_timeout;
  while (!ShutdownRequested()) {
    std::vector<StepLine> fresh;
    bool done = false, superseded = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_for(lock, 200ms, [&] {
        return ep_.outcome.has_value() || ep_.result_order.size() > reported || (!queued_.empty() && !next_seen);
      });
      for (; reported < ep_.result_order.size(); ++reported) {
        const auto& id = ep_.result_order[reported];
        const auto& r = ep_.results[id];
        StepLine line;
        line.index = static_cast<uint32_t>(reported);
        line.action_id = id;
        line.program = ep_.programs.count(id) ? ep_.programs[id] : "(program of " + id + " not seen)";
        line.success = r.success();
        line.failure_reason = r.failure_reason();
        line.target_reached = ep_.target_reached.count(id) ? ep_.target_reached[id] : r.success();
        fresh.push_back(line);
      }
      done = ep_.outcome.has_value();
      // The trainer handed this robot another episode before this one's verdict: it gave this one
      // up (its worker was lost) and hands it out again under a new id. The verdict and the next
      // assignment come from different writers, so the verdict gets a few seconds to catch up.
      if (!done && !queued_.empty()) {
        if (!next_seen) next_seen = std::chrono::steady_clock::now();
        if (std::chrono::steady_clock::now() - *next_seen > 3s) {
          superseded = true;
          out->superseded_by = queued_.front().episode_id();
        }
      }
    }
    for (const auto& l : fresh) {
      out->steps.push_back(l);
      if (on_step) on_step(l);
    }
    if (done) break;
    if (superseded) {
      out->error = out->episode_id + " was given up by the trainer and handed out again as " + out->superseded_by;
      return;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      char limit[32];
      std::snprintf(limit, sizeof(limit), "%g", std::chrono::duration<double>(options_.episode_timeout).count());
      out->error = out->episode_id + " did not finish in " + limit + " s";
      break;
    }
  }
  // The planner's last status follows its Done step; give it a moment to arrive.
  WaitUntil(1s, [&] { return ep_.status && (ep_.status->state() == msg::TASK_SUCCEEDED || ep_.status->state() == msg::TASK_FAILED); });
}

void PrintStepLine(const StepLine& l) {
  std::fprintf(stderr, "  step %-3u %-64s %s%s\n", l.index, l.program.c_str(), l.success ? "ok" : "FAILED: ",
               l.success ? "" : l.failure_reason.c_str());
}

bool CountsAsRollout(const EpisodeResult& r, std::string* why_not) {
  if (!r.superseded_by.empty()) {
    *why_not = "the trainer gave it up before its verdict and handed it out again as " + r.superseded_by;
    return false;
  }
  records::EpisodeRecord stored;
  if (r.stored && stored.ParseFromArray(r.stored->record().data(), static_cast<int>(r.stored->record().size())) &&
      !stored.complete()) {
    *why_not = "it was stored incomplete (" + stored.incomplete_reason() + ")";
    return false;
  }
  return true;
}

}  // namespace mnemo::tools
