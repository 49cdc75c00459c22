#pragma once
// Per-robot tenancy of a multi-tenant service (memory, planner): one tenant per robot, made on the
// robot's first input, for the robots this worker serves (config `robots`), at most `max_robots`.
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
    if (Tenant* t = Find(robot)) return t;
    if (!served_.Serves(robot)) {
      ctx.counters().Add("other_robots_skipped");
      return nullptr;
    }
    if (std::string why; valid && !valid(robot, &why)) {
      ctx.Reject("inputs_rejected", "input", "robot_id " + why);
      return nullptr;
    }
    if (tenants_.size() >= static_cast<size_t>(max_robots_)) {
      ctx.Reject("robots_refused", "robot " + robot, "already serving max_robots=" + std::to_string(max_robots_));
      return nullptr;
    }
    if (made) *made = true;
    return &tenants_[robot];
  }

  void Erase(const std::string& robot) { tenants_.erase(robot); }
  size_t size() const { return tenants_.size(); }
  auto begin() { return tenants_.begin(); }
  auto end() { return tenants_.end(); }

 private:
  RobotSet served_;
  int max_robots_;
  std::map<std::string, Tenant> tenants_;
};

}  // namespace mnemo
