// What the CLI observes of an episode: every sample of its robot's current (or next handed-out)
// episode, the op stream's hash, the judge's verdict and the services' counters.
#include "stack.h"

#include <string>

#include "core/memory_progress.h"
#include "core/shutdown.h"
#include "dds/convert.h"
#include "dds/topics.h"

namespace mnemo::tools {

using namespace std::chrono_literals;

namespace {

void Mix(uint64_t* h, const std::string& s) {
  for (unsigned char c : s) {
    *h ^= c;
    *h *= 1099511628211ull;
  }
  *h ^= 0xff;  // field separator
  *h *= 1099511628211ull;
}

}  // namespace

bool Stack::Observe(std::string* error) {
  auto& p = *participant_;
  Stack* self = this;
  const std::string robot = options_.robot_id;
  // Every callback keeps only this robot's samples of the current episode, or of one the trainer
  // already handed out that the CLI will follow next.
  auto find = [self, robot](const auto& m) { return self->Find(m.robot_id(), m.episode_id()); };
  using namespace dds::topics;
  maps_ = dds::Reader<msg::StaticMapPubSubType>::Create(p, kStaticMap, [=](const auto& m) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    if (auto* e = find(m)) e->map = m;
    self->cv_.notify_all();
  }, error);
  truth_ = dds::Reader<msg::GroundTruthPubSubType>::Create(p, kGroundTruth, [=](const auto& m) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    if (auto* e = find(m)) {
      e->truth = m;
      // The route driven since the last sample (through doors), then where the base stands.
      // Bounded: a point per 5 cm moved, at most 20000 (1 km) per episode.
      auto& path = e->path;
      auto add = [&path](const Eigen::Vector2d& xy) {
        if ((path.empty() || (path.back() - xy).norm() >= 0.05) && path.size() < 20000) path.push_back(xy);
      };
      for (const auto& q : m.route()) add({q.x(), q.y()});
      add({m.true_world_T_base().position().x(), m.true_world_T_base().position().y()});
    }
    self->cv_.notify_all();
  }, error);
  memory_ = dds::Reader<msg::MemoryStatePubSubType>::Create(p, kMemoryState, [=](const auto& m) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    if (auto* e = find(m)) e->memory = m;
    self->cv_.notify_all();
  }, error);
  updates_ = dds::Reader<msg::MemoryUpdatePubSubType>::Create(p, kMemoryUpdates, [=](const msg::MemoryUpdate& u) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    auto* e = find(u);
    if (!e) return;
    if (e->updates++ == 0) {
      e->first_update_unix_s = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    }
    const auto now = std::chrono::steady_clock::now();
    if (e->last_update) {
      e->longest_update_wait_s = std::max(e->longest_update_wait_s, std::chrono::duration<double>(now - *e->last_update).count());
    }
    e->last_update = now;
    for (const auto& op : u.ops()) {
      Mix(&e->hash, std::to_string(static_cast<int>(op.kind())) + " " + std::to_string(op.entity_id()) + " " + op.description());
    }
  }, error);
  action_reader_ = dds::Reader<msg::ActionPubSubType>::CreateWithMeta(p, kActions, [=](const msg::Action& a,
                                                                                         const dds::SampleMeta& meta) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    auto* e = find(a);
    if (e && e->programs.size() < 10000) {
      e->programs[a.action_id()] = a.program();
      e->policy_version = std::max(e->policy_version, a.policy_version());
      if (e->action_writers.size() < 16) e->action_writers.insert(meta.writer);
    }
  }, error);
  results_ = dds::Reader<msg::ActionResultPubSubType>::Create(p, kActionResults, [=](const msg::ActionResult& r) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    auto* e = find(r);
    if (!e || e->results.size() >= 10000) return;
    if (!e->results.count(r.action_id())) e->result_order.push_back(r.action_id());
    e->results[r.action_id()] = r;
    self->cv_.notify_all();
  }, error);
  step_feedback_ = dds::Reader<msg::StepFeedbackPubSubType>::Create(p, kStepFeedback, [=](const msg::StepFeedback& f) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    auto* e = find(f);
    if (e && e->target_reached.size() < 10000) e->target_reached[f.action_id()] = f.target_reached();
    self->cv_.notify_all();
  }, error);
  task_feedback_ = dds::Reader<msg::TaskFeedbackPubSubType>::Create(p, kTaskFeedback, [=](const auto& f) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    if (auto* e = find(f)) e->outcome = f;
    self->cv_.notify_all();
  }, error);
  status_ = dds::Reader<msg::TaskStatusPubSubType>::Create(p, kTaskStatus, [=](const auto& st) {
    std::lock_guard<std::mutex> lock(self->mutex_);
    if (auto* e = find(st)) e->status = st;
    self->cv_.notify_all();
  }, error);
  health_reader_ = dds::Reader<msg::HealthPubSubType>::CreateWithMeta(p, kHealth, [=](const msg::Health& h,
                                                                                  const dds::SampleMeta& meta) {
    if (!self->OwnProcess(meta.writer)) {
      ++self->strangers_ignored_;
      return;
    }
    std::lock_guard<std::mutex> lock(self->mutex_);
    self->health_[h.service()] = h;  // the newest of each service
    self->health_by_instance_[{h.service(), h.instance()}] = h;
    self->cv_.notify_all();
  }, error);
  if (!options_.feedback_db.empty()) {
    records_ = dds::Reader<msg::EpisodeRecordPubSubType>::Create(p, kEpisodeRecords, [=](const msg::EpisodeRecord& r) {
      std::lock_guard<std::mutex> lock(self->mutex_);
      if (auto* e = self->Find(r.robot_id(), r.episode_id())) e->stored = r;
      self->cv_.notify_all();
    }, error);
    if (!records_) return false;
  }
  if (options_.learn) {
    policy_ = dds::Reader<msg::PolicyUpdatePubSubType>::Create(p, kPolicy, [=](const msg::PolicyUpdate& u) {
      std::lock_guard<std::mutex> lock(self->mutex_);
      if (u.model() == "likelihood" && (!self->latest_policy_ || u.version() > self->latest_policy_->version())) {
        self->latest_policy_ = u;
      }
      self->cv_.notify_all();
    }, error);
    if (!policy_) return false;
  }
  return maps_ && truth_ && memory_ && updates_ && action_reader_ && results_ && step_feedback_ && task_feedback_ && status_ &&
         health_reader_;
}

bool Stack::WaitForObservedWriters(std::string* error) {
  // ...and the CLI hears everything an episode says from its first sample on.
  std::vector<std::pair<const char*, dds::ReaderBase*>> readers = {
      {"static map", maps_.get()}, {"ground truth", truth_.get()}, {"memory state", memory_.get()},
      {"memory updates", updates_.get()}, {"action results", results_.get()},
      {"step feedback", step_feedback_.get()}, {"task feedback", task_feedback_.get()}};
  if (records_) readers.push_back({"episode records", records_.get()});
  if (options_.planner) {
    readers.push_back({"actions", action_reader_.get()});
    readers.push_back({"task status", status_.get()});
  }
  for (const auto& [what, r] : readers) {
    if (!r->WaitForMatched(1, match_wait_)) {
      *error = std::string("the CLI's ") + what + " reader matched no service within " + MatchWaitText();
      return false;
    }
  }
  return true;
}

std::vector<Eigen::Vector2d> Stack::Path() {
  std::lock_guard<std::mutex> lock(mutex_);
  return ep_.path;
}

void Stack::BeginEpisode(const std::string& episode_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = early_.find(episode_id);
  if (it != early_.end()) {
    ep_ = std::move(it->second);  // what it said before the CLI turned to it
    early_.erase(it);
  } else {
    ep_ = Episode{};
    ep_.id = episode_id;
  }
  // Heard nothing yet: the wait for its first update counts from here.
  if (!ep_.last_update) ep_.last_update = std::chrono::steady_clock::now();
}

Stack::Episode* Stack::Find(const std::string& robot_id, const std::string& episode_id) {
  if (robot_id != options_.robot_id || episode_id.empty()) return nullptr;
  if (episode_id == ep_.id) return &ep_;
  auto it = early_.find(episode_id);
  return it == early_.end() ? nullptr : &it->second;
}

std::optional<msg::StaticMap> Stack::WaitForMap(std::chrono::milliseconds timeout) {
  if (!WaitUntil(timeout, [&] { return ep_.map.has_value(); })) return std::nullopt;
  std::lock_guard<std::mutex> lock(mutex_);
  return ep_.map;
}

std::optional<msg::ActionResult> Stack::WaitForResult(const std::string& action_id, std::chrono::milliseconds timeout) {
  if (!WaitUntil(timeout, [&] { return ep_.results.count(action_id) > 0; })) return std::nullopt;
  std::lock_guard<std::mutex> lock(mutex_);
  return ep_.results[action_id];
}

std::optional<msg::GroundTruth> Stack::WaitForGroundTruth(std::chrono::milliseconds timeout) {
  if (!WaitUntil(timeout, [&] { return ep_.truth.has_value(); })) return std::nullopt;
  std::lock_guard<std::mutex> lock(mutex_);
  return ep_.truth;
}

std::optional<msg::MemoryState> Stack::WaitForMemory(uint64_t min_frame_seq, std::chrono::milliseconds timeout) {
  // The episode's memory state, by the same check the camera's back-pressure and the planner's
  // step gate make.
  if (!WaitUntil(timeout, [&] { return ep_.memory && MemoryHas(ProgressOf(*ep_.memory), ep_.id, min_frame_seq); })) {
    return std::nullopt;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  return ep_.memory;
}

void Stack::Collect(std::chrono::steady_clock::time_point t0, EpisodeResult* out) {
  // The feedback service stores the episode once its last step value is in.
  if (records_ && ep_.outcome.has_value()) WaitUntil(10s, [&] { return ep_.stored.has_value(); });
  // The judge's step values come on their own topic, in either order with the results, so a line
  // may have gone out with the result's success standing in. Counting failed steps from those
  // would depend on arrival order: the episode's lines take the judge's values once they are in.
  // The final memory is the state that consumed the episode's last frame (the last ground truth
  // names it). Taken as it stood, it raced the memory's last acknowledgements: one home gave 53 or
  // 52 entities from one op stream, run to run.
  if (ep_.outcome.has_value()) {
    WaitUntil(2s, [&] {
      return !ep_.truth || (ep_.memory && MemoryHas(ProgressOf(*ep_.memory), ep_.id, ep_.truth->frame_seq()));
    });
    WaitUntil(2s, [&] {
      for (const auto& l : out->steps) {
        if (!ep_.target_reached.count(l.action_id)) return false;
      }
      return true;
    });
  }
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& l : out->steps) {
    auto it = ep_.target_reached.find(l.action_id);
    if (it != ep_.target_reached.end()) l.target_reached = it->second;
  }
  out->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (ep_.outcome) {
    out->finished = true;
    out->outcome = *ep_.outcome;
  } else if (out->error.empty()) {
    out->error = "stopped";
  }
  if (ep_.status) out->planner_belief = ep_.status->message();
  out->memory_updates = ep_.updates;
  out->longest_memory_update_wait_s = ep_.longest_update_wait_s;
  out->first_memory_update_unix_s = ep_.first_update_unix_s;
  out->op_stream_hash = ep_.hash;
  out->final_truth = ep_.truth;
  out->final_memory = ep_.memory;
  out->path = ep_.path;
  out->stored = ep_.stored;
  out->policy_version = ep_.policy_version;
  out->action_writers = ep_.action_writers.size();
}

std::optional<msg::PolicyUpdate> Stack::WaitForPolicy(uint32_t min_version, std::chrono::milliseconds timeout) {
  if (!WaitUntil(timeout, [&] { return latest_policy_ && latest_policy_->version() >= min_version; })) return std::nullopt;
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_policy_;
}

nlohmann::json Stack::ServiceCounters(std::chrono::milliseconds wait) {
  const auto now = dds::NowTime();
  // Health goes out once a second: wait for a sample of each process stamped after `now` (a
  // process that died sends none: the wait ends at `wait` and its last sample counts).
  std::vector<std::string> names;
  {
    std::lock_guard<std::mutex> lock(services_mutex_);
    for (const auto& svc : services_) names.push_back(svc.name);
  }
  auto fresh = [&](const msg::Health& h) {
    return h.stamp().sec() > now.sec() || (h.stamp().sec() == now.sec() && h.stamp().nanosec() >= now.nanosec());
  };
  WaitUntil(wait, [&] {
    for (const auto& name : names) {
      if (!health_.count(name)) return false;
    }
    for (const auto& [key, h] : health_by_instance_) {
      if (!fresh(h)) return false;
    }
    return true;
  });
  std::lock_guard<std::mutex> lock(mutex_);
  // Each service's counters summed over its processes (rollout workers run several).
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [key, h] : health_by_instance_) {
    nlohmann::json& c = out[key.first];
    if (c.is_null()) c = nlohmann::json::object();
    for (const auto& kv : h.counters()) c[kv.name()] = c.value(kv.name(), int64_t{0}) + kv.value();
  }
  return out;
}

/// What the services counted about frames and waits over the whole run: the figures that say
/// whether anything was lost or waited out.
nlohmann::json PipelineFigures(Stack& stack) {
  const auto c = stack.ServiceCounters();
  auto get = [&](const char* service, const char* counter) -> int64_t {
    return c.contains(service) && c[service].contains(counter) ? c[service][counter].get<int64_t>() : 0;
  };
  // Every "rejected/<topic>/<field>" counter of a service for one topic, summed.
  auto rejected = [&](const char* service, const std::string& topic) -> int64_t {
    int64_t n = 0;
    if (!c.contains(service)) return n;
    for (const auto& [name, v] : c[service].items()) {
      if (name.rfind("rejected/" + topic + "/", 0) == 0) n += v.get<int64_t>();
    }
    return n;
  };
  return {{"frames_published", get("camera_source", "frames")},
          {"frames_published_without_reader", get("camera_source", "frames_without_reader")},
          {"frames_consumed_by_memory", get("memory", "frames")},
          {"frames_lost", get("memory", "frames_lost")},
          {"frames_dropped", get("memory", "frames_dropped")},
          {"frames_before_map", get("memory", "frames_before_map")},
          {"frames_lent_to_memory", get("memory", "frames_lent")},
          {"frames_not_lent", get("camera_source", "frames_not_lent")},
          {"frames_rejected", rejected("memory", "mnemo/camera/frames") + rejected("memory", "mnemo/camera/frames_lent")},
          {"memory_ack_timeouts", get("camera_source", "memory_ack_timeouts")},
          {"planner_memory_wait_timeouts", get("planner", "memory_wait_timeouts")},
          {"planner_stale_policy_starts", get("planner", "stale_policy_starts")},
          // memory.follow_policy: the policy whose label model the memory uses, and those it refused.
          {"memory_policy_version", get("memory", "policy_version")},
          {"memory_policies_rejected", get("memory", "policies_rejected")},
          {"inputs_rejected", {{"camera_source", get("camera_source", "inputs_rejected")},
                               {"memory", get("memory", "inputs_rejected")},
                               {"planner", get("planner", "inputs_rejected")}}}};
}

}  // namespace mnemo::tools
