#include "dds/health_publisher.h"

#include <condition_variable>
#include <mutex>

#include <gtest/gtest.h>

#include "test_support.h"

namespace mnemo::dds {
namespace {

using namespace std::chrono_literals;

TEST(HealthPublisher, PublishesStateAndCountersThenStopping) {
  ParticipantOptions o;
  o.domain_id = test::TestDomain();
  std::string error;
  auto p = Participant::Create(o, &error);
  ASSERT_TRUE(p) << error;

  std::mutex m;
  std::condition_variable cv;
  std::vector<msg::Health> seen;
  auto reader = Reader<msg::HealthPubSubType>::Create(
      *p, topics::kHealth,
      [&](const msg::Health& h) {
        std::lock_guard<std::mutex> lock(m);
        seen.push_back(h);
        cv.notify_all();
      },
      &error);
  ASSERT_TRUE(reader) << error;

  Counters counters;
  counters.Add("frames_rejected", 3);
  auto health = HealthPublisher::Create(*p, "memory", "memory@test", &counters, 50ms, &error);
  ASSERT_TRUE(health) << error;
  health->SetState(msg::SERVICE_RUNNING);
  auto has = [&](msg::ServiceState s) {
    for (const auto& h : seen) {
      if (h.state() == s) return true;
    }
    return false;
  };
  {
    std::unique_lock<std::mutex> lock(m);
    ASSERT_TRUE(cv.wait_for(lock, 10s, [&] { return has(msg::SERVICE_RUNNING); }));
    const auto& h = seen.back();
    EXPECT_EQ(h.service(), "memory");
    EXPECT_EQ(h.instance(), "memory@test");
    ASSERT_EQ(h.counters().size(), 1u);
    EXPECT_EQ(h.counters()[0].name(), "frames_rejected");
    EXPECT_EQ(h.counters()[0].value(), 3);
  }
  health.reset();
  std::unique_lock<std::mutex> lock(m);
  EXPECT_TRUE(cv.wait_for(lock, 10s, [&] { return has(msg::SERVICE_STOPPING); }));
}

}  // namespace
}  // namespace mnemo::dds
