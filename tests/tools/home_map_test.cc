#include "home_map.h"

#include <gtest/gtest.h>

#include "world/home.h"

namespace mnemo::tools {
namespace {

// Every label of a home map is drawn: each room, piece of furniture and object is named on the
// map, at one of its own spots or farther off with a leader line. Before, a label that fitted
// none of its spots was left out (a kitchen's counter named nowhere on its report map).
TEST(HomeMap, EveryRoomFurnitureAndObjectIsLabelled) {
  int with_leader = 0;
  for (uint64_t seed = 0; seed < 30; ++seed) {
    const world::Home home = world::GenerateHome(seed);
    LabelCounts counts;
    const cv::Mat img = DrawHomeMap(home, {}, &counts);
    ASSERT_FALSE(img.empty());
    const int labels = static_cast<int>(home.rooms.size() + home.furniture.size() + home.objects.size());
    EXPECT_EQ(counts.total(), labels) << "home " << seed;
    EXPECT_EQ(counts.overlapping, 0) << "home " << seed << ": a label had no free spot on the map";
    with_leader += counts.with_leader;
  }
  // The homes are crowded enough that some labels need a leader: the fallback is exercised.
  EXPECT_GT(with_leader, 0);
}

}  // namespace
}  // namespace mnemo::tools
