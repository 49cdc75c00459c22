#include "planning/program.h"

#include <gtest/gtest.h>

namespace mnemo::planning {
namespace {

TEST(Program, FormatsAndParsesStepsAndTargets) {
  const std::vector<Call> calls = {{"navigate", {"counter_top_3"}}, {"pick", {"mug_7"}}, {"place", {"mug_7", "on", "dining_table_1"}}};
  const std::string text = FormatCalls(calls);
  EXPECT_EQ(text, "navigate(\"counter_top_3\"); pick(\"mug_7\"); place(\"mug_7\", on, \"dining_table_1\")");
  std::vector<Call> back;
  std::string error;
  ASSERT_TRUE(ParseProgram(text, &back, &error)) << error;
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[2].args[2], "dining_table_1");
  ASSERT_TRUE(ParseProgram("Navigate(counter_top_3);done()", &back, &error)) << error;
  EXPECT_EQ(back[0].name, "navigate");
  std::vector<Call> target;
  ASSERT_TRUE(ParseTarget("holding(mug_7); on(mug_7, dining_table_1)", &target, &error)) << error;
  EXPECT_EQ(FormatTarget(target), "holding(mug_7); on(mug_7, dining_table_1)");
}

TEST(Program, MalformedProgramsAreRejectedWithAReason) {
  const char* bad[] = {"", "fly(\"roof\")", "navigate(\"a\", \"b\")", "pick()", "place(\"m\", under, \"t\")",
                       "navigate(\"a\"", "navigate(\"a) ", "navigate(\"a\") pick(\"b\")", "navigate(,)"};
  for (const char* t : bad) {
    std::vector<Call> calls = {{"wait", {}}};
    std::string error;
    EXPECT_FALSE(ParseProgram(t, &calls, &error)) << t;
    EXPECT_FALSE(error.empty()) << t;
    EXPECT_EQ(calls.size(), 1u) << t;
  }
  std::vector<Call> c;
  std::string error;
  EXPECT_FALSE(ParseTarget("levitating(mug_7)", &c, &error));
}

TEST(Program, NearMissNamesResolveAgainstMemoryAndTheRestIsRejected) {
  const std::vector<std::string> known = {"counter_top_1", "counter_top_2", "mug_7", "fridge_1"};
  std::vector<Call> calls;
  std::string error;
  ASSERT_TRUE(ParseProgram("navigate(\"Counter Top 1\"); pick(mug7); place(mug_7, within, \"fridge-1\")", &calls, &error));
  ASSERT_TRUE(ResolveNames(&calls, known, &error)) << error;
  EXPECT_EQ(calls[0].args[0], "counter_top_1");
  EXPECT_EQ(calls[1].args[0], "mug_7");
  EXPECT_EQ(calls[2].args[1], "within");  // the relation is not an entity
  EXPECT_EQ(calls[2].args[2], "fridge_1");
  ASSERT_TRUE(ParseProgram("navigate(\"counter_top_9\")", &calls, &error));
  EXPECT_FALSE(ResolveNames(&calls, known, &error));  // 1 edit from two names: ambiguous
  EXPECT_NE(error.find("ambiguous"), std::string::npos);
  ASSERT_TRUE(ParseProgram("pick(\"dinosaur\")", &calls, &error));
  EXPECT_FALSE(ResolveNames(&calls, known, &error));
  EXPECT_NE(error.find("names nothing"), std::string::npos);
}

}  // namespace
}  // namespace mnemo::planning
