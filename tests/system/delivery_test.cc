// A command written right after matching by a peer that exits as soon as it is acknowledged
// must reach its reader: 100 short-lived writers in a row, each Action executed by camera_source.
#include <cstdio>
#include <memory>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "core/inbox.h"
#include "dds/endpoint.h"
#include "dds_test_support.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

TEST(Delivery, ACommandWrittenThenExitedIsDeliveredHundredTimesInARow) {
  const std::string domain = std::to_string(test::TestDomain());
  auto camera = test::StartReady({"camera_source", "--domain", domain, "--set", "sim.backpressure=false"});
  ASSERT_TRUE(camera);
  auto p = test::TestParticipant("mnemo/delivery");
  ASSERT_TRUE(p);
  std::string error;
  Inbox<std::string> results;
  auto reader = dds::Reader<msg::ActionResultPubSubType>::Create(
      *p, dds::topics::kActionResults, [&](const msg::ActionResult& r) { results.Push(r.action_id()); }, &error);
  ASSERT_TRUE(reader && reader->WaitForMatched(1, 20s)) << error;
  const std::string helper = std::string(MNEMO_TEST_BUILD_DIR) + "/tests/send_action";
  // One writer at a time, as a script would run them (about a second each: most of it is the
  // helper's own discovery).
  int written = 0;
  std::vector<std::string> late;  // results that took longer than the pacing wait: slow, not lost
  constexpr int kRuns = 100;
  for (int k = 0; k < kRuns; ++k) {
    const std::string id = "cmd_" + std::to_string(k);
    Subprocess::Options o;
    o.argv = {helper, domain, "robot_0", id};
    auto proc = Subprocess::Start(o, &error);
    ASSERT_TRUE(proc) << error;
    written += proc->Wait(30s).value_or(-1) == 0;
    if (!results.WaitFor([&](const std::string& r) { return r == id; }, 5s)) late.push_back(id);
  }
  EXPECT_EQ(written, kRuns);
  // Lost means never: a result still on its way (a loaded machine) is given time to arrive.
  results.WaitForCount(kRuns, 30s);
  std::set<std::string> got;
  for (const auto& r : results.Items()) got.insert(r);
  std::vector<std::string> lost;
  for (int k = 0; k < kRuns; ++k)
    if (!got.count("cmd_" + std::to_string(k))) lost.push_back("cmd_" + std::to_string(k));
  EXPECT_TRUE(lost.empty()) << lost.size() << " acknowledged commands never reached camera_source, the first "
                            << lost.front();
  if (!late.empty()) std::printf("%zu results came after the 5 s pacing wait (first %s)\n", late.size(), late.front().c_str());
  EXPECT_EQ(camera->Stop(), 0);
}

}  // namespace
}  // namespace mnemo
