#include "experience.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/failure_cause.h"
#include "core/ids.h"

namespace mnemo::trainer {

using planning::StepKind;

namespace {

// The stopping model's evidence: a complete one-goal "all the X" task whose judge gave a percent
// complete above 0. The robot's last memory says how many X it left where the goal wanted them
// (k); the judge's share k/N then says how many the home held. Zero percent says nothing of N.
void LearnInstances(const records::EpisodeRecord& r, const std::map<std::string, const records::FurnitureRecord*>& furniture,
                    planning::LearnedLikelihood* model, ExperienceCounts* n) {
  if (!r.complete() || !r.has_outcome() || r.goals_size() != 1 || !r.goals(0).all()) return;
  const auto& g = r.goals(0);
  const double percent = r.outcome().percent_complete();
  if (!(percent > 0 && percent <= 1)) return;
  const records::StepRecord* last = nullptr;
  for (const auto& s : r.steps())
    if (s.has_memory_after()) last = &s;
  if (!last) return;
  int placed = 0;
  for (const auto& x : last->memory_after()) {
    if (x.category() != g.subject() || x.relation() != (g.predicate() == "within" ? "in" : "on")) continue;
    const auto it = furniture.find(x.target());
    if (it != furniture.end() && it->second->type() == g.target()) ++placed;
  }
  if (placed == 0) return;  // the memory and the judge disagree: no count to trust
  model->ObserveInstances(g.subject(), std::max<double>(placed, std::round(placed / percent)));
  ++n->instance_tasks;
}

// Which step a record's calls were, and what it acted on.
struct StepTarget {
  StepKind kind = StepKind::kNone;  // kNone for steps the model does not score (done, explore, wait)
  std::string object;      // entity name (fetch, deliver, find)
  std::string receptacle;  // furniture id it went to or acts at
  bool inside = false;
};

StepTarget Classify(const records::StepRecord& s, const std::map<std::string, const records::FurnitureRecord*>& furniture) {
  StepTarget t;
  for (const auto& c : s.calls()) {
    if (c.skill() == "pick" && c.args_size() >= 1) {
      t.kind = StepKind::kFetch;
      t.object = c.args(0);
      return t;
    }
    if (c.skill() == "place" && c.args_size() >= 3) {
      t.kind = StepKind::kDeliver;
      t.object = c.args(0);
      t.receptacle = c.args(2);
      t.inside = c.args(1) == "within";
      return t;
    }
  }
  if (s.calls_size() == 0 || s.calls(0).skill() != "navigate" || s.calls(0).args_size() != 1) return t;
  const std::string& goal = s.calls(0).args(0);
  if (furniture.count(goal)) {
    t.kind = StepKind::kSearch;
    t.receptacle = goal;
  } else {
    t.kind = StepKind::kFind;
    t.object = goal;
  }
  return t;
}

using Furniture = std::map<std::string, const records::FurnitureRecord*>;
using Sightings = google::protobuf::RepeatedPtrField<records::Sighting>;

// What the planner counts as having stood at a receptacle: a search that got there, a delivery
// that was made.
bool StoodAt(const StepTarget& t, const records::StepRecord& s) {
  return (t.kind == StepKind::kSearch && s.calls_executed() >= 1) || (t.kind == StepKind::kDeliver && s.executed());
}

// A step as the planner lived it: what it did, the memory it was chosen on (the newest read
// before it; none at the episode's start) and the receptacles the robot had stood at before it.
struct LivedStep {
  const records::StepRecord& step;
  const StepTarget& target;
  const Sightings& before;
  const std::set<std::string>& stood;
};

// Calls `visit(const LivedStep&)` for each of the record's steps, in order. Both learners read
// the record this way, so "the memory the step was chosen on" and "stood at" mean one thing.
template <class Visit>
void Walk(const records::EpisodeRecord& r, const Furniture& furniture, Visit&& visit) {
  static const Sightings kNothing;
  const Sightings* before = &kNothing;
  std::set<std::string> stood;
  for (const auto& s : r.steps()) {
    const StepTarget t = Classify(s, furniture);
    visit(LivedStep{s, t, *before, stood});
    if (StoodAt(t, s)) stood.insert(t.receptacle);
    if (s.has_memory_after()) before = &s.memory_after();
  }
}

// The miss model's evidence: a search of furniture the robot had stood at before in the episode,
// from its other side (its navigate carried a target position: TaskPlanner's second looks and
// second passes). What the memory held there before the look, less what the robot itself put
// there, is what earlier looks saw; objects the look added, which no earlier memory had shown
// there, are what they missed. Names, not counts: a phantom removed by the look does not cancel
// an object it found.
void LearnLooks(const records::EpisodeRecord& r, const Furniture& furniture, planning::LearnedLikelihood* model,
                ExperienceCounts* n) {
  std::map<std::string, std::set<std::string>> ever;  // furniture id -> entity names the memory ever held there
  std::set<std::string> placed;                       // entities the robot placed
  Walk(r, furniture, [&](const LivedStep& l) {
    const auto& s = l.step;
    const auto& t = l.target;
    if (t.kind == StepKind::kSearch && StoodAt(t, s) && l.stood.count(t.receptacle) && s.calls(0).has_target_position() &&
        s.has_memory_after()) {
      int seen = 0, found = 0;
      for (const auto& x : l.before)
        if (x.target() == t.receptacle && !placed.count(x.name())) ++seen;
      const auto& known = ever[t.receptacle];
      for (const auto& x : s.memory_after())
        if (x.target() == t.receptacle && !known.count(x.name())) ++found;
      model->miss().ObserveLook(furniture.at(t.receptacle)->type(), seen, found);
      ++n->looks;
      n->look_seen += seen;
      n->look_found += found;
    }
    if (t.kind == StepKind::kDeliver && s.executed()) placed.insert(t.object);
    for (const auto& x : s.memory_after())
      if (!x.target().empty()) ever[x.target()].insert(x.name());
  });
}


// The label model's evidence: the robot's own checks of entities its memory held.
//  - A pick of an entity: one that ran says its label was right; one that found nothing of its
//    kind there carries the close look's report (seen_instead): another category, or nothing.
//  - A search that stood at furniture the memory held entities on or in: each one (not placed
//    there by the robot) is gone after it, or still held (the same entity id), under its label or
//    another (the memory's closer views said so).
// The label is the memory's before the step: what the planner acted on.
void LearnLabels(const records::EpisodeRecord& r, const Furniture& furniture, planning::LearnedLikelihood* model,
                 ExperienceCounts* n) {
  std::set<std::string> placed;  // entities the robot placed: their whereabouts are its own doing
  planning::LabelModel& labels = model->labels();
  const auto check = [&](const std::string& label, bool gone, const std::string& truth) {
    labels.ObserveCheck(label, gone);
    ++n->label_checks;
    n->label_gone += gone;
    if (!truth.empty()) {
      labels.ObserveTruth(label, truth);
      ++n->label_truths;
    }
  };
  Walk(r, furniture, [&](const LivedStep& l) {
    const auto& s = l.step;
    const auto label_of = [&](const std::string& name) -> const records::Sighting* {
      for (const auto& x : l.before)
        if (x.name() == name) return &x;
      return nullptr;
    };
    const int ran = static_cast<int>(s.calls_executed());
    for (int c = 0; c < s.calls_size() && c <= ran; ++c) {
      const auto& call = s.calls(c);
      if (call.skill() != "pick" || call.args_size() != 1) continue;
      const records::Sighting* x = label_of(call.args(0));
      if (!x || x->category().empty()) break;
      if (c < ran) {
        check(x->category(), false, x->category());
      } else if (s.has_result() && !s.executed() && s.failure_cause() == FailureCauseName(FailureCause::kNotFound)) {
        check(x->category(), s.seen_instead().empty(), s.seen_instead());
      }
      break;
    }
    const auto& t = l.target;
    if (t.kind == StepKind::kSearch && StoodAt(t, s) && s.has_memory_after()) {
      std::map<uint32_t, const records::Sighting*> after;
      for (const auto& y : s.memory_after()) {
        uint32_t id = 0;
        if (EntityIdOfName(y.name(), &id)) after[id] = &y;
      }
      for (const auto& x : l.before) {
        uint32_t id = 0;
        if (x.target() != t.receptacle || x.category().empty() || placed.count(x.name()) || !EntityIdOfName(x.name(), &id)) continue;
        const auto it = after.find(id);
        if (it == after.end()) {
          check(x.category(), true, "");
        } else {
          // The memory's own opinion after more views, its label kept or changed: counting only
          // the changes would make every label look confused.
          check(x.category(), false, it->second->category());
        }
      }
    }
    if (t.kind == StepKind::kDeliver && s.executed()) placed.insert(t.object);
  });
}

}  // namespace

StepEvidence StepEvidenceFromRecord(const records::EpisodeRecord& r) {
  StepEvidence out;
  Furniture furniture;
  for (const auto& f : r.furniture()) furniture[f.id()] = &f;
  std::set<std::string> failed;                         // objects whose fetch failed
  std::map<uint32_t, planning::StepFeatures> features;  // node -> features, for the pairs
  Walk(r, furniture, [&](const LivedStep& l) {
    const auto& s = l.step;
    const auto& t = l.target;
    if (t.kind != StepKind::kNone && s.has_step_feedback()) {
      planning::StepFeatures f;
      f.kind = t.kind;
      // What the planner saw when it chose the step; records from before it was carried (or a
      // step the planner gave no estimate) fall back to the distance driven.
      f.distance_m = s.planned_distance_m() >= 0 ? s.planned_distance_m() : s.travel_m();
      std::string receptacle = t.receptacle;
      bool known = t.object.empty();
      for (const auto& x : l.before) {
        if (t.object.empty() || x.name() != t.object) continue;
        known = true;
        f.category = x.category();
        f.observations = static_cast<int>(x.observations());
        f.confidence = x.confidence();
        if (t.kind != StepKind::kDeliver) {
          receptacle = x.target();
          f.inside = x.relation() == "in";
        }
      }
      if (t.kind == StepKind::kDeliver) f.inside = t.inside;
      for (const auto& x : l.before)
        if (!receptacle.empty() && x.target() == receptacle && x.name() != t.object) ++f.clutter;
      f.looked = l.stood.count(receptacle) > 0;
      f.retry = !t.object.empty() && failed.count(t.object) > 0;
      // An object the memory did not hold when the step was chosen: its features are unknown.
      if (known) {
        out.examples.push_back({f, s.step_value()});
        features[s.node_id()] = f;
      }
    }
    if (s.has_step_feedback() && !s.step_value() && (t.kind == StepKind::kFetch || t.kind == StepKind::kFind)) failed.insert(t.object);
  });
  // Siblings: a failed step is a leaf; the next step from its parent's state that reached its
  // target is preferred over it.
  for (int i = 0; i < r.steps_size(); ++i) {
    const auto& w = r.steps(i);
    if (!w.has_step_feedback() || w.step_value() || !features.count(w.node_id())) continue;
    for (int j = i + 1; j < r.steps_size(); ++j) {
      const auto& b = r.steps(j);
      if (b.parent_node_id() != w.parent_node_id()) continue;
      if (b.has_step_feedback() && b.step_value() && features.count(b.node_id()))
        out.pairs.push_back({features[b.node_id()], features[w.node_id()]});
      if (b.has_step_feedback() && b.step_value()) break;  // the state moved on
    }
  }
  return out;
}

ExperienceCounts LearnFromRecord(const records::EpisodeRecord& r, planning::LearnedLikelihood* model) {
  ExperienceCounts n;
  std::map<std::string, const records::FurnitureRecord*> furniture;
  for (const auto& f : r.furniture()) furniture[f.id()] = &f;
  // The object types a search can be evidence about: those the task looks for, and every type the
  // memory ever held in this episode. Counting the absences of all of them, not only of the goal
  // types, is what keeps the estimate unbiased: a type seen on a receptacle while the task wanted
  // something else would otherwise enter as found, and never as not found, at every receptacle the
  // robot happened to visit, and the learned likelihoods would steer searches back to where it had
  // been. Types the home showed no sign of are left out, so the counts estimate P(on this
  // receptacle | the type is in the home), the condition a task's search runs under.
  std::set<std::string> known;
  for (const auto& g : r.goals()) {
    if (g.predicate() == "on" || g.predicate() == "within" || g.predicate() == "found") known.insert(g.subject());
  }
  for (const auto& s : r.steps())
    for (const auto& x : s.memory_after())
      if (!x.category().empty()) known.insert(x.category());
  for (const auto& s : r.steps()) {
    // A search: navigate(F) to furniture F that the robot reached, with the memory read after it.
    if (!s.has_memory_after() || s.calls_size() == 0 || s.calls(0).skill() != "navigate" || s.calls(0).args_size() != 1) continue;
    if (!s.has_result() || s.calls_executed() < 1) continue;
    const auto it = furniture.find(s.calls(0).args(0));
    if (it == furniture.end()) continue;  // navigating to an object or a room, not a search
    const auto& f = *it->second;
    std::set<std::string> there;
    for (const auto& x : s.memory_after())
      if (x.target() == f.id()) there.insert(x.category());
    ++n.searches;
    for (const auto& c : there) {
      model->Observe(f.room_type(), f.type(), c, true);
      ++n.found;
    }
    for (const auto& w : known) {
      if (there.count(w)) continue;
      model->Observe(f.room_type(), f.type(), w, false);
      ++n.not_found;
    }
  }
  LearnInstances(r, furniture, model, &n);
  LearnLooks(r, furniture, model, &n);
  LearnLabels(r, furniture, model, &n);
  return n;
}

}  // namespace mnemo::trainer
