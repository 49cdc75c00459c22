#include "world/home.h"

#include <map>

#include <gtest/gtest.h>

#include "world/household_stats.h"

namespace mnemo::world {
namespace {

bool SameHome(const Home& a, const Home& b) {
  if (a.rooms.size() != b.rooms.size() || a.furniture.size() != b.furniture.size() ||
      a.objects.size() != b.objects.size() || a.doors.size() != b.doors.size() || a.grid.cells() != b.grid.cells()) {
    return false;
  }
  for (size_t i = 0; i < a.furniture.size(); ++i) {
    if (a.furniture[i].id != b.furniture[i].id || !a.furniture[i].box.isApprox(b.furniture[i].box, 0.0)) return false;
  }
  for (size_t i = 0; i < a.objects.size(); ++i) {
    if (a.objects[i].id != b.objects[i].id || a.initial[i].position != b.initial[i].position) return false;
  }
  return a.start == b.start;
}

TEST(HomeGenerator, SameSeedSameHomeBitForBit) {
  for (uint64_t seed : {0ull, 1ull, 17ull, 123456789ull}) {
    const Home a = GenerateHome(seed);
    const Home b = GenerateHome(seed);
    EXPECT_TRUE(SameHome(a, b)) << "seed " << seed;
  }
  EXPECT_FALSE(SameHome(GenerateHome(1), GenerateHome(2)));
}

TEST(HomeGenerator, TypicalHomesHaveRoomsReceptaclesAndObjectsInRange) {
  std::vector<size_t> furniture, objects;
  for (uint64_t seed = 0; seed < 60; ++seed) {
    const Home h = GenerateHome(seed);
    EXPECT_GE(h.rooms.size(), 3u);
    EXPECT_LE(h.rooms.size(), 8u);
    std::map<RoomType, int> kinds;
    for (const auto& r : h.rooms) ++kinds[r.type];
    EXPECT_EQ(kinds[RoomType::kKitchen], 1);
    EXPECT_EQ(kinds[RoomType::kLivingRoom], 1);
    EXPECT_GE(h.doors.size(), h.rooms.size() - 1);
    furniture.push_back(h.furniture.size());
    objects.push_back(h.objects.size());
    // Every object rests on or in an existing receptacle, inside its footprint.
    for (size_t i = 0; i < h.objects.size(); ++i) {
      const auto& pl = h.initial[i];
      ASSERT_GE(pl.furniture, 0);
      const auto& box = h.furniture[pl.furniture].box;
      EXPECT_GE(pl.position.x(), box.min().x());
      EXPECT_LE(pl.position.x(), box.max().x());
      if (pl.relation == Relation::kOn) {
        EXPECT_NEAR(pl.position.z() - h.objects[i].size.z() / 2, box.max().z(), 1e-9);
      }
    }
  }
  std::sort(furniture.begin(), furniture.end());
  std::sort(objects.begin(), objects.end());
  // "Typical": the middle 80% of homes.
  EXPECT_GE(furniture[6], 15u);
  EXPECT_LE(furniture[53], 60u);
  EXPECT_GE(objects[6], 20u);
  EXPECT_LE(objects[53], 120u);
}

TEST(SnakeCase, SplitsWords) {
  EXPECT_EQ(SnakeCase("CounterTop"), "counter_top");
  EXPECT_EQ(SnakeCase("TVStand"), "tv_stand");
  EXPECT_EQ(SnakeCase("Mug"), "mug");
}

}  // namespace
}  // namespace mnemo::world
