#include "core/domain_lease.h"

#include <gtest/gtest.h>

namespace mnemo {
namespace {

// 231-232: outside the range other tests lease from, so running tests cannot interfere.
TEST(DomainLease, ConcurrentLeasesDifferAndReleasedOnesComeBack) {
  std::string error;
  auto a = DomainLease::Acquire(231, 232, &error);
  ASSERT_TRUE(a) << error;
  auto b = DomainLease::Acquire(231, 232, &error);
  ASSERT_TRUE(b) << error;
  EXPECT_NE(a->domain_id(), b->domain_id());
  EXPECT_FALSE(DomainLease::Acquire(231, 232, &error));
  EXPECT_NE(error.find("no free DDS domain"), std::string::npos);
  const int freed = a->domain_id();
  a.reset();
  auto c = DomainLease::Acquire(231, 232, &error);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->domain_id(), freed);
}

}  // namespace
}  // namespace mnemo
