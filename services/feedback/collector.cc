#include "collector.h"

#include <algorithm>

namespace mnemo::feedback {

void BuildTree(records::EpisodeRecord* record) {
  auto* steps = record->mutable_steps();
  std::stable_sort(steps->begin(), steps->end(),
                   [](const records::StepRecord& a, const records::StepRecord& b) { return a.node_id() < b.node_id(); });
  const bool success = record->has_outcome() && record->outcome().success();
  int32_t parent = -1;  // the newest step that reached its target: the state the next step starts from
  for (auto& s : *steps) {
    s.set_parent_node_id(parent);
    s.set_task_value(success && s.step_value());
    if (s.step_value()) parent = static_cast<int32_t>(s.node_id());
  }
}

std::string Missing(const records::EpisodeRecord& record) {
  if (!record.has_outcome()) return "no task feedback (the judge's verdict)";
  if (record.task_id().empty()) return "no task";
  for (const auto& s : record.steps()) {
    if (s.program().empty()) return "no action for the result of " + s.action_id();
    if (!s.has_result()) return "no result for " + s.action_id();
    if (!s.has_step_feedback()) return "no step feedback for " + s.action_id();
  }
  return "";
}

namespace {

// Whether the judge (the camera_source that runs the robot's world) has spoken for a journalled
// episode: its map, a step's result or value, or the verdict.
bool Judged(const records::EpisodeRecord& r) {
  if (r.has_outcome() || r.furniture_size() > 0) return true;
  return std::any_of(r.steps().begin(), r.steps().end(),
                     [](const records::StepRecord& s) { return s.has_result() || s.has_step_feedback(); });
}

}  // namespace

Collector::Entry* Collector::EntryFor(double now, const std::string& robot, const std::string& episode,
                                      std::string* why, bool judge) {
  if (episode.empty()) {
    *why = "no episode_id";
    return nullptr;
  }
  auto it = episodes_.find(episode);
  if (it == episodes_.end()) {
    if (episodes_.size() >= options_.max_in_flight) {
      auto stalest = episodes_.end();
      for (auto o = episodes_.begin(); o != episodes_.end(); ++o) {
        if (!o->second.judged && (stalest == episodes_.end() || o->second.last_event < stalest->second.last_event)) {
          stalest = o;
        }
      }
      if (stalest == episodes_.end()) {
        *why = "already collecting max_in_flight=" + std::to_string(options_.max_in_flight) + " judged episodes";
        return nullptr;
      }
      evicted_.push_back(stalest->first);
      episodes_.erase(stalest);
    }
    it = episodes_.emplace(episode, Entry{}).first;
    it->second.record.set_episode_id(episode);
    it->second.record.set_robot_id(robot);
    it->second.record.set_first_event_unix_s(now);
  } else if (it->second.record.robot_id() != robot) {
    *why = "episode " + episode + " belongs to " + it->second.record.robot_id() + ", not " + robot;
    return nullptr;
  }
  if (judge && !it->second.judged) {
    it->second.judged = true;
    // The judge started this episode: a robot runs one at a time, so its others still waiting
    // for their verdicts are over. Only the judge's word moves a robot on, not another writer's
    // task or action for it.
    for (auto& [id, other] : episodes_) {
      if (id != episode && other.record.robot_id() == robot && other.verdict_at < 0 && other.superseded_by.empty()) {
        other.superseded_by = episode;
        other.superseded_at = now;
      }
    }
  }
  it->second.last_event = now;
  it->second.record.set_last_event_unix_s(now);
  return &it->second;
}

records::StepRecord* Collector::StepFor(Entry& e, const std::string& action_id, std::string* why) {
  if (action_id.empty()) {
    *why = "no action_id";
    return nullptr;
  }
  auto it = e.step_by_action.find(action_id);
  if (it != e.step_by_action.end()) return e.record.mutable_steps(it->second);
  if (e.step_by_action.size() >= options_.max_steps) {
    *why = "episode " + e.record.episode_id() + " has max_steps=" + std::to_string(options_.max_steps) + " steps";
    return nullptr;
  }
  auto* s = e.record.add_steps();
  s->set_action_id(action_id);
  e.step_by_action[action_id] = e.record.steps_size() - 1;
  return s;
}

bool Collector::OnTask(double now, const std::string& robot, const std::string& episode, const std::string& task_id,
                       const std::string& instruction, const std::vector<records::GoalRecord>& goals, std::string* why) {
  Entry* e = EntryFor(now, robot, episode, why);
  if (!e) return false;
  e->record.set_task_id(task_id);
  e->record.set_instruction(instruction);
  e->record.clear_goals();
  for (const auto& g : goals) *e->record.add_goals() = g;
  return true;
}

bool Collector::OnAssignment(double now, const std::string& robot, const std::string& episode, uint64_t home_seed,
                             std::string* why) {
  Entry* e = EntryFor(now, robot, episode, why);
  if (!e) return false;
  e->record.set_home_seed(home_seed);
  return true;
}

bool Collector::OnAction(double now, const std::string& robot, const std::string& episode, uint32_t step_index,
                         const records::StepRecord& step, std::string* why) {
  Entry* e = EntryFor(now, robot, episode, why);
  if (!e) return false;
  records::StepRecord* s = StepFor(*e, step.action_id(), why);
  if (!s) return false;
  s->set_node_id(step_index);
  s->set_program(step.program());
  s->mutable_calls()->CopyFrom(step.calls());
  s->mutable_target_state()->CopyFrom(step.target_state());
  s->set_policy_version(step.policy_version());
  s->set_planned_distance_m(step.planned_distance_m());
  e->record.set_policy_version(std::max(e->record.policy_version(), step.policy_version()));
  return true;
}

bool Collector::OnResult(double now, const std::string& robot, const std::string& episode, const std::string& action_id,
                         bool executed, uint32_t calls_executed, const std::string& failure_reason, double travel_m,
                         uint32_t sim_steps, FailureCause cause, const std::string& seen_instead, std::string* why) {
  Entry* e = EntryFor(now, robot, episode, why, /*judge=*/true);
  if (!e) return false;
  records::StepRecord* s = StepFor(*e, action_id, why);
  if (!s) return false;
  s->set_has_result(true);
  s->set_executed(executed);
  s->set_calls_executed(calls_executed);
  s->set_failure_reason(failure_reason);
  s->set_failure_cause(cause == FailureCause::kNone ? "" : FailureCauseName(cause));
  s->set_seen_instead(seen_instead);
  s->set_travel_m(travel_m);
  s->set_sim_steps(sim_steps);
  return true;
}

bool Collector::OnStepFeedback(double now, const std::string& robot, const std::string& episode,
                               const std::string& action_id, bool reached, const std::string& reason, std::string* why) {
  Entry* e = EntryFor(now, robot, episode, why, /*judge=*/true);
  if (!e) return false;
  records::StepRecord* s = StepFor(*e, action_id, why);
  if (!s) return false;
  s->set_has_step_feedback(true);
  s->set_step_value(reached);
  s->set_step_reason(reason);
  return true;
}

bool Collector::OnStaticMap(double now, const std::string& robot, const std::string& episode,
                            const std::vector<records::FurnitureRecord>& furniture, std::string* why) {
  Entry* e = EntryFor(now, robot, episode, why, /*judge=*/true);
  if (!e) return false;
  e->record.clear_furniture();
  for (const auto& f : furniture) *e->record.add_furniture() = f;
  return true;
}

bool Collector::OnMemoryAfter(double now, const std::string& robot, const std::string& episode,
                              const std::string& action_id, const std::vector<records::Sighting>& sightings,
                              std::string* why) {
  Entry* e = EntryFor(now, robot, episode, why);
  if (!e) return false;
  records::StepRecord* s = StepFor(*e, action_id, why);
  if (!s) return false;
  if (s->has_memory_after()) return true;
  s->set_has_memory_after(true);
  for (const auto& x : sightings) *s->add_memory_after() = x;
  return true;
}

bool Collector::OnTaskFeedback(double now, const std::string& robot, const std::string& episode,
                               const records::OutcomeRecord& o, std::string* why) {
  Entry* e = EntryFor(now, robot, episode, why, /*judge=*/true);
  if (!e) return false;
  *e->record.mutable_outcome() = o;
  e->verdict_at = now;
  return true;
}

std::vector<records::EpisodeRecord> Collector::TakeFinished(double now, Dropped* dropped) {
  std::vector<records::EpisodeRecord> out;
  if (dropped) dropped->evicted.insert(dropped->evicted.end(), evicted_.begin(), evicted_.end());
  evicted_.clear();
  for (auto it = episodes_.begin(); it != episodes_.end();) {
    Entry& e = it->second;
    const std::string missing = Missing(e.record);
    const bool complete = missing.empty();
    const bool grace_over = e.verdict_at >= 0 && now - e.verdict_at >= options_.completion_grace_s;
    const bool stale = e.verdict_at < 0 && now - e.last_event >= options_.stale_after_s;
    // The grace lets a verdict that crossed the next episode's first event still arrive.
    const bool superseded = e.verdict_at < 0 && e.superseded_at >= 0 && now - e.superseded_at >= options_.completion_grace_s;
    const bool assignment_may_come = !e.record.has_home_seed() && now - started_at_ < options_.completion_grace_s;
    if ((!complete || assignment_may_come) && !grace_over && !stale && !superseded) {
      ++it;
      continue;
    }
    const auto& r = e.record;
    if (r.task_id().empty() && !r.has_home_seed() && r.steps_size() == 0 && !r.has_outcome()) {
      if (dropped) dropped->never_tasked.push_back(r.episode_id());
      it = episodes_.erase(it);
      continue;
    }
    if (!e.judged) {  // stale or superseded, and no judge ever spoke for it
      if (dropped) dropped->never_judged.push_back(r.episode_id());
      it = episodes_.erase(it);
      continue;
    }
    e.record.set_complete(complete);
    if (!complete) {
      e.record.set_incomplete_reason(
          superseded ? missing + ": " + e.record.robot_id() + " started episode " + e.superseded_by + " before its verdict"
          : stale    ? missing + " after " + std::to_string(static_cast<int>(options_.stale_after_s)) + " s without an event"
                     : missing);
    }
    BuildTree(&e.record);
    out.push_back(std::move(e.record));
    it = episodes_.erase(it);
  }
  return out;
}

const records::EpisodeRecord* Collector::InFlight(const std::string& episode) const {
  auto it = episodes_.find(episode);
  return it == episodes_.end() ? nullptr : &it->second.record;
}

void Collector::Resume(records::EpisodeRecord record, double now) {
  Entry e;
  record.set_restarts(record.restarts() + 1);
  for (int k = 0; k < record.steps_size(); ++k) e.step_by_action[record.steps(k).action_id()] = k;
  // The verdict's grace and the staleness clock restart now: the collector was down, not the robot.
  e.verdict_at = record.has_outcome() ? now : -1;
  e.judged = Judged(record);
  e.last_event = now;
  e.record = std::move(record);
  episodes_[e.record.episode_id()] = std::move(e);
}

}  // namespace mnemo::feedback
