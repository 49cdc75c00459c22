#include "assigner.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mnemo::trainer {

Assigner::Assigner(EpisodePool* pool, AssignerOptions options, uint64_t rng_seed)
    : pool_(pool), options_(std::move(options)), rng_(rng_seed) {}

namespace {

// New rollouts to hand out in all; 0 for no end.
uint32_t Budget(const AssignerOptions& o, size_t pool_size) {
  if (o.max_rollouts > 0) return o.max_rollouts;
  return o.sequential ? static_cast<uint32_t>(pool_size) : 0;
}

}  // namespace

void Assigner::Heard(const std::string& robot, const std::string& instance, bool stopping, double now_s) {
  Worker& w = workers_[robot];
  if (w.instance.empty()) w.instance = instance;
  if (w.instance != instance) {
    if (w.held) GiveBack(w, robot, "came back as another process (" + w.instance + " -> " + instance + ")", &pending_events_);
    w.instance = instance;
  }
  w.heard_s = now_s;
  w.lost = stopping;
  if (stopping && w.held) GiveBack(w, robot, "stopped", &pending_events_);
}

void Assigner::Started(const std::string& robot, const std::string& episode_id, double now_s) {
  auto it = workers_.find(robot);
  if (it == workers_.end() || !it->second.held || it->second.held->episode_id != episode_id) return;
  if (!it->second.held->started_s) it->second.held->started_s = now_s;
}

bool Assigner::Finished(const std::string& episode_id, bool complete, bool success, const std::string& why, double) {
  for (auto& [robot, w] : workers_) {
    if (!w.held || w.held->episode_id != episode_id) continue;
    if (complete) {
      pool_->Record(w.held->index, success);
      ++counts_.finished;
      w.held.reset();
    } else {
      GiveBack(w, robot, "its episode " + episode_id + " was stored incomplete (" + why + ")", &pending_events_);
    }
    return true;
  }
  return false;
}

void Assigner::GiveBack(Worker& w, const std::string& robot, const std::string& why, std::vector<std::string>* events) {
  const Held h = *w.held;
  w.held.reset();
  if (h.retry >= options_.max_retries) {
    ++counts_.dropped;
    events->push_back("robot " + robot + " " + why + ": episode " + h.episode_id + " dropped after " +
                      std::to_string(h.retry + 1) + " attempts");
    return;
  }
  ++counts_.given_back;
  // A retry names the first hand-out it repeats, however many attempts were given up between.
  queue_.push_front({h.index, h.retry + 1, h.retry_of.empty() ? h.episode_id : h.retry_of});
  events->push_back("robot " + robot + " " + why + ": episode " + h.episode_id + " goes back to be handed out again");
}

std::optional<Assigner::Queued> Assigner::NextEpisode() {
  if (!queue_.empty()) {
    const Queued q = queue_.front();
    queue_.pop_front();
    return q;
  }
  const uint32_t budget = Budget(options_, pool_->size());
  if (pool_->size() == 0 || (budget > 0 && counts_.handed_out >= budget)) return std::nullopt;
  size_t index;
  if (options_.sequential) {
    index = next_sequential_++ % pool_->size();
  } else {
    index = pool_->Sample(1, &rng_)[0];
  }
  ++counts_.handed_out;
  return Queued{index, 0};
}

std::string Assigner::EpisodeName(const Queued& q) {
  const auto& spec = pool_->episode(q.index);
  // Sequential runs keep `mnemo run`'s names (one per home); drawn ones are numbered, since a home
  // is drawn more than once. A re-assignment says which attempt it is.
  std::string name = options_.sequential ? "home" + std::to_string(spec.home_seed) + "_task"
                                         : "n" + std::to_string(serial_) + "_" + spec.key();
  ++serial_;
  if (q.retry > 0) name += "_retry" + std::to_string(q.retry);
  return options_.run_id + "/" + name;
}

std::vector<Handout> Assigner::Poll(double now_s, std::vector<std::string>* events) {
  events->insert(events->end(), pending_events_.begin(), pending_events_.end());
  pending_events_.clear();
  // Time the assigner did not run (its process stopped, or starved) counts against no worker: a
  // silence then was the trainer's, not theirs (measured: a trainer stopped 30 s gave back the
  // episode of a worker that had kept running, and the home ran twice). Every clock moves on by
  // the gap, never past now.
  if (options_.stall_s > 0 && last_poll_s_ && now_s - *last_poll_s_ > options_.stall_s) {
    const double gap = now_s - *last_poll_s_;
    for (auto& [robot, w] : workers_) {
      w.heard_s = std::max(w.heard_s, std::min(now_s, w.heard_s + gap));
      if (!w.held) continue;
      w.held->handed_s = std::min(now_s, w.held->handed_s + gap);
      if (w.held->started_s) w.held->started_s = std::min(now_s, *w.held->started_s + gap);
    }
    events->push_back("the assigner did not run for " + std::to_string(static_cast<int>(std::lround(gap))) +
                      " s: workers' clocks move on by as much");
  }
  last_poll_s_ = now_s;
  std::vector<Handout> out;
  for (auto& [robot, w] : workers_) {
    if (!w.lost && now_s - w.heard_s > options_.worker_lost_s) {
      w.lost = true;
      if (w.held) {
        GiveBack(w, robot, "is lost (no health for " + std::to_string(static_cast<int>(std::lround(now_s - w.heard_s))) + " s)",
                 events);
      }
    }
    if (!w.held) continue;
    Held& h = *w.held;
    if (!h.started_s && now_s - h.handed_s > options_.start_timeout_s) {
      h.handed_s = now_s;
      ++counts_.resent;
      events->push_back("robot " + robot + " did not start " + h.episode_id + " in " +
                        std::to_string(static_cast<int>(options_.start_timeout_s)) + " s: sent again");
      out.push_back({robot, h.episode_id, h.index, h.retry, true, h.retry_of});
    } else if (h.started_s && now_s - *h.started_s > options_.episode_timeout_s) {
      GiveBack(w, robot, "took longer than " + std::to_string(static_cast<int>(options_.episode_timeout_s)) + " s", events);
    }
  }
  for (auto& [robot, w] : workers_) {
    if (w.lost || w.held) continue;
    const auto q = NextEpisode();
    if (!q) break;
    Held h;
    h.episode_id = EpisodeName(*q);
    h.index = q->index;
    h.retry = q->retry;
    h.retry_of = q->retry_of;
    h.handed_s = now_s;
    w.held = h;
    out.push_back({robot, h.episode_id, h.index, h.retry, false, h.retry_of});
  }
  return out;
}

bool Assigner::Done() const {
  const uint32_t budget = Budget(options_, pool_->size());
  if (budget == 0 && pool_->size() > 0) return false;
  if (!queue_.empty() || counts_.handed_out < budget) return false;
  for (const auto& [robot, w] : workers_) {
    if (w.held) return false;
  }
  return true;
}

Assigner::Counts Assigner::counts() const {
  Counts c = counts_;
  for (const auto& [robot, w] : workers_) {
    c.workers += !w.lost;
    c.in_flight += w.held.has_value();
  }
  return c;
}

std::string Assigner::HolderOf(const std::string& episode_id) const {
  for (const auto& [robot, w] : workers_) {
    if (w.held && w.held->episode_id == episode_id) return robot;
  }
  return "";
}

std::vector<Assigner::HeldBy> Assigner::HeldEpisodes() const {
  std::vector<HeldBy> out;
  for (const auto& [robot, w] : workers_) {
    if (w.held) out.push_back({robot, w.held->episode_id, w.held->index});
  }
  return out;
}

records::AssignerState Assigner::Save() const {
  records::AssignerState s;
  s.set_serial(serial_);
  s.set_next_sequential(next_sequential_);
  s.set_handed_out(counts_.handed_out);
  s.set_finished(counts_.finished);
  s.set_given_back(counts_.given_back);
  s.set_resent(counts_.resent);
  s.set_dropped(counts_.dropped);
  std::ostringstream rng;
  rng << rng_;
  s.set_rng(rng.str());
  for (const auto& q : queue_) {
    auto* e = s.add_queue();
    e->set_index(q.index);
    e->set_retry(q.retry);
    e->set_retry_of(q.retry_of);
  }
  for (const auto& [robot, w] : workers_) {
    if (!w.held) continue;
    auto* h = s.add_held();
    h->set_robot_id(robot);
    h->set_instance(w.instance);
    h->set_episode_id(w.held->episode_id);
    h->set_index(w.held->index);
    h->set_retry(w.held->retry);
    h->set_retry_of(w.held->retry_of);
    h->set_started(w.held->started_s.has_value());
  }
  return s;
}

bool Assigner::Restore(const records::AssignerState& s, double now_s, std::string* error) {
  const auto fits = [&](uint64_t index) { return index < pool_->size(); };
  for (const auto& q : s.queue()) {
    if (!fits(q.index())) {
      *error = "a queued episode's pool index " + std::to_string(q.index()) + " is outside the pool";
      return false;
    }
  }
  for (const auto& h : s.held()) {
    if (!fits(h.index()) || h.robot_id().empty() || h.episode_id().empty()) {
      *error = "held episode '" + h.episode_id() + "' of robot '" + h.robot_id() + "' does not fit the pool";
      return false;
    }
  }
  std::istringstream rng(s.rng());
  std::mt19937_64 restored;
  if (!(rng >> restored)) {
    *error = "the random stream's state does not parse";
    return false;
  }
  rng_ = restored;
  serial_ = s.serial();
  next_sequential_ = static_cast<size_t>(s.next_sequential());
  counts_ = {};
  counts_.handed_out = s.handed_out();
  counts_.finished = s.finished();
  counts_.given_back = s.given_back();
  counts_.resent = s.resent();
  counts_.dropped = s.dropped();
  queue_.clear();
  for (const auto& q : s.queue()) queue_.push_back({static_cast<size_t>(q.index()), q.retry(), q.retry_of()});
  workers_.clear();
  for (const auto& h : s.held()) {
    Worker& w = workers_[h.robot_id()];
    w.instance = h.instance();
    w.heard_s = now_s;
    Held held;
    held.episode_id = h.episode_id();
    held.index = static_cast<size_t>(h.index());
    held.retry = h.retry();
    held.retry_of = h.retry_of();
    held.handed_s = now_s;
    if (h.started()) held.started_s = now_s;
    w.held = held;
  }
  return true;
}

}  // namespace mnemo::trainer
