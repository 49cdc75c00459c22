#include "planning/miss_model.h"

#include <gtest/gtest.h>

#include "mnemo/records/perception.pb.h"

namespace mnemo::planning {
namespace {

// found / seen over the looks, the overall rate shrunk towards the prior, a furniture type's
// towards the overall: beds that hid 30 of 100 objects come out near 0.3, shelves that hid none
// of 100 near 0, and a type never looked at gets the overall rate.
TEST(MissModel, RatesAreFoundOverSeenShrunkTowardsTheOverallRate) {
  MissModel m;
  EXPECT_FALSE(m.Rate("Bed")) << "a rate before any look";
  for (int k = 0; k < 10; ++k) {
    m.ObserveLook("Bed", 10, 3);
    m.ObserveLook("Shelf", 10, 0);
  }
  const double overall = (30 + 4 * 0.05) / (200 + 4.0);
  EXPECT_NEAR(*m.Rate(""), overall, 1e-12);
  EXPECT_NEAR(*m.Rate("Sofa"), overall, 1e-12);
  EXPECT_NEAR(*m.Rate("Bed"), (30 + 8 * overall) / (100 + 8), 1e-12);
  EXPECT_NEAR(*m.Rate("Shelf"), 8 * overall / (100 + 8), 1e-12);
  EXPECT_EQ(m.looks(), 20);
}

TEST(MissModel, ALookThatFoundMoreThanWasSeenStaysARate) {
  MissModel m;
  m.ObserveLook("Bed", 0, 5);
  EXPECT_LE(*m.Rate("Bed"), 1.0);
  EXPECT_GE(*m.Rate("Bed"), 0.0);
}

TEST(MissModel, RoundTripsAndRejectsBadCountsNamingThem) {
  MissModel m({0.1, 2, 3});
  m.ObserveLook("Bed", 4, 1);
  m.ObserveLook("Desk", 6, 0);
  records::PerceptionModel proto;
  m.ToProto(&proto);
  MissModel back;
  std::string error;
  ASSERT_TRUE(back.FromProto(proto, &error)) << error;
  for (const char* t : {"", "Bed", "Desk", "Sofa"}) EXPECT_DOUBLE_EQ(*back.Rate(t), *m.Rate(t)) << t;

  auto bad = proto;
  bad.mutable_miss(1)->set_seen(-1);
  EXPECT_FALSE(back.FromProto(bad, &error));
  EXPECT_NE(error.find("Bed"), std::string::npos) << error;
  bad = proto;
  bad.set_format_version(7);
  EXPECT_FALSE(back.FromProto(bad, &error));
  EXPECT_NE(error.find("format version 7"), std::string::npos) << error;
  bad = proto;
  bad.set_miss_prior(1.5);
  EXPECT_FALSE(back.FromProto(bad, &error));
  EXPECT_NE(error.find("miss_prior"), std::string::npos) << error;
  EXPECT_DOUBLE_EQ(*back.Rate("Bed"), *m.Rate("Bed")) << "a rejected model must leave the last good one";
}

}  // namespace
}  // namespace mnemo::planning
