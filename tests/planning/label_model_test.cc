#include "planning/label_model.h"

#include <map>

#include <gtest/gtest.h>

#include "mnemo/records/likelihood.pb.h"
#include "mnemo/records/perception.pb.h"
#include "planning/likelihood.h"

namespace mnemo::planning {
namespace {

// Gone shares: the overall shrunk towards the prior, a label's towards the overall. Truth shares:
// shrunk towards "it is what its label says", summing to 1 over what ForEachTruth names.
TEST(LabelModel, SharesAreShrunkAndAnUnlearnedLabelIsTakenAtItsWord) {
  LabelModel m;
  EXPECT_FALSE(m.GoneRate("Vase")) << "a rate before any check";
  EXPECT_DOUBLE_EQ(m.TruthShare("Vase", "Vase"), 1.0);
  EXPECT_DOUBLE_EQ(m.TruthShare("Vase", "Statue"), 0.0);
  for (int k = 0; k < 20; ++k) {
    m.ObserveCheck("Vase", k < 10);
    m.ObserveCheck("Mug", false);
  }
  for (int k = 0; k < 6; ++k) m.ObserveTruth("Vase", k < 2 ? "Vase" : "Statue");
  m.ObserveTruth("Vase", "");  // "nothing" says no category: no truth count
  const double overall = (10 + 4 * 0.1) / (40 + 4.0);
  EXPECT_NEAR(*m.GoneRate(""), overall, 1e-12);
  EXPECT_NEAR(*m.GoneRate("Vase"), (10 + 8 * overall) / (20 + 8), 1e-12);
  EXPECT_NEAR(*m.GoneRate("Mug"), 8 * overall / (20 + 8), 1e-12);
  EXPECT_NEAR(m.TruthShare("Vase", "Vase"), (2 + 4.0) / (6 + 4), 1e-12);
  EXPECT_NEAR(m.TruthShare("Vase", "Statue"), 4.0 / (6 + 4), 1e-12);
  EXPECT_DOUBLE_EQ(m.TruthShare("Mug", "Mug"), 1.0);
  std::map<std::string, double> named;
  double sum = 0;
  m.ForEachTruth("Vase", [&](const std::string& c, double share) {
    named[c] = share;
    sum += share;
  });
  EXPECT_EQ(named.size(), 2u);
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_EQ(m.checks(), 40);
  EXPECT_EQ(m.truths(), 6);
}

// It travels inside the policy (LikelihoodModel.perception) beside the miss model, and a bad
// count is refused naming its label, leaving the last good model.
TEST(LabelModel, TravelsInThePolicyAndRejectsBadCountsNamingThem) {
  LearnedLikelihood policy;
  policy.labels().ObserveCheck("Cup", true);
  policy.labels().ObserveCheck("Cup", false);
  policy.labels().ObserveTruth("Cup", "Mug");
  records::LikelihoodModel proto;
  policy.ToProto(&proto);
  ASSERT_TRUE(proto.has_perception()) << "a label model alone still writes the perception model";
  LearnedLikelihood back;
  std::string error;
  ASSERT_TRUE(back.FromProto(proto, &error)) << error;
  EXPECT_DOUBLE_EQ(*back.labels().GoneRate("Cup"), *policy.labels().GoneRate("Cup"));
  EXPECT_DOUBLE_EQ(back.labels().TruthShare("Cup", "Mug"), policy.labels().TruthShare("Cup", "Mug"));
  EXPECT_FALSE(back.MissRate("Bed")) << "no look learned: no miss rate";

  LabelModel m;
  auto bad = proto.perception();
  bad.mutable_labels(0)->set_gone(5);
  EXPECT_FALSE(m.FromProto(bad, &error));
  EXPECT_NE(error.find("'Cup'"), std::string::npos) << error;
  bad = proto.perception();
  bad.mutable_labels(0)->mutable_truth(0)->set_count(-1);
  EXPECT_FALSE(m.FromProto(bad, &error));
  EXPECT_NE(error.find("Mug"), std::string::npos) << error;
  bad = proto.perception();
  bad.set_truth_prior_strength(0);
  EXPECT_FALSE(m.FromProto(bad, &error));
  bad = proto.perception();
  *bad.add_labels() = bad.labels(0);
  EXPECT_FALSE(m.FromProto(bad, &error));
  EXPECT_NE(error.find("twice"), std::string::npos) << error;
  EXPECT_TRUE(m.empty()) << "a rejected model must leave the last good one";
}

}  // namespace
}  // namespace mnemo::planning
