#include "experience.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace mnemo::trainer {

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

}  // namespace

ExperienceCounts LearnFromRecord(const records::EpisodeRecord& r, planning::LearnedLikelihood* model) {
  ExperienceCounts n;
  std::map<std::string, const records::FurnitureRecord*> furniture;
  for (const auto& f : r.furniture()) furniture[f.id()] = &f;
  // The object types a search can be evidence about: those the task looks for, and every type the
  // memory ever held in this episode. Counting the absences of all of them, not only of the goal
  // types, is what keeps the estimate unbiased: a type seen on a receptacle while the task wanted
  // something else would otherwise enter as found, and never as not found, at every receptacle the
  // robot happened to visit (it did: learned likelihoods then steered searches back to where it
  // had been, and cost more than uniform ones, bench train). Types the home showed no sign of are
  // left out, so the counts estimate P(on this receptacle | the type is in the home), the
  // condition a task's search runs under.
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
  return n;
}

}  // namespace mnemo::trainer
