#include "core/entity_state.h"

#include <gtest/gtest.h>

namespace mnemo {
namespace {

// The names are the memory's text format and the wire's: each parses back to its state, and a
// word that is none of them (a typo, another writer's) is refused rather than read as "".
TEST(EntityState, EachNameParsesBackAndAnyOtherWordIsRefused) {
  for (EntityState s : {EntityState::kNone, EntityState::kOpen, EntityState::kClosed, EntityState::kHeld}) {
    EXPECT_EQ(ParseEntityState(EntityStateName(s)), s) << EntityStateName(s);
  }
  EXPECT_EQ(EntityStateName(EntityState::kHeld), "held");
  EXPECT_EQ(ParseEntityState(""), EntityState::kNone);
  EXPECT_FALSE(ParseEntityState("Held"));
  EXPECT_FALSE(ParseEntityState("opened"));
  static_assert(ParseEntityState("closed") == EntityState::kClosed, "usable at compile time");
}

}  // namespace
}  // namespace mnemo
