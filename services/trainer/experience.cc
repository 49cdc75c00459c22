#include "experience.h"

#include <map>
#include <set>

namespace mnemo::trainer {

ExperienceCounts LearnFromRecord(const records::EpisodeRecord& r, planning::LearnedLikelihood* model) {
  ExperienceCounts n;
  std::map<std::string, const records::FurnitureRecord*> furniture;
  for (const auto& f : r.furniture()) furniture[f.id()] = &f;
  std::set<std::string> wanted;  // the object types the task looks for
  for (const auto& g : r.goals()) {
    if (g.predicate() == "on" || g.predicate() == "within" || g.predicate() == "found") wanted.insert(g.subject());
  }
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
    for (const auto& w : wanted) {
      if (there.count(w)) continue;
      model->Observe(f.room_type(), f.type(), w, false);
      ++n.not_found;
    }
  }
  return n;
}

}  // namespace mnemo::trainer
