#include "world/tasks.h"

#include <gtest/gtest.h>

namespace mnemo::world {
namespace {

TEST(Tasks, GeneratedTasksStartUnsolvedAndNameRealThings) {
  Rng rng(5);
  int made = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    World w(GenerateHome(seed));
    for (TaskKind k : {TaskKind::kSearch, TaskKind::kRearrange, TaskKind::kMultiObject}) {
      Task t;
      if (!GenerateTask(w.home(), k, rng, &t)) continue;
      ++made;
      EXPECT_FALSE(t.instruction.empty());
      ASSERT_EQ(t.goals.size(), 1u);
      const auto ev = Evaluate(w, t.goals);
      EXPECT_TRUE(ev.unknown.empty()) << FormatPredicate(t.goals[0]);
      if (k != TaskKind::kSearch) {
        EXPECT_LT(ev.percent_complete, 1.0) << t.instruction;
      }
    }
  }
  EXPECT_GE(made, 50);
}

TEST(Tasks, RearrangementIsJudgedByWhereObjectsEndUp) {
  // Find a home with two objects of one type on surfaces.
  for (uint64_t seed = 0; seed < 100; ++seed) {
    Home h = GenerateHome(seed);
    std::map<std::string, std::vector<int>> by_type;
    for (size_t o = 0; o < h.objects.size(); ++o) {
      if (h.initial[o].relation == Relation::kOn) by_type[h.objects[o].type].push_back(static_cast<int>(o));
    }
    for (const auto& [type, list] : by_type) {
      if (list.size() < 2) continue;
      const int a = list[0];
      const int target = h.initial[list[1]].furniture;
      if (target == h.initial[a].furniture) continue;
      const std::string ttype = h.furniture[target].type;
      World w(h);
      const std::vector<Predicate> all = {{"on", type, ttype, true}};
      const auto before = Evaluate(w, all);
      EXPECT_EQ(before.total, static_cast<int>(list.size()));
      ASSERT_TRUE(w.Execute({Skill::kNavigate, {h.objects[a].id}}).success);
      ASSERT_TRUE(w.Execute({Skill::kPick, {h.objects[a].id}}).success);
      EXPECT_TRUE(Evaluate(w, {{"holding", h.objects[a].id, "", false}}).success);
      ASSERT_TRUE(w.Execute({Skill::kNavigate, {h.furniture[target].id}}).success);
      ASSERT_TRUE(w.Execute({Skill::kPlace, {h.objects[a].id, "on", h.furniture[target].id}}).success);
      const auto after = Evaluate(w, all);
      EXPECT_EQ(after.satisfied, before.satisfied + 1);
      EXPECT_GT(after.percent_complete, before.percent_complete);
      EXPECT_TRUE(Evaluate(w, {{"on", h.objects[a].id, h.furniture[target].id, false}}).success);
      EXPECT_TRUE(Evaluate(w, {{"found", h.objects[a].id, "", false}}).success);  // right beside it
      EXPECT_FALSE(Evaluate(w, {{"on", "Unicorn", ttype, false}}).success);
      EXPECT_EQ(Evaluate(w, {{"on", "Unicorn", ttype, false}}).unknown, "Unicorn");
      return;
    }
  }
  FAIL() << "no suitable home";
}

}  // namespace
}  // namespace mnemo::world
