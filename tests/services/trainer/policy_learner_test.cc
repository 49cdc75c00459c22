// The trainer's learner without DDS: records in, the policy it would publish out.
#include "policy_learner.h"

#include <gtest/gtest.h>

namespace mnemo::trainer {
namespace {

// A home with one counter, a search of it that found a mug there, then a fetch that failed and
// a retry from the same state that reached its target.
records::EpisodeRecord MugOnTheCounter() {
  records::EpisodeRecord r;
  r.set_episode_id("e1");
  r.set_complete(true);
  auto* f = r.add_furniture();
  f->set_id("counter_1");
  f->set_type("CounterTop");
  f->set_room_type("kitchen");
  auto* g = r.add_goals();
  g->set_predicate("on");
  g->set_subject("Mug");
  g->set_target("DiningTable");
  auto step = [&](uint32_t node, int parent, const std::string& skill, const std::string& arg, bool value) {
    auto* s = r.add_steps();
    s->set_node_id(node);
    s->set_parent_node_id(parent);
    auto* c = s->add_calls();
    c->set_skill(skill);
    c->add_args(arg);
    s->set_has_result(true);
    s->set_executed(value);
    s->set_calls_executed(value ? 1 : 0);
    s->set_has_step_feedback(true);
    s->set_step_value(value);
    s->set_planned_distance_m(2.0);
    s->set_has_memory_after(true);
    auto* x = s->add_memory_after();
    x->set_name("mug_7");
    x->set_category("Mug");
    x->set_relation("on");
    x->set_target("counter_1");
    x->set_observations(3);
    return s;
  };
  step(0, -1, "navigate", "counter_1", true);
  step(1, 0, "pick", "mug_7", false);
  step(2, 0, "pick", "mug_7", true);
  return r;
}

TEST(PolicyLearner, ARecordsSearchesAndJudgedStepsMakeThePolicy) {
  PolicyLearner learner;
  const auto learned = learner.Learn(MugOnTheCounter());
  EXPECT_EQ(learned.counts.searches, 1);
  EXPECT_EQ(learned.counts.found, 1);
  EXPECT_EQ(learned.step_examples, 3u);
  EXPECT_EQ(learned.step_pairs, 1u);  // the retry that reached its target over the failed pick
  planning::StepSuccessModel::FitReport fit;
  const records::LikelihoodModel policy = learner.Policy({}, &fit);
  EXPECT_GT(policy.counts_size(), 0);
  EXPECT_TRUE(policy.has_step_success());
  planning::LearnedLikelihood model;
  std::string why;
  ASSERT_TRUE(model.FromProto(policy, &why)) << why;
  planning::LearnedLikelihood untrained;
  EXPECT_GT(model.P("kitchen", "CounterTop", "Mug"), untrained.P("kitchen", "CounterTop", "Mug"));
}

TEST(PolicyLearner, ThePolicyDoesNotDependOnTheOrderRecordsCameIn) {
  records::EpisodeRecord a = MugOnTheCounter(), b = MugOnTheCounter();
  b.set_episode_id("e2");
  b.mutable_steps(1)->set_step_value(true);
  PolicyLearner ab, ba;
  ab.Learn(a);
  ab.Learn(b);
  ba.Learn(b);
  ba.Learn(a);
  records::LikelihoodModel x = ab.Policy({}), y = ba.Policy({});
  // The step model is fitted from all evidence at once: its weights agree to the fit's
  // tolerance, not bit for bit (sums in another order).
  ASSERT_EQ(x.step_success().weights_size(), y.step_success().weights_size());
  for (int i = 0; i < x.step_success().weights_size(); ++i) {
    EXPECT_EQ(x.step_success().weights(i).feature(), y.step_success().weights(i).feature());
    EXPECT_NEAR(x.step_success().weights(i).weight(), y.step_success().weights(i).weight(), 1e-4);
  }
  x.clear_step_success();
  y.clear_step_success();
  EXPECT_EQ(x.SerializeAsString(), y.SerializeAsString());  // the counts: exactly
}

}  // namespace
}  // namespace mnemo::trainer
