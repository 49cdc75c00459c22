#include "assigner.h"

#include <cmath>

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

}  // namespace mnemo::trainer
