#include "core/counters.h"

#include <thread>

#include <gtest/gtest.h>

namespace mnemo {
namespace {

TEST(Counters, ReferencesStayValidAndSnapshotKeepsOrder) {
  Counters c;
  auto& a = c.Get("frames_received");
  for (int i = 0; i < 100; ++i) c.Get("other_" + std::to_string(i));  // grows the container
  a += 5;
  c.Add("frames_received");
  const auto snap = c.Snapshot();
  ASSERT_EQ(snap.size(), 101u);
  EXPECT_EQ(snap[0].first, "frames_received");
  EXPECT_EQ(snap[0].second, 6);
}

TEST(Counters, ConcurrentAddsAreNotLost) {
  Counters c;
  auto work = [&] {
    for (int i = 0; i < 10000; ++i) c.Add("n");
  };
  std::thread t1(work), t2(work);
  t1.join();
  t2.join();
  EXPECT_EQ(c.Get("n").load(), 20000);
}

}  // namespace
}  // namespace mnemo
