// The trainer's core: DDAFT's sampler and the likelihoods learned from recorded experience.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "ddaft.h"
#include "experience.h"
#include "mnemo/records/likelihood.pb.h"

namespace mnemo::trainer {

using planning::StepKind;
namespace {

std::vector<EpisodeSpec> Specs(size_t n) {
  std::vector<EpisodeSpec> out;
  for (size_t i = 0; i < n; ++i) out.push_back({i, 0});
  return out;
}

TEST(Ddaft, ProbabilitiesAreTheSoftmaxOfFailureRatesOverTheTemperature) {
  EpisodePool pool(Specs(3), {Sampling::kDdaft, 0.5});
  // Episode 0: never tried (f = 1). Episode 1: 1 of 2 (f = 0.5). Episode 2: 3 of 4 (f = 0.25).
  pool.Record(1, true);
  pool.Record(1, false);
  for (bool s : {true, true, true, false}) pool.Record(2, s);
  EXPECT_DOUBLE_EQ(pool.FailureRate(0), 1.0);
  EXPECT_DOUBLE_EQ(pool.FailureRate(1), 0.5);
  EXPECT_DOUBLE_EQ(pool.FailureRate(2), 0.25);
  const double z = std::exp(1.0 / 0.5) + std::exp(0.5 / 0.5) + std::exp(0.25 / 0.5);
  const auto p = pool.Probabilities();
  EXPECT_NEAR(p[0], std::exp(2.0) / z, 1e-12);
  EXPECT_NEAR(p[1], std::exp(1.0) / z, 1e-12);
  EXPECT_NEAR(p[2], std::exp(0.5) / z, 1e-12);
}

TEST(Ddaft, AnEpisodeTriedButNeverSolvedRanksWithTheUntried) {
  EpisodePool pool(Specs(3), {Sampling::kDdaft, 0.2});
  for (int k = 0; k < 5; ++k) pool.Record(0, false);  // tried 5 times, never solved
  pool.Record(1, true);                                // solved at once
  const auto p = pool.Probabilities();
  EXPECT_DOUBLE_EQ(p[0], p[2]);  // episode 2 never tried: both f = 1
  EXPECT_GT(p[0], 100 * p[1]);
}

TEST(Ddaft, TemperatureMovesBetweenUniformAndTheWorstEpisode) {
  for (double tau : {1e3, 1e-3}) {
    EpisodePool pool(Specs(4), {Sampling::kDdaft, tau});
    for (size_t i = 1; i < 4; ++i) pool.Record(i, true);  // only episode 0 lacks a success
    const auto p = pool.Probabilities();
    if (tau > 1) {
      for (double x : p) EXPECT_NEAR(x, 0.25, 1e-3);
    } else {
      EXPECT_NEAR(p[0], 1.0, 1e-9);
    }
  }
}

TEST(Ddaft, UniformSamplingIgnoresTheCounts) {
  EpisodePool pool(Specs(4), {Sampling::kUniform, 0.1});
  for (int k = 0; k < 9; ++k) pool.Record(2, false);
  for (double x : pool.Probabilities()) EXPECT_DOUBLE_EQ(x, 0.25);
}

TEST(Ddaft, WorkersReplayingOneEpisodeAllCount) {
  EpisodePool pool(Specs(2), {});
  // Two workers were handed episode 1 in the same round; both results count.
  pool.Record(1, true);
  pool.Record(1, false);
  EXPECT_EQ(pool.attempts(1), 2u);
  EXPECT_EQ(pool.successes(1), 1u);
  EXPECT_DOUBLE_EQ(pool.FailureRate(1), 0.5);
}

TEST(Ddaft, DrawsFollowTheProbabilities) {
  EpisodePool pool(Specs(3), {Sampling::kDdaft, 0.5});
  pool.Record(1, true);
  pool.Record(2, true);
  pool.Record(2, false);
  const auto p = pool.Probabilities();
  std::mt19937_64 rng(7);
  const auto draws = pool.Sample(40000, &rng);
  std::vector<double> freq(3, 0);
  for (size_t i : draws) freq[i] += 1.0 / draws.size();
  for (size_t i = 0; i < 3; ++i) EXPECT_NEAR(freq[i], p[i], 0.01) << i;
}

TEST(Ddaft, RefusesANonPositiveTemperature) {
  EXPECT_THROW(EpisodePool(Specs(2), {Sampling::kDdaft, 0.0}), std::invalid_argument);
}

// Records of visits to two furniture types, where a mug is on a CounterTop with p = 0.8 and on
// a Sofa with p = 0.1: what the memory saw after each visit is drawn from those.
records::EpisodeRecord Visits(int n, std::mt19937_64* rng) {
  records::EpisodeRecord r;
  auto* goal = r.add_goals();
  goal->set_predicate("on");
  goal->set_subject("Mug");
  goal->set_target("DiningTable");
  for (auto [id, type] : {std::pair<const char*, const char*>{"counter_top_1", "CounterTop"}, {"sofa_1", "Sofa"}}) {
    auto* f = r.add_furniture();
    f->set_id(id);
    f->set_type(type);
    f->set_room_type("kitchen");
  }
  std::bernoulli_distribution on_counter(0.8), on_sofa(0.1);
  for (int k = 0; k < n; ++k) {
    const bool counter = k % 2 == 0;
    auto* s = r.add_steps();
    auto* c = s->add_calls();
    c->set_skill("navigate");
    c->add_args(counter ? "counter_top_1" : "sofa_1");
    s->set_has_result(true);
    s->set_calls_executed(1);
    s->set_has_memory_after(true);
    if (counter ? on_counter(*rng) : on_sofa(*rng)) {
      auto* x = s->add_memory_after();
      x->set_category("Mug");
      x->set_relation("on");
      x->set_target(counter ? "counter_top_1" : "sofa_1");
    }
    auto* other = s->add_memory_after();  // something seen elsewhere is no evidence here
    other->set_category("Mug");
    other->set_target("bed_1");
  }
  return r;
}

TEST(Experience, LearnedLikelihoodsRecoverTheRatesTheViewsRevealed) {
  std::mt19937_64 rng(3);
  planning::LearnedLikelihood model;
  const auto n = LearnFromRecord(Visits(2000, &rng), &model);
  EXPECT_EQ(n.searches, 2000);
  EXPECT_NEAR(model.P("kitchen", "CounterTop", "Mug"), 0.8, 0.04);
  EXPECT_NEAR(model.P("kitchen", "Sofa", "Mug"), 0.1, 0.04);
  EXPECT_EQ(n.found + n.not_found, 2000);
}

// A type the task did not ask for is still evidence wherever the robot looked: a book seen on the
// sofa in 1 of 10 visits (and on the bed every time, so the home has one) must come out near 0.1
// on sofas and near 0 on counter tops, not near 1 where it was ever seen.
TEST(Experience, TypesTheTaskDidNotAskForCountTheirAbsencesToo) {
  std::mt19937_64 rng(5);
  auto r = Visits(2000, &rng);
  std::bernoulli_distribution book_on_sofa(0.1);
  for (auto& s : *r.mutable_steps()) {
    auto* on_bed = s.add_memory_after();
    on_bed->set_category("Book");
    on_bed->set_target("bed_1");
    if (s.calls(0).args(0) == "sofa_1" && book_on_sofa(rng)) {
      auto* x = s.add_memory_after();
      x->set_category("Book");
      x->set_target("sofa_1");
    }
  }
  planning::LearnedLikelihood model;
  LearnFromRecord(r, &model);
  EXPECT_NEAR(model.P("kitchen", "Sofa", "Book"), 0.1, 0.03);
  EXPECT_LT(model.P("kitchen", "CounterTop", "Book"), 0.01);
  EXPECT_NEAR(model.P("kitchen", "CounterTop", "Mug"), 0.8, 0.04);  // the goal type as before
}

// "Put all the apples on the dining table", judged half complete with two apples on the table in
// the robot's last memory: the home held four. An apple left on a counter top, a zero percent, an
// incomplete record or a second goal say nothing of the count.
TEST(Experience, AnAllTaskTellsTheStoppingModelHowManyTheHomeHeld) {
  auto record = [](double percent) {
    records::EpisodeRecord r;
    r.set_complete(true);
    r.mutable_outcome()->set_percent_complete(percent);
    auto* g = r.add_goals();
    g->set_predicate("on");
    g->set_subject("Apple");
    g->set_target("DiningTable");
    g->set_all(true);
    for (auto [id, type] : {std::pair<const char*, const char*>{"dining_table_1", "DiningTable"}, {"counter_top_1", "CounterTop"}}) {
      auto* f = r.add_furniture();
      f->set_id(id);
      f->set_type(type);
    }
    auto* s = r.add_steps();
    s->set_has_memory_after(true);
    for (const char* where : {"dining_table_1", "dining_table_1", "counter_top_1"}) {
      auto* x = s->add_memory_after();
      x->set_category("Apple");
      x->set_relation("on");
      x->set_target(where);
    }
    return r;
  };
  planning::LearnedLikelihood model;
  EXPECT_EQ(LearnFromRecord(record(0.5), &model).instance_tasks, 1);
  EXPECT_EQ(model.instance_types(), 1u);
  EXPECT_NEAR(*model.ExpectedInstances("Apple"), 4.0, 1e-12);  // its own mean is the mean over types
  planning::LearnedLikelihood none;
  EXPECT_EQ(LearnFromRecord(record(0.0), &none).instance_tasks, 0);
  auto incomplete = record(0.5);
  incomplete.set_complete(false);
  EXPECT_EQ(LearnFromRecord(incomplete, &none).instance_tasks, 0);
  auto two_goals = record(0.5);
  *two_goals.add_goals() = two_goals.goals(0);
  EXPECT_EQ(LearnFromRecord(two_goals, &none).instance_tasks, 0);
  EXPECT_FALSE(none.ExpectedInstances("Apple"));
}

TEST(Experience, OnlyReachedFurnitureWithAMemoryReadCountsAsASearch) {
  std::mt19937_64 rng(3);
  auto r = Visits(4, &rng);
  r.mutable_steps(0)->set_calls_executed(0);           // navigation failed: no view of it
  r.mutable_steps(1)->set_has_memory_after(false);      // no memory read after it
  r.mutable_steps(2)->mutable_calls(0)->set_args(0, "mug_3");  // an object, not furniture
  planning::LearnedLikelihood model;
  EXPECT_EQ(LearnFromRecord(r, &model).searches, 1);
}

// The miss model's evidence: a search of the counter top, a delivery onto it, then a look at it
// from its other side that adds a mug no earlier memory had there. The look saw one object there
// before it (the delivered mug is the robot's own, not a view's) and found one more; a plain
// revisit without a stand to go to, and a look at furniture never stood at, are no evidence.
TEST(Experience, ALookFromTheOtherSideTellsTheMissModelWhatEarlierLooksMissed) {
  records::EpisodeRecord r;
  for (auto [id, type] : {std::pair<const char*, const char*>{"counter_top_1", "CounterTop"}, {"sofa_1", "Sofa"}}) {
    auto* f = r.add_furniture();
    f->set_id(id);
    f->set_type(type);
  }
  auto step = [&](std::vector<std::string> call, bool stand, std::vector<std::pair<std::string, std::string>> after) {
    auto* s = r.add_steps();
    auto* c = s->add_calls();
    c->set_skill(call[0]);
    for (size_t k = 1; k < call.size(); ++k) c->add_args(call[k]);
    c->set_has_target_position(stand);
    s->set_has_result(true);
    s->set_executed(true);
    s->set_calls_executed(1);
    s->set_has_memory_after(true);
    for (const auto& [name, where] : after) {
      auto* x = s->add_memory_after();
      x->set_name(name);
      x->set_category("Mug");
      x->set_relation("on");
      x->set_target(where);
    }
  };
  step({"navigate", "counter_top_1"}, false, {{"mug_1", "counter_top_1"}});
  step({"place", "mug_9", "on", "counter_top_1"}, false, {{"mug_1", "counter_top_1"}, {"mug_9", "counter_top_1"}});
  step({"navigate", "counter_top_1"}, false, {{"mug_1", "counter_top_1"}, {"mug_9", "counter_top_1"}});
  step({"navigate", "sofa_1"}, true, {{"mug_1", "counter_top_1"}, {"mug_9", "counter_top_1"}, {"mug_4", "sofa_1"}});
  step({"navigate", "counter_top_1"}, true,
       {{"mug_1", "counter_top_1"}, {"mug_9", "counter_top_1"}, {"mug_2", "counter_top_1"}, {"mug_4", "sofa_1"}});
  planning::LearnedLikelihood model;
  const auto n = LearnFromRecord(r, &model);
  EXPECT_EQ(n.looks, 1);
  EXPECT_EQ(n.look_seen, 1);
  EXPECT_EQ(n.look_found, 1);
  ASSERT_TRUE(model.MissRate("CounterTop"));
  EXPECT_GT(*model.MissRate("CounterTop"), *model.MissRate("Sofa")) << "the counter top's own look raises its rate most";
  // It travels with the policy.
  records::LikelihoodModel proto;
  model.ToProto(&proto);
  ASSERT_TRUE(proto.has_perception());
  planning::LearnedLikelihood back;
  std::string error;
  ASSERT_TRUE(back.FromProto(proto, &error)) << error;
  EXPECT_DOUBLE_EQ(*back.MissRate("CounterTop"), *model.MissRate("CounterTop"));
  planning::LearnedLikelihood untaught;
  EXPECT_FALSE(untaught.MissRate("CounterTop")) << "no looks, no rate: the planner keeps its configured share";
}

// The label model's evidence, from the robot's own checks only. A visit to the counter top, where
// the memory held a "TeddyBear", a "Vase" and the mug the robot placed: after it the teddy bear is
// held as a Pillow (its id kept), the vase is gone, and the robot's own mug says nothing. Then a
// pick of a cup that ran (its label was right), and a pick of a bowl whose close look saw a plate.
TEST(Experience, PicksAndVisitsTellTheLabelModelWhatEntitiesTurnedOutToBe) {
  records::EpisodeRecord r;
  auto* f = r.add_furniture();
  f->set_id("counter_top_1");
  f->set_type("CounterTop");
  using Held = std::vector<std::pair<std::string, std::string>>;  // name, category, all on the counter top
  auto step = [&](std::vector<std::string> call, int ran, Held after) {
    auto* s = r.add_steps();
    for (size_t k = 0; k < call.size(); k += 2) {
      auto* c = s->add_calls();
      c->set_skill(call[k]);
      c->add_args(call[k + 1]);
    }
    s->set_has_result(true);
    s->set_calls_executed(static_cast<uint32_t>(ran));
    s->set_executed(ran == s->calls_size());
    s->set_has_memory_after(true);
    for (const auto& [name, category] : after) {
      auto* x = s->add_memory_after();
      x->set_name(name);
      x->set_category(category);
      x->set_relation("on");
      x->set_target("counter_top_1");
    }
    return s;
  };
  const Held start = {{"teddy_bear_1", "TeddyBear"}, {"vase_2", "Vase"}, {"mug_3", "Mug"}, {"cup_4", "Cup"}, {"bowl_5", "Bowl"}};
  step({"place", "mug_3"}, 1, start)->mutable_calls(0)->add_args("on");  // the robot placed mug_3
  r.mutable_steps(0)->mutable_calls(0)->add_args("counter_top_1");
  step({"navigate", "counter_top_1"}, 1, {{"pillow_1", "Pillow"}, {"mug_3", "Mug"}, {"cup_4", "Cup"}, {"bowl_5", "Bowl"}});
  const Held kept = {{"pillow_1", "Pillow"}, {"mug_3", "Mug"}, {"cup_4", "Cup"}, {"bowl_5", "Bowl"}};
  step({"navigate", "cup_4", "pick", "cup_4"}, 2, kept);
  auto* failed = step({"navigate", "bowl_5", "pick", "bowl_5"}, 1, kept);
  failed->set_failure_cause("not_found");
  failed->set_seen_instead("Plate");
  planning::LearnedLikelihood model;
  const auto n = LearnFromRecord(r, &model);
  // The visit checked the teddy bear, the vase, the cup and the bowl (not the robot's mug); the
  // picks checked the cup and the bowl.
  EXPECT_EQ(n.label_checks, 6);
  EXPECT_EQ(n.label_gone, 1);
  EXPECT_EQ(n.label_truths, 5);  // the teddy bear, cup and bowl kept, the cup's pick, the bowl's look
  const auto& m = model.labels();
  EXPECT_GT(m.TruthShare("TeddyBear", "Pillow"), 0);
  EXPECT_GT(*m.GoneRate("Vase"), *m.GoneRate("Cup"));
  EXPECT_GT(m.TruthShare("Bowl", "Plate"), 0);
  EXPECT_DOUBLE_EQ(m.TruthShare("Cup", "Cup"), 1.0);
  EXPECT_DOUBLE_EQ(m.TruthShare("Mug", "Mug"), 1.0) << "the robot's own placing is no check";
}

// A record's judged steps become the step-success model's examples, each with what the planner
// knew when it chose the step (the memory after the step before, the episode so far), and its
// tree's failed leaves become preference pairs with the sibling that then worked.
TEST(Experience, JudgedStepsBecomeStepExamplesAndFailedLeavesPairs) {
  records::EpisodeRecord r;
  for (auto [id, type] : {std::pair<const char*, const char*>{"counter_top_1", "CounterTop"}, {"sofa_1", "Sofa"}}) {
    auto* f = r.add_furniture();
    f->set_id(id);
    f->set_type(type);
    f->set_room_type("kitchen");
  }
  auto step = [&](int parent, std::vector<std::pair<std::string, std::string>> calls, bool value, double travel) {
    auto* s = r.add_steps();
    s->set_node_id(static_cast<uint32_t>(r.steps_size() - 1));
    s->set_parent_node_id(parent);
    for (const auto& [skill, arg] : calls) {
      auto* c = s->add_calls();
      c->set_skill(skill);
      c->add_args(arg);
    }
    s->set_has_result(true);
    s->set_executed(value);
    s->set_calls_executed(value ? static_cast<uint32_t>(calls.size()) : 1);
    s->set_has_step_feedback(true);
    s->set_step_value(value);
    s->set_travel_m(travel);
    s->set_has_memory_after(true);
    auto* mug = s->add_memory_after();
    mug->set_name("mug_3");
    mug->set_category("Mug");
    mug->set_relation("on");
    mug->set_target("counter_top_1");
    mug->set_observations(4);
    mug->set_confidence(0.6f);
    auto* cup = s->add_memory_after();
    cup->set_name("cup_1");
    cup->set_category("Cup");
    cup->set_relation("on");
    cup->set_target("counter_top_1");
    return s;
  };
  step(-1, {{"navigate", "counter_top_1"}}, true, 4.0);                // 0: a search that saw the mug
  step(0, {{"navigate", "mug_3"}, {"pick", "mug_3"}}, false, 1.5);     // 1: its pick failed
  step(0, {{"navigate", "counter_top_1"}, {"pick", "mug_3"}}, false, 0.4);  // 2: so did the retry
  step(0, {{"navigate", "sofa_1"}}, true, 3.0);                        // 3: searching on worked
  step(3, {{"navigate", "plate_2"}, {"pick", "plate_2"}}, true, 1.0)->clear_memory_after();  // 4: unknown to the memory
  r.mutable_steps(4)->set_has_memory_after(false);
  auto* unjudged = step(3, {{"navigate", "counter_top_1"}}, true, 2.0);  // 5: no step feedback
  unjudged->set_has_step_feedback(false);

  const StepEvidence e = StepEvidenceFromRecord(r);
  ASSERT_EQ(e.examples.size(), 4u);  // 4 is skipped (plate_2 was not in the memory), 5 was not judged
  EXPECT_EQ(e.examples[0].x.kind, StepKind::kSearch);
  EXPECT_TRUE(e.examples[0].success);
  EXPECT_FALSE(e.examples[0].x.looked);
  const auto& pick = e.examples[1].x;
  EXPECT_EQ(pick.kind, StepKind::kFetch);
  EXPECT_EQ(pick.category, "Mug");
  EXPECT_EQ(pick.observations, 4);
  EXPECT_NEAR(pick.confidence, 0.6, 1e-6);
  EXPECT_DOUBLE_EQ(pick.distance_m, 1.5);  // no planner estimate in the record: the distance driven
  EXPECT_TRUE(pick.looked);  // it stood at the counter top in step 0
  EXPECT_FALSE(pick.retry);
  EXPECT_FALSE(pick.inside);
  EXPECT_EQ(pick.clutter, 1);  // the cup beside it
  EXPECT_FALSE(e.examples[1].success);
  EXPECT_TRUE(e.examples[2].x.retry);
  EXPECT_FALSE(e.examples[2].success);
  EXPECT_EQ(e.examples[3].x.kind, StepKind::kSearch);

  ASSERT_EQ(e.pairs.size(), 2u);  // each failed pick loses to the search that worked from its state
  for (const auto& p : e.pairs) {
    EXPECT_EQ(p.better.kind, StepKind::kSearch);
    EXPECT_EQ(p.worse.kind, StepKind::kFetch);
  }
  EXPECT_FALSE(e.pairs[0].worse.retry);
  EXPECT_TRUE(e.pairs[1].worse.retry);

  // With the planner's own estimate in the record (Action.planned_distance_m), that is what the
  // model learns from: the feature as planning computes it, not the distance then driven.
  r.mutable_steps(1)->set_planned_distance_m(2.25);
  r.mutable_steps(2)->set_planned_distance_m(0.0);  // already there: a real 0, not "none"
  const StepEvidence planned = StepEvidenceFromRecord(r);
  ASSERT_EQ(planned.examples.size(), 4u);
  EXPECT_DOUBLE_EQ(planned.examples[1].x.distance_m, 2.25);
  EXPECT_DOUBLE_EQ(planned.examples[2].x.distance_m, 0.0);
  EXPECT_DOUBLE_EQ(planned.examples[0].x.distance_m, 4.0);  // -1 (the default): the distance driven
}

}  // namespace
}  // namespace mnemo::trainer
