// Task decomposition on a small hand-made home: search, fetch, deliver, done.
#include "task_planner.h"

#include <gtest/gtest.h>

namespace mnemo::planner {
namespace {

class PlannerTest : public ::testing::Test {
 protected:
  PlannerTest()
      : grid_(Eigen::Vector2d(0, 0), 0.05, 160, 80),
        map_(grid_,
             {{"counter_top_1", "CounterTop", "kitchen", Eigen::AlignedBox3d(Eigen::Vector3d(0.5, 0.5, 0), Eigen::Vector3d(1.5, 1.1, 0.9)), false},
              {"fridge_1", "Fridge", "kitchen", Eigen::AlignedBox3d(Eigen::Vector3d(6.0, 0.5, 0), Eigen::Vector3d(7.0, 1.2, 1.8)), true},
              {"dining_table_1", "DiningTable", "kitchen", Eigen::AlignedBox3d(Eigen::Vector3d(3.5, 2.5, 0), Eigen::Vector3d(4.5, 3.5, 0.8)), false}},
             Eigen::Vector2d(4, 1.8)) {
    for (const auto& r : map_.receptacles()) grid_.FillBox(Eigen::AlignedBox2d(r.box.min().head<2>(), r.box.max().head<2>()), true);
    likelihood_.Observe("kitchen", "Fridge", "Apple", true);
    likelihood_.Observe("kitchen", "Fridge", "Apple", true);
    likelihood_.Observe("kitchen", "CounterTop", "Apple", false);
    likelihood_.Observe("kitchen", "CounterTop", "Apple", false);
  }
  geometry::OccupancyGrid grid_;
  planning::ReceptacleMap map_;
  planning::LearnedLikelihood likelihood_;
};

TEST_F(PlannerTest, SearchesTheLikelyContainerThenFetchesAndDelivers) {
  TaskPlanner tp(map_, likelihood_);
  tp.Reset({{"on", "Apple", "DiningTable", false}});
  MemoryView m;
  m.open["fridge_1"] = false;
  const Step s1 = tp.Next(m, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(s1.kind, "search");
  EXPECT_EQ(planning::FormatCalls(s1.calls), "navigate(\"fridge_1\"); open(\"fridge_1\")");  // the likely one, opened
  tp.OnResult(s1, true, "");
  m.open["fridge_1"] = true;
  m.objects.push_back({"apple_5", "Apple", Eigen::Vector3d(6.5, 0.8, 1.0), "", "in", "fridge_1"});
  const Step s2 = tp.Next(m, Eigen::Vector2d(6.5, 1.6));
  ASSERT_EQ(s2.kind, "fetch");
  EXPECT_EQ(planning::FormatCalls(s2.calls), "navigate(\"apple_5\"); pick(\"apple_5\")");
  ASSERT_TRUE(s2.calls[1].target_position);
  EXPECT_EQ(planning::FormatTarget(s2.target), "holding(apple_5)");
  tp.OnResult(s2, true, "");
  m.objects[0].state = "held";
  const Step s3 = tp.Next(m, Eigen::Vector2d(6.5, 1.6));
  ASSERT_EQ(s3.kind, "deliver");
  EXPECT_EQ(planning::FormatCalls(s3.calls), "navigate(\"dining_table_1\"); place(\"apple_5\", on, \"dining_table_1\")");
  EXPECT_EQ(planning::FormatTarget(s3.target), "on(apple_5, dining_table_1)");
  tp.OnResult(s3, true, "");
  m.objects[0] = {"apple_5", "Apple", Eigen::Vector3d(4, 3, 0.85), "", "on", "dining_table_1"};
  const Step s4 = tp.Next(m, Eigen::Vector2d(4, 2.2));
  EXPECT_EQ(s4.kind, "done");
  EXPECT_EQ(tp.last_reason(), "goals hold");
}

TEST_F(PlannerTest, NeverSearchesAReceptacleTwiceInAPassAndGivesUpAfterThePasses) {
  PlannerOptions one_pass;
  one_pass.search_passes = 1;
  TaskPlanner tp(map_, likelihood_, one_pass);
  tp.Reset({{"on", "Apple", "DiningTable", false}});
  MemoryView m;
  std::set<int> seen;
  for (int k = 0; k < 5; ++k) {
    const Step s = tp.Next(m, Eigen::Vector2d(4, 1.8));
    if (s.kind == "done") {
      EXPECT_NE(tp.last_reason().find("no Apple"), std::string::npos);
      EXPECT_EQ(seen.size(), 3u);
      return;
    }
    ASSERT_EQ(s.kind, "search");
    EXPECT_TRUE(seen.insert(s.searched).second) << "searched twice";
    tp.OnResult(s, true, "");
  }
  FAIL() << "never finished";
}

TEST_F(PlannerTest, ASecondPassLooksAgainWhereTheDetectorMayHaveMissed) {
  TaskPlanner tp(map_, likelihood_);  // two passes by default
  tp.Reset({{"on", "Apple", "DiningTable", false}});
  MemoryView m;
  std::map<int, int> times;
  for (int k = 0; k < 10; ++k) {
    const Step s = tp.Next(m, Eigen::Vector2d(4, 1.8));
    if (s.kind == "done") break;
    ++times[s.searched];
    tp.OnResult(s, true, "");
  }
  ASSERT_EQ(times.size(), 3u);
  for (const auto& [r, n] : times) EXPECT_EQ(n, 2) << "receptacle " << r;
}

TEST_F(PlannerTest, AFailedPickIsNotRetriedForever) {
  TaskPlanner tp(map_, likelihood_);
  tp.Reset({{"on", "Apple", "DiningTable", false}});
  MemoryView m;
  m.objects.push_back({"apple_5", "Apple", Eigen::Vector3d(1, 0.8, 0.95), "", "on", "counter_top_1"});
  const Step s = tp.Next(m, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(s.kind, "fetch");
  EXPECT_EQ(s.calls[0].args[0], "apple_5");  // first: where the memory believes the apple is
  tp.OnResult(s, false, "pick: apple_5 is not in view from here");
  const Step again = tp.Next(m, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(again.kind, "fetch");
  EXPECT_EQ(again.calls[0].args[0], "counter_top_1") << "the second try approaches from the receptacle's side";
  EXPECT_EQ(again.calls.back().name, "pick");
  tp.OnResult(again, false, "pick: apple_5 is not in view from here");
  const Step next = tp.Next(m, Eigen::Vector2d(4, 1.8));
  EXPECT_EQ(next.kind, "search");  // then it looks elsewhere instead
}

// "Put all the apples on the dining table" after one apple came from the fridge: whether the
// counter top is searched too depends on how many apples a home is expected to hold (the stopping
// model, learned from task feedback), not on the counter top's P alone; exhaustive always goes.
TEST_F(PlannerTest, AnAllGoalStopsSearchingWhenTheExpectedRestIsNotWorthTheWalk) {
  planning::LearnedLikelihood base;
  for (int k = 0; k < 10; ++k) base.Observe("kitchen", "Fridge", "Apple", k < 9);
  for (int k = 0; k < 4; ++k) base.Observe("kitchen", "CounterTop", "Apple", k == 0);
  auto next_after_one_delivered = [&](const planning::LikelihoodProvider& l, AllStop stop) {
    PlannerOptions o;
    o.all_stop = stop;
    o.all_instance_value_m = 20;  // an instance worth a short walk: the rule decides within a kitchen
    TaskPlanner tp(map_, l, o);
    tp.Reset({{"on", "Apple", "DiningTable", true}});
    MemoryView m;
    const Step search = tp.Next(m, Eigen::Vector2d(6.5, 1.6));
    EXPECT_EQ(search.kind, "search");
    EXPECT_EQ(search.calls[0].args[0], "fridge_1");
    tp.OnResult(search, true, "");
    m.open["fridge_1"] = true;
    m.objects.push_back({"apple_5", "Apple", Eigen::Vector3d(6.5, 0.8, 1.0), "", "in", "fridge_1"});
    const Step fetch = tp.Next(m, Eigen::Vector2d(6.5, 1.6));
    EXPECT_EQ(fetch.kind, "fetch");
    tp.OnResult(fetch, true, "");
    m.objects[0].state = "held";
    const Step deliver = tp.Next(m, Eigen::Vector2d(6.5, 1.6));
    EXPECT_EQ(deliver.kind, "deliver");
    tp.OnResult(deliver, true, "");
    m.objects[0] = {"apple_5", "Apple", Eigen::Vector3d(4, 3, 0.85), "", "on", "dining_table_1"};
    return tp.Next(m, Eigen::Vector2d(4, 2.2));
  };
  planning::LearnedLikelihood one = base, many = base;
  for (int k = 0; k < 5; ++k) one.ObserveInstances("Apple", 1);   // homes hold one apple
  for (int k = 0; k < 5; ++k) many.ObserveInstances("Apple", 6);  // homes hold six
  EXPECT_EQ(next_after_one_delivered(one, AllStop::kExpectedValue).kind, "done");
  const Step more = next_after_one_delivered(many, AllStop::kExpectedValue);
  ASSERT_EQ(more.kind, "search");
  EXPECT_EQ(more.calls[0].args[0], "counter_top_1");  // the fridge was searched, the table delivered to
  EXPECT_EQ(next_after_one_delivered(one, AllStop::kExhaustive).kind, "search");
  // Without a stopping model (uniform-like likelihoods), the summed-P rule searches on.
  EXPECT_EQ(next_after_one_delivered(base, AllStop::kExpectedValue).kind, "search");
}

}  // namespace
}  // namespace mnemo::planner
