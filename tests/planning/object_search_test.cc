#include "planning/object_search.h"

#include <algorithm>
#include <numeric>

#include <Eigen/Core>

#include <gtest/gtest.h>

#include "mnemo/records/likelihood.pb.h"
#include "planning/likelihood.h"
#include "world/rng.h"

namespace mnemo::planning {
namespace {

SearchProblem Random(int n, uint64_t seed) {
  world::Rng rng(seed);
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i <= n; ++i) pts.emplace_back(rng.Uniform(0, 10), rng.Uniform(0, 10));
  SearchProblem p;
  for (int i = 0; i < n; ++i) {
    p.p.push_back(rng.Uniform(0, 0.6));
    p.search_cost.push_back(rng.Uniform(0, 1));
    p.from_robot.push_back((pts[i + 1] - pts[0]).norm());
  }
  p.between.assign(n, std::vector<double>(n));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) p.between[i][j] = (pts[i + 1] - pts[j + 1]).norm();
  }
  return p;
}

TEST(ObjectSearch, DynamicProgrammingMatchesBruteForce) {
  // n = 1..9 covers rows padded to 4 and 8 and unpadded ones (the solver pads rows to 4).
  for (int n = 1; n <= 9; ++n) {
    for (uint64_t seed = 0; seed < (n <= 7 ? 6u : 2u); ++seed) {
      const SearchProblem p = Random(n, seed * 100 + n);
      std::vector<int> order(n);
      std::iota(order.begin(), order.end(), 0);
      double best = 1e18;
      do {
        best = std::min(best, ExpectedCostOfOrder(p, order));
      } while (std::next_permutation(order.begin(), order.end()));
      const SearchPlan plan = SolveExpectedCost(p);
      ASSERT_EQ(static_cast<int>(plan.order.size()), n);
      EXPECT_NEAR(plan.expected_cost, best, 1e-4 * (1 + best)) << "n=" << n << " seed=" << seed;
      EXPECT_NEAR(ExpectedCostOfOrder(p, plan.order), best, 1e-4 * (1 + best));
    }
  }
}

TEST(ObjectSearch, ACertainNearbyReceptacleComesFirst) {
  SearchProblem p;
  p.p = {0.1, 1.0, 0.3};
  p.search_cost = {0, 0, 0};
  p.from_robot = {1, 2, 1.5};
  p.between = {{0, 5, 5}, {5, 0, 1}, {5, 1, 0}};  // 0 is off the way to the certain one
  EXPECT_EQ(SolveExpectedCost(p).order[0], 1);
}

TEST(ObjectSearch, BaselinesPickWhatTheyPromise) {
  const std::vector<Receptacle> rs = {{10, 0.1, 0, 1.0}, {11, 0.9, 0, 9.0}, {12, 0.5, 0, 3.0}};
  auto between = [](int, int) { return 5.0; };
  SearchPolicyOptions o;
  EXPECT_EQ(NextReceptacle(SearchStrategy::kMyopicOptimistic, rs, between, {}, o), 10);
  EXPECT_EQ(NextReceptacle(SearchStrategy::kMyopicLearned, rs, between, {}, o), 11);
  EXPECT_EQ(NextReceptacle(SearchStrategy::kOracle, rs, between, {12}, o), 12);
  EXPECT_EQ(NextReceptacle(SearchStrategy::kLsp, {}, between, {}, o), -1);
  SearchStrategy s;
  EXPECT_TRUE(ParseStrategy("myopic-learned", &s));
  EXPECT_EQ(s, SearchStrategy::kMyopicLearned);
  EXPECT_FALSE(ParseStrategy("greedy", &s));
}

TEST(ObjectSearch, SixteenCandidatesAreSolvedAndLargerSetsRefused) {
  const SearchProblem p = Random(16, 5);
  const SearchPlan plan = SolveExpectedCost(p);
  EXPECT_EQ(plan.order.size(), 16u);
  std::vector<int> sorted = plan.order;
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < 16; ++i) EXPECT_EQ(sorted[i], i);  // a permutation
  // Its reported cost is its order's cost, and no other order beats it: not nearest-first, not
  // most-likely-first, not 2000 random ones.
  const double cost = ExpectedCostOfOrder(p, plan.order);
  EXPECT_NEAR(plan.expected_cost, cost, 1e-4 * (1 + cost));
  std::vector<int> order(16);
  std::iota(order.begin(), order.end(), 0);
  std::vector<int> nearest = order, likely = order;
  std::sort(nearest.begin(), nearest.end(), [&](int a, int b) { return p.from_robot[a] < p.from_robot[b]; });
  std::sort(likely.begin(), likely.end(), [&](int a, int b) { return p.p[a] > p.p[b]; });
  EXPECT_LE(cost, ExpectedCostOfOrder(p, nearest) + 1e-4);
  EXPECT_LE(cost, ExpectedCostOfOrder(p, likely) + 1e-4);
  world::Rng rng(77);
  for (int k = 0; k < 2000; ++k) {
    for (int i = 15; i > 0; --i) std::swap(order[i], order[rng.Index(i + 1)]);
    ASSERT_LE(cost, ExpectedCostOfOrder(p, order) + 1e-4) << "random order " << k;
  }
  EXPECT_THROW(SolveExpectedCost(Random(21, 1)), std::invalid_argument);
}

// The paper's candidate set: the 8 nearest, plus the 8 most likely *of the rest* -- not the
// union of two overlapping top-8 lists, which would leave fewer than 16 when they overlap.
TEST(ObjectSearch, CandidatesAreTheEightNearestPlusTheEightMostLikelyOfTheRest) {
  std::vector<Receptacle> r;
  // 30 receptacles: the nearest ones are also the most likely ones (they overlap fully).
  for (int i = 0; i < 30; ++i) r.push_back({i, 0.9 - 0.02 * i, 0.5, 1.0 + i});
  SearchPolicyOptions o;
  const auto c = CandidateSet(r, o);
  ASSERT_EQ(c.size(), 16u);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(c[i], i);  // 0-7 nearest; 8-15 the most likely of the rest
  // Far but likely ones come in over near unlikely ones once the nearest 8 are in.
  r[25].p = 0.99;
  r[29].p = 0.98;
  const auto d = CandidateSet(r, o);
  ASSERT_EQ(d.size(), 16u);
  EXPECT_TRUE(std::count(d.begin(), d.end(), 25) && std::count(d.begin(), d.end(), 29));
  EXPECT_FALSE(std::count(d.begin(), d.end(), 15)) << "the least likely of the rest drops out";
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(std::count(d.begin(), d.end(), i)) << "nearest " << i;
  // Fewer receptacles than slots: all of them.
  r.resize(5);
  EXPECT_EQ(CandidateSet(r, o).size(), 5u);
}

TEST(Likelihood, LearnedCountsBackOffToCoarserLevels) {
  LearnedLikelihood m;
  for (int k = 0; k < 40; ++k) m.Observe("kitchen", "CounterTop", "Mug", k < 30);  // 75% in kitchens
  for (int k = 0; k < 40; ++k) m.Observe("living_room", "CounterTop", "Mug", k < 4);
  EXPECT_NEAR(m.P("kitchen", "CounterTop", "Mug"), 0.75, 0.05);
  EXPECT_NEAR(m.P("living_room", "CounterTop", "Mug"), 0.1, 0.05);
  // An unseen room backs off to the receptacle level (34/80), an unseen receptacle to the object level.
  EXPECT_NEAR(m.P("bedroom", "CounterTop", "Mug"), 34.0 / 80, 0.03);
  EXPECT_LT(m.P("bedroom", "Sofa", "Mug"), 0.5);
  EXPECT_NEAR(m.P("x", "y", "Unicorn"), 0.1, 1e-9);  // the prior
  records::LikelihoodModel proto;
  m.ToProto(&proto);
  LearnedLikelihood back;
  std::string error;
  ASSERT_TRUE(back.FromProto(proto, &error)) << error;
  EXPECT_DOUBLE_EQ(back.P("kitchen", "CounterTop", "Mug"), m.P("kitchen", "CounterTop", "Mug"));
  proto.set_format_version(9);
  EXPECT_FALSE(back.FromProto(proto, &error));
  EXPECT_NE(error.find("version"), std::string::npos);
}

// What searches for other object types taught about a receptacle type carries over to a type
// never searched there: counter tops held things half the time, toilets never, so an egg (only
// ever looked for in fridges) is likelier on a counter top than on a toilet. With the richness
// level off, both are the egg's object-level rate.
TEST(Likelihood, AReceptacleTypesRichnessCarriesOverToTypesNeverSearchedThere) {
  auto learn = [](LearnedLikelihood* m) {
    for (const char* t : {"Mug", "Apple", "Bread"}) {
      for (int k = 0; k < 20; ++k) {
        m->Observe("kitchen", "CounterTop", t, k % 2 == 0);
        m->Observe("bathroom", "Toilet", t, false);
      }
    }
    for (int k = 0; k < 10; ++k) m->Observe("kitchen", "Fridge", "Egg", k < 3);
  };
  LearnedLikelihood m;
  learn(&m);
  EXPECT_GT(m.P("kitchen", "CounterTop", "Egg"), 2 * m.P("bathroom", "Toilet", "Egg"));
  LearnedLikelihood::Options no_richness;
  no_richness.richness_strength = 0;
  LearnedLikelihood off(no_richness);
  learn(&off);
  EXPECT_DOUBLE_EQ(off.P("kitchen", "CounterTop", "Egg"), off.P("bathroom", "Toilet", "Egg"));
  // The richness is derived from the stored counts, so a loaded model ranks the same.
  records::LikelihoodModel proto;
  m.ToProto(&proto);
  LearnedLikelihood back;
  std::string error;
  ASSERT_TRUE(back.FromProto(proto, &error)) << error;
  EXPECT_DOUBLE_EQ(back.P("kitchen", "CounterTop", "Egg"), m.P("kitchen", "CounterTop", "Egg"));
  EXPECT_DOUBLE_EQ(back.P("bathroom", "Toilet", "Egg"), m.P("bathroom", "Toilet", "Egg"));
}

// The stopping model: a type's mean count per home, shrunk towards the mean over all types by
// instance_prior_tasks pseudo-tasks; nothing before any "all" task was learned from.
TEST(Likelihood, ExpectedInstancesShrinkTowardsTheMeanOverTypes) {
  LearnedLikelihood m;
  EXPECT_FALSE(m.ExpectedInstances("Apple"));
  for (int k = 0; k < 5; ++k) m.ObserveInstances("Apple", 6);
  m.ObserveInstances("Pear", 1);
  const double mean = 31.0 / 6;
  EXPECT_NEAR(*m.ExpectedInstances("Apple"), (30 + 2 * mean) / 7, 1e-12);
  EXPECT_NEAR(*m.ExpectedInstances("Pear"), (1 + 2 * mean) / 3, 1e-12);
  EXPECT_NEAR(*m.ExpectedInstances("Kiwi"), mean, 1e-12);  // never asked for: the mean
  records::LikelihoodModel proto;
  m.ToProto(&proto);
  LearnedLikelihood back;
  std::string error;
  ASSERT_TRUE(back.FromProto(proto, &error)) << error;
  EXPECT_DOUBLE_EQ(*back.ExpectedInstances("Apple"), *m.ExpectedInstances("Apple"));
  // A home in an "all" task holds at least one: fewer instances than tasks is a corrupt model.
  proto.mutable_instances(0)->set_instances(0.5);
  EXPECT_FALSE(back.FromProto(proto, &error));
  EXPECT_NE(error.find(proto.instances(0).object_type()), std::string::npos) << error;
}

TEST(Likelihood, TableAndUniformProviders) {
  const std::string path = ::testing::TempDir() + "/prior.txt";
  FILE* f = std::fopen(path.c_str(), "w");
  std::fputs("# receptacle object p\nFridge Apple 0.8\nCounterTop Mug 0.6\n", f);
  std::fclose(f);
  std::string error;
  auto t = TableLikelihood::Load(path, 0.02, &error);
  ASSERT_TRUE(t) << error;
  EXPECT_DOUBLE_EQ(t->P("kitchen", "Fridge", "Apple"), 0.8);
  EXPECT_DOUBLE_EQ(t->P("kitchen", "Sofa", "Apple"), 0.02);
  f = std::fopen(path.c_str(), "a");
  std::fputs("Sofa Pillow 1.7\n", f);
  std::fclose(f);
  EXPECT_FALSE(TableLikelihood::Load(path, 0.02, &error));
  EXPECT_NE(error.find("prior.txt:4"), std::string::npos) << error;
  EXPECT_DOUBLE_EQ(UniformLikelihood(0.2).P("a", "b", "c"), 0.2);
}

}  // namespace
}  // namespace mnemo::planning
