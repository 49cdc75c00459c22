// The step-success model: a fit on synthetic steps with known weights, Bradley-Terry pairs alone,
// and its proto contract.
#include "planning/step_model.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "mnemo/records/step_model.pb.h"

namespace mnemo::planning {
namespace {

// Steps drawn the way a planner meets them, labelled by a logistic model with known weights.
struct Truth {
  double bias = 2.0, retry = -3.0, uncertainty = -2.5, log_distance = -0.5, log_observations = 0.5;
  double Logit(const StepFeatures& f) const {
    return bias + retry * f.retry + uncertainty * (1 - f.confidence) + log_distance * std::log1p(f.distance_m) +
           log_observations * std::log1p(f.observations);
  }
};

StepFeatures Draw(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(0, 1);
  StepFeatures f;
  f.kind = StepKind::kFetch;
  f.retry = u(*rng) < 0.25;
  f.confidence = 0.3 + 0.7 * u(*rng);
  f.distance_m = 8 * u(*rng);
  f.observations = 1 + static_cast<int>(12 * u(*rng));
  return f;
}

TEST(StepModel, AFitRecoversTheWeightsThatLabelledTheSteps) {
  const Truth truth;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<StepSuccessModel::Example> examples;
  for (int i = 0; i < 6000; ++i) {
    const auto f = Draw(&rng);
    examples.push_back({f, u(rng) < 1 / (1 + std::exp(-truth.Logit(f)))});
  }
  StepSuccessModel::FitOptions o;
  o.l2 = 0.01;  // nearly maximum likelihood: the data decide
  StepSuccessModel::FitReport report;
  const auto m = StepSuccessModel::Fit(examples, {}, o, &report);
  EXPECT_TRUE(report.converged);
  EXPECT_EQ(m.examples(), 6000);
  EXPECT_NEAR(m.weight("bias"), truth.bias, 0.4);
  EXPECT_NEAR(m.weight("retry"), truth.retry, 0.3);
  EXPECT_NEAR(m.weight("uncertainty"), truth.uncertainty, 0.5);
  EXPECT_NEAR(m.weight("log_distance"), truth.log_distance, 0.2);
  EXPECT_NEAR(m.weight("log_observations"), truth.log_observations, 0.2);
  // Calibrated where it matters: a retry of a doubtful far object, a sure near one.
  StepFeatures doubtful = Draw(&rng), sure = Draw(&rng);
  doubtful.retry = true, doubtful.confidence = 0.4, doubtful.distance_m = 6;
  sure.retry = false, sure.confidence = 1.0, sure.distance_m = 1;
  EXPECT_NEAR(m.P(doubtful), 1 / (1 + std::exp(-truth.Logit(doubtful))), 0.05);
  EXPECT_NEAR(m.P(sure), 1 / (1 + std::exp(-truth.Logit(sure))), 0.05);
}

// Sibling pairs carry no absolute level (the bias cancels) but do say which features the step
// that worked had: a model from pairs alone ranks a fresh attempt over a retry.
TEST(StepModel, PairsAloneRankTheStepsTheWayTheSiblingsWent) {
  std::mt19937_64 rng(11);
  std::vector<StepSuccessModel::Pair> pairs;
  for (int i = 0; i < 200; ++i) {
    auto better = Draw(&rng), worse = Draw(&rng);
    better.retry = false;
    worse.retry = true;
    pairs.push_back({better, worse});
  }
  StepSuccessModel::FitReport report;
  const auto m = StepSuccessModel::Fit({}, pairs, StepSuccessModel::FitOptions{}, &report);
  EXPECT_EQ(m.pairs(), 200);
  EXPECT_LT(m.weight("retry"), -2.0);
  EXPECT_NEAR(m.weight("bias"), 0.0, 1e-3);
  StepFeatures f = Draw(&rng);
  f.retry = false;
  StepFeatures r = f;
  r.retry = true;
  EXPECT_GT(m.P(f), m.P(r));
}

TEST(StepModel, AModelWithoutEvidenceSaysEvenOdds) {
  const auto m = StepSuccessModel::Fit({}, {}, StepSuccessModel::FitOptions{});
  EXPECT_TRUE(m.empty());
  EXPECT_DOUBLE_EQ(m.P(StepFeatures{}), 0.5);
}

TEST(StepModel, RoundTripsThroughItsProtoAndRejectsACorruptOne) {
  std::mt19937_64 rng(3);
  std::vector<StepSuccessModel::Example> examples;
  for (int i = 0; i < 300; ++i) {
    auto f = Draw(&rng);
    f.category = i % 2 ? "Mug" : "Egg";
    examples.push_back({f, !f.retry});
  }
  const auto m = StepSuccessModel::Fit(examples, {}, StepSuccessModel::FitOptions{});
  records::StepSuccessModel proto;
  m.ToProto(&proto);
  StepSuccessModel back;
  std::string error;
  ASSERT_TRUE(back.FromProto(proto, &error)) << error;
  for (int i = 0; i < 20; ++i) {
    const auto f = Draw(&rng);
    EXPECT_DOUBLE_EQ(back.P(f), m.P(f));
  }
  EXPECT_EQ(back.examples(), 300);

  auto bad = proto;
  bad.mutable_weights(1)->set_weight(std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(back.FromProto(bad, &error));
  EXPECT_NE(error.find(bad.weights(1).feature()), std::string::npos) << error;
  EXPECT_DOUBLE_EQ(back.P(examples[0].x), m.P(examples[0].x)) << "a rejected proto changes nothing";
  bad = proto;
  bad.set_format_version(2);
  EXPECT_FALSE(back.FromProto(bad, &error));
  EXPECT_NE(error.find("format_version"), std::string::npos);
  bad = proto;
  *bad.add_weights() = proto.weights(0);  // a duplicated feature
  EXPECT_FALSE(back.FromProto(bad, &error));
}

}  // namespace
}  // namespace mnemo::planning
