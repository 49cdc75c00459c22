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

// Home 303's "all the pots" task: one pot on a bathroom sink, one on the kitchen counter (the
// generator's output; the test finds them rather than trusting the ids).
TEST(Tasks, AFailureIsDiagnosedFromWhereItsObjectsWereAndWhereTheRobotStood) {
  const Home h = GenerateHome(303);
  Task t;
  ASSERT_TRUE(TaskForHome(303, &t));
  ASSERT_EQ(t.goals.size(), 1u);
  ASSERT_TRUE(t.goals[0].all);
  std::vector<std::string> holders;
  for (size_t o = 0; o < h.objects.size(); ++o)
    if (h.objects[o].type == t.goals[0].subject) holders.push_back(h.furniture[h.initial[o].furniture].id);
  ASSERT_EQ(holders.size(), 2u) << t.instruction;
  ASSERT_NE(holders[0], holders[1]);

  EXPECT_EQ(DiagnoseFailure(h, t, holders, 0.5, true), FailureCause::kBudget);
  EXPECT_EQ(DiagnoseFailure(h, t, {}, 0.0, false), FailureCause::kNotSearched);
  // One of two left undone and one holder never stood at: that may be the one.
  EXPECT_EQ(DiagnoseFailure(h, t, {holders[0]}, 0.5, false), FailureCause::kNotSearched);
  // Both left undone, one holder stood at: the robot missed one where it looked.
  EXPECT_EQ(DiagnoseFailure(h, t, {holders[0]}, 0.0, false), FailureCause::kMissedWhereSearched);
  EXPECT_EQ(DiagnoseFailure(h, t, {holders[1], "not_furniture_7"}, 0.5, false), FailureCause::kNotSearched);
  EXPECT_EQ(DiagnoseFailure(h, t, holders, 0.5, false), FailureCause::kMissedWhereSearched);
  EXPECT_STREQ(FailureCauseName(FailureCause::kMissedWhereSearched), "missed_where_searched");

  // A rearrangement needs one instance: missed where searched as soon as the robot stood by any.
  Task one = t;
  one.goals[0].all = false;
  EXPECT_EQ(DiagnoseFailure(h, one, {holders[1]}, 0.0, false), FailureCause::kMissedWhereSearched);
  EXPECT_EQ(DiagnoseFailure(h, one, {"not_furniture_7"}, 0.0, false), FailureCause::kNotSearched);
}

// 400 generated tasks: every target is a receptacle the ProcTHOR statistics put the object on or
// in (no books on the coffee machine, nothing into the garbage), and the English is right.
TEST(Tasks, FourHundredTasksArePlausibleAndInCorrectEnglish) {
  int made = 0;
  for (uint64_t seed = 0; made < 400 && seed < 1000; ++seed) {
    const Home home = GenerateHome(seed);
    Rng rng(seed * 31 + 7);
    for (TaskKind k : {TaskKind::kRearrange, TaskKind::kMultiObject}) {
      Task t;
      if (!GenerateTask(home, k, rng, &t)) continue;
      ++made;
      ASSERT_EQ(t.goals.size(), 1u);
      const auto& g = t.goals[0];
      EXPECT_TRUE(PlausibleTarget(g.subject, g.target)) << t.instruction;
      EXPECT_NE(g.target, "GarbageCan") << t.instruction;
      EXPECT_EQ(t.instruction.find("  "), std::string::npos) << t.instruction;
      for (const char* wrong : {"potatos", "tomatos", "boxs", "knifes", "watchs", "breads", "c ds"}) {
        EXPECT_EQ(t.instruction.find(wrong), std::string::npos) << t.instruction;
      }
      if (k == TaskKind::kMultiObject) {
        EXPECT_NE(t.instruction.find(PluralWords(g.subject)), std::string::npos);
      }
    }
  }
  EXPECT_EQ(made, 400);
}

TEST(Tasks, ImplausibleTargetsAreRefused) {
  EXPECT_FALSE(PlausibleTarget("Book", "CoffeeMachine"));
  EXPECT_FALSE(PlausibleTarget("Book", "TowelHolder"));  // wall-mounted holders hold what they hold
  EXPECT_TRUE(PlausibleTarget("Towel", "TowelHolder"));
  EXPECT_FALSE(PlausibleTarget("ToiletPaper", "GarbageCan"));
  EXPECT_TRUE(PlausibleTarget("Pillow", "Sofa"));
}

TEST(Tasks, PluralsIncludeIrregularOnes) {
  EXPECT_EQ(PluralWords("Potato"), "potatoes");
  EXPECT_EQ(PluralWords("Tomato"), "tomatoes");
  EXPECT_EQ(PluralWords("Box"), "boxes");
  EXPECT_EQ(PluralWords("TissueBox"), "tissue boxes");
  EXPECT_EQ(PluralWords("Knife"), "knives");
  EXPECT_EQ(PluralWords("ButterKnife"), "butter knives");
  EXPECT_EQ(PluralWords("Watch"), "watches");
  EXPECT_EQ(PluralWords("Mug"), "mugs");
  EXPECT_EQ(PluralWords("TeddyBear"), "teddy bears");
  EXPECT_EQ(PluralWords("Bread"), "loaves of bread");
  EXPECT_EQ(PluralWords("CD"), "CDs");
  EXPECT_EQ(PluralWords("Dumbbell"), "dumbbells");
  EXPECT_EQ(TypeWords("CounterTop"), "counter top");
}

// What a user types is parsed back into the goals the judge checks: every generated task's own
// instruction, in every kind, over many homes, gives back exactly its goals.
TEST(Tasks, EveryGeneratedInstructionParsesBackToItsGoals) {
  int parsed = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    const Home home = GenerateHome(seed);
    for (auto kind : {TaskKind::kSearch, TaskKind::kRearrange, TaskKind::kMultiObject}) {
      Rng rng(seed * 7 + static_cast<uint64_t>(kind));
      Task generated;
      if (!GenerateTask(home, kind, rng, &generated)) continue;
      Task back;
      std::string error;
      ASSERT_TRUE(ParseInstruction(home, generated.instruction, &back, &error))
          << home.id << ": " << generated.instruction << ": " << error;
      ASSERT_EQ(back.goals.size(), generated.goals.size());
      EXPECT_EQ(FormatPredicate(back.goals[0]), FormatPredicate(generated.goals[0])) << generated.instruction;
      EXPECT_EQ(back.kind, generated.kind);
      ++parsed;
    }
  }
  EXPECT_GT(parsed, 100);
}

TEST(Tasks, AnInstructionThatNamesNothingHereSaysWhat) {
  const Home home = GenerateHome(0);
  Task t;
  std::string error;
  EXPECT_FALSE(ParseInstruction(home, "Move the unicorn to the counter top.", &t, &error));
  EXPECT_NE(error.find("unicorn"), std::string::npos) << error;
  EXPECT_NE(error.find("it has"), std::string::npos) << error;
  EXPECT_FALSE(ParseInstruction(home, "Dance.", &t, &error));
  EXPECT_NE(error.find("none of"), std::string::npos) << error;
  EXPECT_FALSE(ParseInstruction(home, "Move the toilet paper somewhere.", &t, &error));
  // Case and the final period do not matter.
  ASSERT_TRUE(ParseInstruction(home, "move the TOILET PAPER to the counter top", &t, &error)) << error;
  EXPECT_EQ(FormatPredicate(t.goals[0]), "on(ToiletPaper, CounterTop)");
}

}  // namespace
}  // namespace mnemo::world
