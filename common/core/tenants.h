#pragma once
// Per-robot tenancy of a multi-tenant service (memory, planner): one tenant per robot, made on the
// robot's first input, for the robots this worker serves (config `robots`), at most `max_robots`.
// When full, a new robot takes the place of the stalest tenant the service calls evictable (one
// that holds nothing worth keeping, e.g. a map no frame followed): a flood of made-up robot ids
// (ghost maps) cannot lock a real robot out, and never costs a live one its tenant.
#include <functional>
#include <map>
#include <string>

#include "core/robot_set.h"
#include "core/service_context.h"

namespace mnemo {

template <class Tenant>
class Tenants {
 public:
  /// `robots` passed RobotSet::Parse with the config's validation; `max_robots` > 0.
  Tenants(const std::string& robots, int max_robots) : max_robots_(max_robots) {
    std::string ignored;
    served_.Parse(robots, &ignored);
  }

  /// The robot's tenant, or nullptr when it has none yet.
  Tenant* Find(const std::string& robot) {
    auto it = tenants_.find(robot);
    return it == tenants_.end() ? nullptr : &it->second;
  }

  /// The robot's tenant, made on first use (then `made` is set); nullptr when another worker serves
  /// the robot (counted as other_robots_skipped: its own services serve it), when `valid` refuses
  /// its id (a rejected input) or when max_robots are served already (counted as robots_refused).
  Tenant* Get(const std::string& robot, ServiceContext& ctx, bool* made = nullptr,
              const std::function<bool(const std::string&, std::string*)>& valid = {}) {
    if (made) *made = false;
    if (Tenant* t = Find(robot)) {
      last_use_[robot] = ++clock_;
      return t;
    }
    if (!served_.Serves(robot)) {
      ctx.counters().Add("other_robots_skipped");
      return nullptr;
    }
    if (std::string why; valid && !valid(robot, &why)) {
      ctx.Reject("inputs_rejected", "input", "robot_id " + why);
      return nullptr;
    }
    if (tenants_.size() >= static_cast<size_t>(max_robots_) && !EvictStalest(robot, ctx)) {
      ctx.Reject("robots_refused", "robot " + robot, "already serving max_robots=" + std::to_string(max_robots_));
      return nullptr;
    }
    if (made) *made = true;
    last_use_[robot] = ++clock_;
    return &tenants_[robot];
  }

  /// Which tenants a new robot may take the place of when max_robots are served (none by default).
  void EvictWhen(std::function<bool(const Tenant&)> evictable) { evictable_ = std::move(evictable); }

  void Erase(const std::string& robot) {
    tenants_.erase(robot);
    last_use_.erase(robot);
  }
  size_t size() const { return tenants_.size(); }
  auto begin() { return tenants_.begin(); }
  auto end() { return tenants_.end(); }

 private:
  // Frees the slot of the evictable tenant whose last input is oldest, for `robot`; counted as
  // tenants_evicted. False when none may go.
  bool EvictStalest(const std::string& robot, ServiceContext& ctx) {
    if (!evictable_) return false;
    const std::string* stalest = nullptr;
    for (const auto& [id, t] : tenants_) {
      if (evictable_(t) && (!stalest || last_use_[id] < last_use_[*stalest])) stalest = &id;
    }
    if (!stalest) return false;
    ctx.counters().Add("tenants_evicted");
    ctx.log().warn("{} takes the place of {} (max_robots={} served; {} held nothing to keep)", robot, *stalest, max_robots_,
                   *stalest);
    Erase(std::string(*stalest));
    return true;
  }

  RobotSet served_;
  int max_robots_;
  std::map<std::string, Tenant> tenants_;
  std::map<std::string, uint64_t> last_use_;  // robot -> clock_ at its last input
  uint64_t clock_ = 0;
  std::function<bool(const Tenant&)> evictable_;
};

}  // namespace mnemo
