#include "core/policy_versions.h"

#include <gtest/gtest.h>

namespace mnemo {
namespace {

// A trainer's versions only go up; the same one again is ignored, an older one refused as a
// replay; another writer (a restarted trainer) counts from its own start.
TEST(PolicyVersions, ANewerVersionIsNewTheSameIsSeenAnOlderIsAReplay) {
  PolicyVersions v;
  std::string why;
  EXPECT_TRUE(v.IsNew("w1", 3, &why));
  v.Adopted("w1", 3);
  EXPECT_FALSE(v.IsNew("w1", 3, &why));
  EXPECT_TRUE(why.empty()) << why;
  EXPECT_FALSE(v.IsNew("w1", 2, &why));
  EXPECT_NE(why.find("older than v3"), std::string::npos) << why;
  EXPECT_TRUE(v.IsNew("w1", 4, &why));
  EXPECT_TRUE(v.IsNew("w2", 1, &why)) << "a restarted trainer starts its own count";
}

// A flood of writers is bounded and never evicts the one just adopted.
TEST(PolicyVersions, AFloodOfWritersNeverEvictsTheOneJustAdopted) {
  PolicyVersions v;
  std::string why;
  v.Adopted("a_trainer", 5);
  for (int k = 0; k < 200; ++k) v.Adopted("stranger_" + std::to_string(k), 1);
  v.Adopted("a_trainer", 6);  // sorts first: the eviction's first candidate
  EXPECT_FALSE(v.IsNew("a_trainer", 5, &why));
  EXPECT_NE(why.find("older than v6"), std::string::npos) << why;
}

}  // namespace
}  // namespace mnemo
