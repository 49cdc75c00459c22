// Task decomposition on a small hand-made home: search, fetch, deliver, done.
#include "task_planner.h"

#include <gtest/gtest.h>

#include "mnemo/records/step_model.pb.h"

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
  ASSERT_EQ(s1.kind, StepKind::kSearch);
  EXPECT_EQ(planning::FormatCalls(s1.calls), "navigate(\"fridge_1\"); open(\"fridge_1\")");  // the likely one, opened
  tp.OnResult(s1, true, FailureCause::kNone, "");
  m.open["fridge_1"] = true;
  m.objects.push_back({"apple_5", "Apple", Eigen::Vector3d(6.5, 0.8, 1.0), EntityState::kNone, "in", "fridge_1"});
  const Step s2 = tp.Next(m, Eigen::Vector2d(6.5, 1.6));
  ASSERT_EQ(s2.kind, StepKind::kFetch);
  EXPECT_EQ(planning::FormatCalls(s2.calls), "navigate(\"apple_5\"); pick(\"apple_5\")");
  ASSERT_TRUE(s2.calls[1].target_position);
  EXPECT_EQ(planning::FormatTarget(s2.target), "holding(apple_5)");
  tp.OnResult(s2, true, FailureCause::kNone, "");
  m.objects[0].state = EntityState::kHeld;
  const Step s3 = tp.Next(m, Eigen::Vector2d(6.5, 1.6));
  ASSERT_EQ(s3.kind, StepKind::kDeliver);
  EXPECT_EQ(planning::FormatCalls(s3.calls), "navigate(\"dining_table_1\"); place(\"apple_5\", on, \"dining_table_1\")");
  EXPECT_EQ(planning::FormatTarget(s3.target), "on(apple_5, dining_table_1)");
  tp.OnResult(s3, true, FailureCause::kNone, "");
  m.objects[0] = {"apple_5", "Apple", Eigen::Vector3d(4, 3, 0.85), EntityState::kNone, "on", "dining_table_1"};
  const Step s4 = tp.Next(m, Eigen::Vector2d(4, 2.2));
  EXPECT_EQ(s4.kind, StepKind::kDone);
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
    if (s.kind == StepKind::kDone) {
      EXPECT_NE(tp.last_reason().find("no Apple"), std::string::npos);
      EXPECT_EQ(seen.size(), 3u);
      return;
    }
    ASSERT_EQ(s.kind, StepKind::kSearch);
    EXPECT_TRUE(seen.insert(s.searched).second) << "searched twice";
    tp.OnResult(s, true, FailureCause::kNone, "");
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
    if (s.kind == StepKind::kDone) break;
    ++times[s.searched];
    tp.OnResult(s, true, FailureCause::kNone, "");
  }
  ASSERT_EQ(times.size(), 3u);
  for (const auto& [r, n] : times) EXPECT_EQ(n, 2) << "receptacle " << r;
}

TEST_F(PlannerTest, AFailedPickIsNotRetriedForever) {
  TaskPlanner tp(map_, likelihood_);
  tp.Reset({{"on", "Apple", "DiningTable", false}});
  MemoryView m;
  m.objects.push_back({"apple_5", "Apple", Eigen::Vector3d(1, 0.8, 0.95), EntityState::kNone, "on", "counter_top_1"});
  const Step s = tp.Next(m, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(s.kind, StepKind::kFetch);
  EXPECT_EQ(s.calls[0].args[0], "apple_5");  // first: where the memory believes the apple is
  tp.OnResult(s, false, FailureCause::kNotInView, "pick: apple_5 is not in view from here");
  const Step again = tp.Next(m, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(again.kind, StepKind::kFetch);
  EXPECT_EQ(again.calls[0].args[0], "counter_top_1") << "the second try approaches from the receptacle's side";
  EXPECT_EQ(again.calls.back().name, "pick");
  tp.OnResult(again, false, FailureCause::kNotInView, "pick: apple_5 is not in view from here");
  const Step next = tp.Next(m, Eigen::Vector2d(4, 1.8));
  EXPECT_EQ(next.kind, StepKind::kSearch);  // then it looks elsewhere instead
}

// The memory can lose what the robot carries (a confused label re-voted, an entity merged with one
// seen elsewhere): the gripper still holds it, so the planner brings it instead of trying to pick
// another with a full hand (bench: "pick: the hand already holds book_2", three times in a row).
TEST_F(PlannerTest, AnObjectPickedIsBroughtEvenWhenTheMemoryLosesIt) {
  TaskPlanner tp(map_, likelihood_);
  tp.Reset({{"on", "Apple", "DiningTable", false}});
  MemoryView m;
  m.objects.push_back({"apple_5", "Apple", Eigen::Vector3d(1, 0.8, 0.95), EntityState::kNone, "on", "counter_top_1"});
  const Step fetch = tp.Next(m, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(fetch.kind, StepKind::kFetch);
  tp.OnResult(fetch, true, FailureCause::kNone, "");
  // The memory now shows another apple on the counter top and nothing held.
  m.objects[0] = {"apple_9", "Apple", Eigen::Vector3d(1.1, 0.8, 0.95), EntityState::kNone, "on", "counter_top_1"};
  const Step deliver = tp.Next(m, Eigen::Vector2d(1, 1.4));
  ASSERT_EQ(deliver.kind, StepKind::kDeliver);
  EXPECT_EQ(planning::FormatCalls(deliver.calls), "navigate(\"dining_table_1\"); place(\"apple_5\", on, \"dining_table_1\")");
  tp.OnResult(deliver, true, FailureCause::kNone, "");
  m.objects.push_back({"apple_5", "Apple", Eigen::Vector3d(4, 3, 0.85), EntityState::kNone, "on", "dining_table_1"});
  EXPECT_EQ(tp.Next(m, Eigen::Vector2d(4, 2.2)).kind, StepKind::kDone);

  // A place the world answers with an empty hand ends what the gripper was believed to hold.
  TaskPlanner lost(map_, likelihood_);
  lost.Reset({{"on", "Apple", "DiningTable", false}});
  MemoryView m2;
  m2.objects.push_back({"apple_5", "Apple", Eigen::Vector3d(1, 0.8, 0.95), EntityState::kNone, "on", "counter_top_1"});
  lost.OnResult(lost.Next(m2, Eigen::Vector2d(4, 1.8)), true, FailureCause::kNone, "");
  m2.objects.clear();
  const Step d = lost.Next(m2, Eigen::Vector2d(1, 1.4));
  ASSERT_EQ(d.kind, StepKind::kDeliver);
  lost.OnResult(d, false, FailureCause::kHandEmpty, "place: the hand is empty");
  EXPECT_EQ(lost.Next(m2, Eigen::Vector2d(4, 2.2)).kind, StepKind::kSearch);
}

planning::StepSuccessModel ModelWith(const std::map<std::string, double>& weights) {
  records::StepSuccessModel proto;
  proto.set_format_version(1);
  for (const auto& [name, w] : weights) {
    auto* fw = proto.add_weights();
    fw->set_feature(name);
    fw->set_weight(w);
  }
  planning::StepSuccessModel m;
  std::string error;
  EXPECT_TRUE(m.FromProto(proto, &error)) << error;
  return m;
}

// A model that has seen retries of failed picks fail: the planner gives the object up after one
// failure and searches on, where the fixed rule (the test above) tries again.
TEST_F(PlannerTest, TheStepModelGivesUpARetryItExpectsToFail) {
  const auto model = ModelWith({{"bias", 3.0}, {"retry", -6.0}});
  TaskPlanner tp(map_, likelihood_);
  tp.SetStepModel(&model);
  tp.Reset({{"on", "Apple", "DiningTable", false}});
  MemoryView m;
  m.objects.push_back({"apple_5", "Apple", Eigen::Vector3d(1, 0.8, 0.95), EntityState::kNone, "on", "counter_top_1"});
  const Step s = tp.Next(m, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(s.kind, StepKind::kFetch);  // a first try is never given up
  tp.OnResult(s, false, FailureCause::kNotFound, "pick: no apple_5 within 50 cm of where it was expected");
  const Step next = tp.Next(m, Eigen::Vector2d(4, 1.8));
  EXPECT_EQ(next.kind, StepKind::kSearch);
  EXPECT_EQ(next.given_up, 1);

  const auto hopeful = ModelWith({{"bias", 3.0}, {"retry", -1.0}});  // retries mostly work: try again
  TaskPlanner again(map_, likelihood_);
  again.SetStepModel(&hopeful);
  again.Reset({{"on", "Apple", "DiningTable", false}});
  again.OnResult(again.Next(m, Eigen::Vector2d(4, 1.8)), false, FailureCause::kNotInView, "pick: apple_5 is not in view from here");
  EXPECT_EQ(again.Next(m, Eigen::Vector2d(4, 1.8)).kind, StepKind::kFetch);
}

// Two apples to choose from: nearest first without a model; with one, the apple it expects to
// pick (seen in many views) beats a nearer one seen once, when the failure risk outweighs the walk.
TEST_F(PlannerTest, TheStepModelChoosesTheInstanceLikelierToBePicked) {
  MemoryView m;
  m.objects.push_back({"apple_near", "Apple", Eigen::Vector3d(4, 3, 0.85), EntityState::kNone, "on", "dining_table_1", 1});
  m.objects.push_back({"apple_far", "Apple", Eigen::Vector3d(1, 0.8, 0.95), EntityState::kNone, "on", "counter_top_1", 20});
  TaskPlanner plain(map_, likelihood_);
  plain.Reset({{"within", "Apple", "Fridge", false}});
  EXPECT_EQ(plain.Next(m, Eigen::Vector2d(4, 1.8)).object, "apple_near");
  const auto model = ModelWith({{"bias", -1.0}, {"log_observations", 2.0}});  // P 0.6 against 0.99
  TaskPlanner tp(map_, likelihood_);
  tp.SetStepModel(&model);
  tp.Reset({{"within", "Apple", "Fridge", false}});
  const Step s = tp.Next(m, Eigen::Vector2d(4, 1.8));
  EXPECT_EQ(s.kind, StepKind::kFetch);
  EXPECT_EQ(s.object, "apple_far");
  // The step carries the distance the model was given, the map's path estimate to the object's
  // receptacle (Action.planned_distance_m): what the trainer learns the feature from.
  const auto from_robot = map_.FromPoint(Eigen::Vector2d(4, 1.8));
  EXPECT_DOUBLE_EQ(s.planned_distance_m, from_robot[map_.Find("counter_top_1")]);
  // A search carries it too.
  TaskPlanner searching(map_, likelihood_);
  searching.Reset({{"within", "Apple", "Fridge", false}});
  const Step look = searching.Next(MemoryView{}, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(look.kind, StepKind::kSearch);
  ASSERT_GE(look.searched, 0);
  EXPECT_DOUBLE_EQ(look.planned_distance_m, from_robot[look.searched]);
  EXPECT_GT(look.planned_distance_m, 0);
}

// An uncertain fetch of an object never seen from its receptacle, where the model says a look
// from there helps: the planner goes to the receptacle first (a step that also searches it), then
// fetches. A model that says looking does not help fetches at once.
TEST_F(PlannerTest, TheStepModelLooksBeforeAnUncertainPick) {
  MemoryView m;
  m.objects.push_back({"apple_5", "Apple", Eigen::Vector3d(1, 0.8, 0.95), EntityState::kNone, "on", "counter_top_1", 1});
  const auto model = ModelWith({{"bias", 0.0}, {"looked", 2.0}});
  TaskPlanner tp(map_, likelihood_);
  tp.SetStepModel(&model);
  tp.Reset({{"on", "Apple", "DiningTable", false}});
  const Step look = tp.Next(m, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(look.kind, StepKind::kVerify);
  EXPECT_EQ(planning::FormatCalls(look.calls), "navigate(\"counter_top_1\")");
  EXPECT_EQ(planning::FormatTarget(look.target), "at(counter_top_1)");
  tp.OnResult(look, true, FailureCause::kNone, "");
  const Step fetch = tp.Next(m, Eigen::Vector2d(1, 1.4));
  ASSERT_EQ(fetch.kind, StepKind::kFetch);
  EXPECT_EQ(fetch.object, "apple_5");

  const auto no_help = ModelWith({{"bias", 0.0}, {"looked", -1.0}});
  TaskPlanner direct(map_, likelihood_);
  direct.SetStepModel(&no_help);
  direct.Reset({{"on", "Apple", "DiningTable", false}});
  EXPECT_EQ(direct.Next(m, Eigen::Vector2d(4, 1.8)).kind, StepKind::kFetch);
}

// "Put all the apples on the dining table" from (6.5, 1.6) by the fridge: the fridge is searched,
// its apple fetched and delivered; returns the search. The memory `m` follows each step.
Step DeliverAnAppleFromTheFridge(TaskPlanner& tp, MemoryView* m) {
  const Step search = tp.Next(*m, Eigen::Vector2d(6.5, 1.6));
  EXPECT_EQ(search.kind, StepKind::kSearch);
  EXPECT_EQ(search.calls[0].args[0], "fridge_1");
  tp.OnResult(search, true, FailureCause::kNone, "");
  m->open["fridge_1"] = true;
  m->objects.push_back({"apple_5", "Apple", Eigen::Vector3d(6.5, 0.8, 1.0), EntityState::kNone, "in", "fridge_1"});
  const Step fetch = tp.Next(*m, Eigen::Vector2d(6.5, 1.6));
  EXPECT_EQ(fetch.kind, StepKind::kFetch);
  tp.OnResult(fetch, true, FailureCause::kNone, "");
  m->objects[0].state = EntityState::kHeld;
  const Step deliver = tp.Next(*m, Eigen::Vector2d(6.5, 1.6));
  EXPECT_EQ(deliver.kind, StepKind::kDeliver);
  tp.OnResult(deliver, true, FailureCause::kNone, "");
  m->objects[0] = {"apple_5", "Apple", Eigen::Vector3d(4, 3, 0.85), EntityState::kNone, "on", "dining_table_1"};
  return search;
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
    DeliverAnAppleFromTheFridge(tp, &m);
    return tp.Next(m, Eigen::Vector2d(4, 2.2));
  };
  planning::LearnedLikelihood one = base, many = base;
  for (int k = 0; k < 5; ++k) one.ObserveInstances("Apple", 1);   // homes hold one apple
  for (int k = 0; k < 5; ++k) many.ObserveInstances("Apple", 6);  // homes hold six
  EXPECT_EQ(next_after_one_delivered(one, AllStop::kExpectedValue).kind, StepKind::kDone);
  const Step more = next_after_one_delivered(many, AllStop::kExpectedValue);
  ASSERT_EQ(more.kind, StepKind::kSearch);
  EXPECT_EQ(more.calls[0].args[0], "counter_top_1");  // the fridge was searched, the table delivered to
  EXPECT_EQ(next_after_one_delivered(one, AllStop::kExhaustive).kind, StepKind::kSearch);
  // Without a stopping model (uniform-like likelihoods), the summed-P rule searches on.
  EXPECT_EQ(next_after_one_delivered(base, AllStop::kExpectedValue).kind, StepKind::kSearch);
}

// A second look from the other side: the map offers a stand across the receptacle from where the
// robot stood, never one behind a wall, and none near the first stand.
TEST(ReceptacleMapTest, OtherSideIsAcrossTheReceptacleAndNotBehindAWall) {
  const Eigen::AlignedBox3d table(Eigen::Vector3d(2.5, 1.5, 0), Eigen::Vector3d(3.5, 2.5, 0.8));
  auto map_with = [&](bool wall) {
    geometry::OccupancyGrid g(Eigen::Vector2d(0, 0), 0.05, 120, 80);  // 6 x 4 m
    g.FillBox(Eigen::AlignedBox2d(table.min().head<2>(), table.max().head<2>()), true);
    // A wall just north of the table, open at the east end: the north is reachable, around it.
    if (wall) g.FillBox(Eigen::AlignedBox2d(Eigen::Vector2d(0, 2.6), Eigen::Vector2d(5.0, 2.7)), true);
    return planning::ReceptacleMap(g, {{"table_1", "DiningTable", "kitchen", table, false}}, Eigen::Vector2d(1, 1));
  };
  const Eigen::Vector2d stood(3.0, 1.0);  // south of it
  const auto open = map_with(false);
  const auto side = open.OtherSide(0, stood, 1.0);
  ASSERT_TRUE(side);
  EXPECT_GT(side->y(), 2.5) << "not across the table: " << side->transpose();
  EXPECT_LE((*side - open.NearestOnFootprint(0, *side)).norm(), 0.7 + 1e-9);
  EXPECT_GE((*side - stood).norm(), 1.0);
  const auto walled = map_with(true);
  const auto beside = walled.OtherSide(0, stood, 1.0);
  ASSERT_TRUE(beside);
  EXPECT_LT(beside->y(), 2.6) << "behind the wall: " << beside->transpose();
  EXPECT_GE((*beside - stood).norm(), 1.0);
  EXPECT_FALSE(walled.OtherSide(0, stood, 10.0)) << "no stand is 10 m from the first";
}

// "Put all the apples on the dining table" with six apples per home expected and one delivered:
// once every receptacle was searched, the planner looks again, from each one's other side, at
// those still expected to hold missed apples, each once; with no share for second looks it stops.
TEST(PlannerSecondLookTest, AnAllGoalLooksAgainFromTheOtherSideOnceEverythingWasSearched) {
  geometry::OccupancyGrid g(Eigen::Vector2d(0, 0), 0.05, 160, 80);
  const std::vector<planning::ReceptacleInfo> rec = {
      {"counter_top_1", "CounterTop", "kitchen", Eigen::AlignedBox3d(Eigen::Vector3d(0.5, 0.5, 0), Eigen::Vector3d(1.5, 1.1, 0.9)), false},
      {"fridge_1", "Fridge", "kitchen", Eigen::AlignedBox3d(Eigen::Vector3d(6.0, 0.5, 0), Eigen::Vector3d(7.0, 1.2, 1.8)), true},
      {"dining_table_1", "DiningTable", "kitchen", Eigen::AlignedBox3d(Eigen::Vector3d(3.5, 2.5, 0), Eigen::Vector3d(4.5, 3.5, 0.8)), false}};
  for (const auto& r : rec) g.FillBox(Eigen::AlignedBox2d(r.box.min().head<2>(), r.box.max().head<2>()), true);
  const planning::ReceptacleMap map(g, rec, Eigen::Vector2d(4, 1.8));
  planning::LearnedLikelihood l;
  for (int k = 0; k < 10; ++k) l.Observe("kitchen", "Fridge", "Apple", k < 9);
  for (int k = 0; k < 4; ++k) l.Observe("kitchen", "CounterTop", "Apple", k == 0);
  for (int k = 0; k < 5; ++k) l.ObserveInstances("Apple", 6);
  auto run = [&](double share, std::vector<Step>* second_looks) {
    PlannerOptions o;
    o.all_second_look_share = share;
    TaskPlanner tp(map, l, o);
    tp.Reset({{"on", "Apple", "DiningTable", true}});
    MemoryView m;
    const Step search = DeliverAnAppleFromTheFridge(tp, &m);
    EXPECT_FALSE(search.calls[0].target_position) << "a first look goes where the map's access point is";
    const Step counter = tp.Next(m, Eigen::Vector2d(4, 2.2));
    EXPECT_EQ(counter.calls[0].args[0], "counter_top_1");
    tp.OnResult(counter, true, FailureCause::kNone, "");
    Eigen::Vector2d at(1.0, 1.6);  // where the counter top was searched from
    for (int k = 0; k < 10; ++k) {
      const Step s = tp.Next(m, at);
      if (s.kind == StepKind::kDone) return;
      EXPECT_EQ(s.kind, StepKind::kSearch);
      second_looks->push_back(s);
      tp.OnResult(s, true, FailureCause::kNone, "");
      if (s.calls[0].target_position) at = s.calls[0].target_position->head<2>();
    }
    ADD_FAILURE() << "never finished";
  };
  std::vector<Step> looks;
  run(0.2, &looks);
  ASSERT_FALSE(looks.empty()) << "no second look";
  std::set<int> looked;
  for (const auto& s : looks) {
    EXPECT_TRUE(looked.insert(s.searched).second) << "looked at " << s.calls[0].args[0] << " a third time";
    ASSERT_TRUE(s.calls[0].target_position) << "a second look from the same side";
    const auto& box = rec[s.searched].box;
    const Eigen::Vector2d p = s.calls[0].target_position->head<2>();
    EXPECT_TRUE(Eigen::AlignedBox2d(box.min().head<2>(), box.max().head<2>()).contains(p)) << "not a point of it";
  }
  EXPECT_TRUE(looked.count(1)) << "the fridge, where the apples are expected, was not looked at again";
  std::vector<Step> none;
  run(0.0, &none);
  EXPECT_TRUE(none.empty());

  // With a perception model in the policy its miss rates replace the configured share: looks
  // from the other side of fridges never found anything, of counter tops often. The fridge,
  // though expected to hold most apples, is not looked at again; the counter top is.
  for (int k = 0; k < 40; ++k) l.miss().ObserveLook("Fridge", 5, 0);
  for (int k = 0; k < 5; ++k) l.miss().ObserveLook("CounterTop", 2, 1);
  std::vector<Step> learned;
  run(0.2, &learned);
  std::set<std::string> again;
  for (const auto& s : learned) again.insert(s.calls[0].args[0]);
  EXPECT_FALSE(again.count("fridge_1")) << "a second look where looks miss nothing";
  EXPECT_TRUE(again.count("counter_top_1")) << "no second look where looks miss half";
}

}  // namespace
}  // namespace mnemo::planner
