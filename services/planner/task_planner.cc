#include "task_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mnemo::planner {

using planning::Call;

namespace {
// A second look's stand is this far at least from the first's: the detector's viewpoint cells
// are 0.5 m (world/detector.h), so two of them apart.
constexpr double kOtherSideApartM = 1.0;
}  // namespace

TaskPlanner::TaskPlanner(const planning::ReceptacleMap& map, const planning::LikelihoodProvider& likelihood,
                         const PlannerOptions& options)
    : map_(map), likelihood_(likelihood), options_(options) {}

void TaskPlanner::Reset(const std::vector<Goal>& goals) {
  goals_ = goals;
  searched_.clear();
  fetch_failures_.clear();
  pass_ = 1;
  other_side_.clear();
  second_looked_.clear();
  unreachable_objects_.clear();
  looked_.clear();
  verified_.clear();
  holding_.reset();
  ResetRun();
  at_ = -1;
}

bool TaskPlanner::Satisfies(const KnownObject& o, const Goal& g) const {
  if (o.category != g.subject || o.state == EntityState::kHeld) return false;
  const int r = map_.Find(o.target);
  if (r < 0 || map_.receptacles()[r].type != g.target) return false;
  return g.predicate == "on" ? o.relation == "on" : o.relation == "in";
}

int TaskPlanner::NearestOfType(const std::string& type, const std::vector<double>& from_robot) const {
  int best = -1;
  double d = std::numeric_limits<double>::infinity();
  for (int i = 0; i < map_.size(); ++i) {
    if (map_.receptacles()[i].type == type && from_robot[i] < d) {
      d = from_robot[i];
      best = i;
    }
  }
  return best;
}

Step DoneStep() {
  Step s;
  s.kind = StepKind::kDone;
  s.calls = {{"done", {}}};
  return s;
}

void StepPlanner::ResetRun() {
  steps_ = failures_ = 0;
  done_ = false;
  reason_.clear();
  believes_ = false;
}

Step StepPlanner::Done(const std::string& why, bool believes_goals_hold) {
  done_ = true;
  reason_ = why;
  believes_ = believes_goals_hold;
  return DoneStep();
}

void StepPlanner::CountOutcome(bool success, const std::string& reason) {
  if (success) {
    failures_ = 0;
    return;
  }
  ++failures_;
  reason_ = reason;
  believes_ = false;
}

std::optional<Step> TaskPlanner::Deliver(const KnownObject& held, const MemoryView& m, const std::vector<double>& from_robot) {
  for (const auto& g : goals_) {
    if (g.subject != held.category || (g.predicate != "on" && g.predicate != "within")) continue;
    const int t = NearestOfType(g.target, from_robot);
    if (t < 0) continue;
    const auto& r = map_.receptacles()[t];
    Step s;
    s.kind = StepKind::kDeliver;
    s.object = held.name;
    s.category = held.category;
    s.searched = t;  // a delivery that arrives sees what is on the receptacle: a search of it too
    s.planned_distance_m = from_robot[t];
    s.calls.push_back({"navigate", {r.id}});
    const bool within = g.predicate == "within";
    if (r.container) {
      auto it = m.open.find(r.id);
      if (it == m.open.end() || !it->second) s.calls.push_back({"open", {r.id}});
    }
    s.calls.push_back({"place", {held.name, within ? "within" : "on", r.id}});
    s.target.push_back({within ? "within" : "on", {held.name, r.id}});
    return s;
  }
  return std::nullopt;
}

planning::StepFeatures TaskPlanner::FetchFeatures(const KnownObject& o, const MemoryView& m, double distance_m) const {
  planning::StepFeatures f;
  f.kind = StepKind::kFetch;
  f.category = o.category;
  f.observations = o.observations;
  f.confidence = o.confidence;
  f.distance_m = distance_m;
  f.retry = fetch_failures_.count(o.name) > 0;
  const int r = map_.Find(o.target);
  f.looked = r >= 0 && looked_.count(r);
  f.inside = o.relation == "in";
  for (const auto& x : m.objects)
    if (!o.target.empty() && x.target == o.target && x.name != o.name) ++f.clutter;
  return f;
}

std::optional<Step> TaskPlanner::Search(const std::string& type, const std::vector<double>& from_robot, bool all,
                                        const MemoryView& m) {
  std::vector<planning::Receptacle> unsearched;
  double mass = 0, total_mass = 0;
  for (int i = 0; i < map_.size(); ++i) {
    if (!map_.reachable(i)) continue;
    const auto& r = map_.receptacles()[i];
    double p = likelihood_.P(r.room_type, r.type, type);
    total_mass += p;
    if (searched_.count(i)) continue;
    // A second pass: what the receptacle holds now was missed by the look before, so it holds
    // the type with P x its miss rate (where the perception model has one).
    if (pass_ > 1 && looked_.count(i)) p *= likelihood_.MissRate(r.type).value_or(1.0);
    mass += p;
    unsearched.push_back({i, p, options_.search_cost_m + (r.container ? options_.search_cost_m : 0.0), from_robot[i]});
  }
  if (unsearched.empty() && !all && pass_ < options_.search_passes) {
    ++pass_;
    searched_.clear();
    return Search(type, from_robot, all, m);
  }
  const bool expected_value = all && options_.all_stop == AllStop::kExpectedValue;
  const auto instances = expected_value ? likelihood_.ExpectedInstances(type) : std::nullopt;
  if (instances && total_mass > 0) {
    // The stopping model: a home with X holds `instances` of them on average (learned from the
    // judge's task feedback), spread over the receptacles in proportion to P. A receptacle is
    // worth a visit while the instances it is expected to hold, valued at all_instance_value_m
    // each, pay for the walk there and the search. None is: the rest is not worth its cost, and
    // what is left is a second look at one searched already.
    // (Instances placed independently split into independent Poisson counts per receptacle, so
    // what was found elsewhere does not change what u is expected to hold.)
    const double value_per_p = *instances / total_mass * options_.all_instance_value_m;  // metres
    const bool worth = std::any_of(unsearched.begin(), unsearched.end(), [&](const planning::Receptacle& u) {
      return value_per_p * u.p >= u.from_robot + u.search_cost;
    });
    if (!worth) return SecondLook(type, from_robot, value_per_p, m);
  } else if (expected_value && mass < options_.all_search_mass) {
    return std::nullopt;
  }
  if (unsearched.empty()) return std::nullopt;
  static const std::vector<int> kNone;
  auto truth = truth_.find(type);
  const int next = planning::NextReceptacle(
      options_.strategy, unsearched, [&](int a, int b) { return map_.Between(a, b); },
      truth == truth_.end() ? kNone : truth->second, options_.search);
  if (next < 0) return std::nullopt;
  // A second pass's search of a receptacle stood at before goes to its other side: from where
  // the first look was taken the detector would miss what it missed then.
  std::optional<Eigen::Vector2d> side;
  if (auto it = other_side_.find(next); it != other_side_.end()) side = it->second;
  return SearchStep(next, from_robot[next], side, m);
}

std::optional<Step> TaskPlanner::SecondLook(const std::string& type, const std::vector<double>& from_robot,
                                            double value_per_p, const MemoryView& m) {
  if (options_.all_second_look_share <= 0) return std::nullopt;  // second looks off
  int best = -1;
  double best_cost = std::numeric_limits<double>::infinity(), best_walk = 0;
  for (const auto& [i, side] : other_side_) {
    if (!side || second_looked_.count(i) || !searched_.count(i) || !map_.reachable(i)) continue;
    const auto& r = map_.receptacles()[i];
    // The walk: to its access point, then around to the other side (a straight-line lower bound).
    const double walk = from_robot[i] + (*side - map_.access_point(i)).norm();
    const double cost = walk + options_.search_cost_m + (r.container ? options_.search_cost_m : 0.0);
    // The share of what it holds that the first look missed: the policy's perception model's,
    // learned from earlier looks from the other side, or the configured share before there is one.
    const double share = likelihood_.MissRate(r.type).value_or(options_.all_second_look_share);
    const double missed = share * value_per_p * likelihood_.P(r.room_type, r.type, type);
    if (missed >= cost && cost < best_cost) {
      best_cost = cost;
      best_walk = walk;
      best = i;
    }
  }
  if (best < 0) return std::nullopt;
  second_looked_.insert(best);
  return SearchStep(best, best_walk, other_side_[best], m);
}

Step TaskPlanner::SearchStep(int i, double distance_m, const std::optional<Eigen::Vector2d>& side, const MemoryView& m) const {
  const auto& r = map_.receptacles()[i];
  Step s;
  s.kind = StepKind::kSearch;
  s.searched = i;
  s.planned_distance_m = distance_m;
  Call nav{"navigate", {r.id}};
  if (side) {
    const Eigen::Vector2d on = map_.NearestOnFootprint(i, *side);
    nav.target_position = Eigen::Vector3d(on.x(), on.y(), r.box.max().z());
  }
  s.calls.push_back(nav);
  if (r.container) {
    auto it = m.open.find(r.id);
    if (it == m.open.end() || !it->second) s.calls.push_back({"open", {r.id}});  // not if known open
  }
  s.target.push_back({"at", {r.id}});
  return s;
}

Step TaskPlanner::Next(const MemoryView& m, const Eigen::Vector2d& robot_xy) {
  given_up_ = 0;
  Step s = Choose(m, robot_xy);
  s.given_up = given_up_;
  return s;
}

Step TaskPlanner::Choose(const MemoryView& m, const Eigen::Vector2d& robot_xy) {
  if (done_) return Done(reason_);
  if (++steps_ > options_.max_steps) return Done("step budget spent");
  if (failures_ >= options_.max_consecutive_failures) return Done("too many failed steps");
  if (at_ >= 0 && !other_side_.count(at_)) other_side_[at_] = map_.OtherSide(at_, robot_xy, kOtherSideApartM);
  const std::vector<double> from_robot = at_ >= 0 ? [&] {
    std::vector<double> v(map_.size());
    for (int i = 0; i < map_.size(); ++i) v[i] = map_.Between(at_, i);
    return v;
  }() : map_.FromPoint(robot_xy);

  // 1. Something in the hand that a goal wants somewhere: bring it. The memory's word for what is
  // held first; the gripper's own when the memory shows nothing held.
  bool memory_holds = false;
  for (const auto& o : m.objects) {
    if (o.state != EntityState::kHeld) continue;
    memory_holds = true;
    if (auto s = Deliver(o, m, from_robot)) return *s;
  }
  if (!memory_holds && holding_) {
    if (auto s = Deliver(*holding_, m, from_robot)) return *s;
  }
  // 2. Per goal: a known instance that does not satisfy it yet -> fetch it; none -> search.
  bool all_hold = true;
  for (const auto& g : goals_) {
    std::vector<const KnownObject*> pending;
    int satisfied = 0;
    for (const auto& o : m.objects) {
      if (o.category != g.subject || o.state == EntityState::kHeld) continue;
      if (g.predicate == "found") {
        ++satisfied;
        pending.push_back(&o);
      } else if (Satisfies(o, g)) {
        ++satisfied;
      } else if (!unreachable_objects_.count(o.name)) {
        pending.push_back(&o);
      }
    }
    if (g.predicate == "found") {
      if (satisfied == 0) {
        all_hold = false;
        if (auto s = Search(g.subject, from_robot, false, m)) return *s;
        continue;
      }
      return FindStep(*pending[0]);
    }
    // A single-instance goal that one instance satisfies holds: moving another is extraneous.
    if (!g.all && satisfied > 0) continue;
    const std::optional<FetchChoice> best = ChooseFetch(pending, m, from_robot, robot_xy);
    if (best) {
      all_hold = false;
      if (auto look = VerifyStep(*best, m, from_robot)) return *look;
      return FetchStep(*best, m);
    }
    // Nothing known to move: a single goal is unmet until one is found; an "all" goal is met
    // once the likely places are exhausted.
    if (satisfied == 0 || g.all) {
      if (auto s = Search(g.subject, from_robot, g.all && satisfied > 0, m)) {
        all_hold = false;
        return *s;
      }
      if (satisfied == 0) return Done("no " + g.subject + " found anywhere");
    }
  }
  return Done(all_hold ? "goals hold" : "nothing left to try", all_hold);
}

Step TaskPlanner::FindStep(const KnownObject& o) {
  // Go to it (the environment judges "found" by the robot being next to it).
  Step s;
  s.kind = StepKind::kFetch;
  s.object = o.name;
  Call nav{"navigate", {o.name}, o.centroid};
  s.calls.push_back(nav);
  s.calls.push_back({"done", {}});
  s.target.push_back({"found", {o.name}});
  done_ = true;
  reason_ = "found " + o.name;
  believes_ = true;  // found once it stands there: the step's result says whether it does
  return s;
}

std::optional<TaskPlanner::FetchChoice> TaskPlanner::ChooseFetch(const std::vector<const KnownObject*>& pending,
                                                                 const MemoryView& m, const std::vector<double>& from_robot,
                                                                 const Eigen::Vector2d& robot_xy) {
  // The nearest, by the receptacle it rests on; with the step-success model, the cheapest
  // counting what a failure costs, and none whose retry the model expects to fail (given up, as
  // after fetch_attempts without it).
  std::optional<FetchChoice> best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (const auto* o : pending) {
    const int r = map_.Find(o->target);
    const double d = r >= 0 ? from_robot[r] : (o->centroid.head<2>() - robot_xy).norm();
    double p = 1, cost = d;
    planning::StepFeatures f;
    if (step_model_) {
      f = FetchFeatures(*o, m, d);
      p = step_model_->P(f);
      if (fetch_failures_.count(o->name) && p < options_.step_retry_below) {
        unreachable_objects_.insert(o->name);
        ++given_up_;
        continue;
      }
      cost += (1 - p) * options_.step_failure_cost_m;
    }
    if (cost < best_cost) {
      best_cost = cost;
      best = FetchChoice{o, p, f, d};
    }
  }
  return best;
}

std::optional<Step> TaskPlanner::VerifyStep(const FetchChoice& c, const MemoryView& m, const std::vector<double>& from_robot) {
  const KnownObject& o = *c.object;
  const int r = map_.Find(o.target);
  if (!step_model_ || r < 0 || looked_.count(r) || verified_.count(o.name) || c.p >= options_.step_verify_below) {
    return std::nullopt;
  }
  // Look before acting: from the receptacle's approach point the detector sees the object again,
  // from another side, and the memory votes on what it is before the pick is risked.
  auto seen = c.features;
  seen.looked = true;
  if (step_model_->P(seen) - c.p < options_.step_verify_gain) return std::nullopt;
  verified_.insert(o.name);
  const auto& rec = map_.receptacles()[r];
  Step s;
  s.kind = StepKind::kVerify;
  s.object = o.name;
  s.searched = r;
  s.planned_distance_m = from_robot[r];
  s.calls.push_back({"navigate", {rec.id}});
  if (rec.container && o.relation == "in") {
    auto it = m.open.find(rec.id);
    if (it == m.open.end() || !it->second) s.calls.push_back({"open", {rec.id}});
  }
  s.target.push_back({"at", {rec.id}});
  return s;
}

Step TaskPlanner::FetchStep(const FetchChoice& c, const MemoryView& m) const {
  const KnownObject& o = *c.object;
  const int r = map_.Find(o.target);
  Step s;
  s.kind = StepKind::kFetch;
  s.object = o.name;
  s.category = o.category;
  s.planned_distance_m = c.distance_m;
  // A second try after a failed pick comes from the receptacle's own approach point: the first
  // stood where the object was believed to be, and saw nothing there.
  if (fetch_failures_.count(o.name) && r >= 0) {
    s.calls.push_back({"navigate", {o.target}});
  } else {
    s.calls.push_back({"navigate", {o.name}, o.centroid});
  }
  if (r >= 0 && map_.receptacles()[r].container && o.relation == "in") {
    auto it = m.open.find(o.target);
    if (it == m.open.end() || !it->second) s.calls.push_back({"open", {o.target}});
  }
  s.calls.push_back({"pick", {o.name}, o.centroid});
  s.target.push_back({"holding", {o.name}});
  return s;
}

void TaskPlanner::OnResult(const Step& step, bool success, FailureCause cause, const std::string& reason) {
  if (step.searched >= 0 && (step.kind == StepKind::kSearch || success)) {  // a delivery only when it arrived
    // Searched even when opening failed after arriving: the planner learnt what it could there.
    searched_.insert(step.searched);
    looked_.insert(step.searched);
    at_ = success ? step.searched : -1;
  } else {
    at_ = -1;
  }
  const bool picks = std::any_of(step.calls.begin(), step.calls.end(), [](const Call& c) { return c.name == "pick"; });
  if (success && picks) {
    holding_ = KnownObject{step.object, step.category, Eigen::Vector3d::Zero(), EntityState::kHeld, "", ""};
  } else if (step.kind == StepKind::kDeliver && (success || cause == FailureCause::kHandEmpty)) {
    holding_.reset();
  }
  CountOutcome(success, reason);
  if (!success && step.kind == StepKind::kFetch && !step.object.empty()) {
    if (++fetch_failures_[step.object] >= options_.fetch_attempts) unreachable_objects_.insert(step.object);
  }
}

}  // namespace mnemo::planner
