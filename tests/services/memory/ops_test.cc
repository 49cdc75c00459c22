#include "ops.h"

#include <gtest/gtest.h>

namespace mnemo::memory {
namespace {

TEST(Ops, RoundTripThePapersTextForm) {
  const std::string text = "Add (12,34):Mug, on counter_top_1\nUpdate 7 (100,200):Fridge, open\nRemove 3";
  std::vector<Op> ops;
  std::string error;
  ASSERT_TRUE(ParseOps(text, &ops, &error)) << error;
  ASSERT_EQ(ops.size(), 3u);
  EXPECT_EQ(ops[0].kind, OpKind::kAdd);
  EXPECT_EQ(ops[0].u, 12);
  EXPECT_EQ(ops[0].v, 34);
  EXPECT_EQ(ops[0].description, "Mug, on counter_top_1");
  EXPECT_EQ(ops[1].kind, OpKind::kUpdate);
  EXPECT_EQ(ops[1].id, 7u);
  EXPECT_EQ(ops[2].kind, OpKind::kRemove);
  EXPECT_EQ(ops[2].id, 3u);
  EXPECT_EQ(FormatOps(ops), text);
  ASSERT_TRUE(ParseOps("No updates\n", &ops, &error));
  EXPECT_TRUE(ops.empty());
  EXPECT_EQ(FormatOps(ops), "No updates");
  // Tolerated: spaces inside the coordinates and around ':', blank lines, CRLF.
  ASSERT_TRUE(ParseOps("\nAdd ( 1, 2 ) : Red mug\r\n\n", &ops, &error)) << error;
  EXPECT_EQ(ops[0].description, "Red mug");
}

TEST(Ops, MalformedTextIsRejectedWithTheLineAndNothingPartial) {
  const char* bad[] = {
      "",                                  // nothing at all
      "Add 12,34:mug",                     // no parentheses
      "Add (12,34) mug",                   // no colon
      "Add (12,-4):mug",                   // negative pixel
      "Add (12,34):",                      // empty description
      "Add (1,2):mug, upside down",        // unknown description part
      "Add (1,2):mug, on",                 // relation without target
      "Add (1,2):mug, held, on table_1",   // held and on something
      "Update x (1,2):mug",                // id not a number
      "Update 3:mug",                      // no coordinates
      "Remove",                            // no id
      "Remove 99999999999",                // id out of range
      "Remove 3\nRemove 3",                // the same entity twice
      "No updates\nRemove 3",              // No updates with others
      "Delete 3",                          // unknown operation
      "add (1,2):mug",                     // case matters
      "Add (1,2):mug\x01",                 // control character
  };
  for (const char* t : bad) {
    std::vector<Op> ops{{OpKind::kRemove, 42}};
    std::string error;
    EXPECT_FALSE(ParseOps(t, &ops, &error)) << "accepted: " << t;
    EXPECT_FALSE(error.empty());
    ASSERT_EQ(ops.size(), 1u) << "partially parsed: " << t;
  }
  std::vector<Op> ops;
  std::string error;
  EXPECT_FALSE(ParseOps("Remove 1\nAdd (1,2):mug\nFoo", &ops, &error));
  EXPECT_EQ(error.substr(0, 7), "line 3:");
}

TEST(Ops, DescriptionsParseIntoStateAndRelation) {
  Description d;
  std::string error;
  ASSERT_TRUE(ParseDescription("Apple, in fridge_1", &d, &error));
  EXPECT_EQ(d.category, "Apple");
  EXPECT_EQ(d.relation, "in");
  EXPECT_EQ(d.target, "fridge_1");
  ASSERT_TRUE(ParseDescription("Fridge, open", &d, &error));
  EXPECT_EQ(d.state, EntityState::kOpen);
  EXPECT_EQ(FormatDescription({"Mug", EntityState::kHeld, "", ""}), "Mug, held");
  EXPECT_FALSE(ParseDescription("Mug, open, closed", &d, &error));
}

}  // namespace
}  // namespace mnemo::memory
