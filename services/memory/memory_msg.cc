#include "memory_msg.h"

#include <set>

#include "dds/convert.h"

namespace mnemo::memory {

GraphScores ScoreMemoryState(const msg::MemoryState& ms, const msg::GroundTruth& gt) {
  std::map<uint32_t, Entity> ents;
  for (const auto& e : ms.entities()) {
    Entity x;
    x.id = e.id();
    x.name = e.name();
    x.category = e.category();
    x.centroid = dds::FromMsg(e.centroid());
    x.is_static = e.is_static();
    if (!e.relations().empty()) {
      x.relation = e.relations()[0].predicate();
      x.target = e.relations()[0].target();
    }
    ents[x.id] = x;
  }
  Memory m;
  m.Restore({}, std::move(ents), 0, ms.version());
  const std::set<std::string> seen(gt.observed_ids().begin(), gt.observed_ids().end());
  std::vector<GroundTruthObject> observable;
  for (const auto& o : gt.objects()) {
    if (!seen.count(o.id()) || o.relation() == msg::REL_HELD) continue;
    observable.push_back({o.id(), o.type(), dds::FromMsg(o.position()), o.relation() == msg::REL_IN ? "in" : "on", o.parent_id()});
  }
  return ScoreGraph(m, observable);
}

}  // namespace mnemo::memory
