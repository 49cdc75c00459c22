// Runs the real transport benchmark briefly: both processes, every variant, JSON on stdout.
// Latency targets are the benchmark's business (see README); this checks that it runs, reports
// both profiles, and that the project profile loses nothing.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "dds/endpoint.h"
#include "dds_test_support.h"
#include "mnemo/msg/plain_framePubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "test_support.h"
#include "core/inbox.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

TEST(TransportBench, ReportsEveryVariantAndProjectProfileLosesNothing) {
  Subprocess::Options o;
  o.argv = {test::BinaryPath("mnemo"), "bench", "transport", "--seconds", "1", "--rate", "30", "--warmup", "5"};
  std::string error;
  auto p = Subprocess::Start(o, &error);
  ASSERT_TRUE(p) << error;
  ASSERT_EQ(p->Wait(120s).value_or(-1), 0);
  // stderr progress lines are merged in; the JSON object starts at the first "{" line.
  std::string json;
  bool in = false;
  for (const auto& l : p->Lines()) {
    if (l == "{") in = true;
    if (in) json += l + "\n";
  }
  const auto j = nlohmann::json::parse(json);
  EXPECT_EQ(j["benchmark"], "transport");
  ASSERT_EQ(j["variants"].size(), 6u);
  std::set<std::string> variants;
  for (const auto& r : j["variants"]) {
    variants.insert(r["variant"]);
    EXPECT_EQ(r["sent"], 30);
    EXPECT_GE(r["latency_ms"]["p50"].get<double>(), 0.0);
  }
  for (const char* v : {"project", "fastdds_defaults", "fastdds_defaults_unbounded", "loans", "iceoryx", "memcpy"}) {
    EXPECT_TRUE(variants.count(v)) << v;
  }
  EXPECT_EQ(j["variants"][0]["variant"], "project");
  EXPECT_EQ(j["variants"][0]["lost"], 0);
  EXPECT_EQ(j["variants"][0]["received"], 30);
}

// A reader slower than the writer's pool, across processes (data-sharing): the bench's loans
// publisher sends at 30 Hz while this reader holds its first frame until the writer has reused
// that slot (the frame's number changes under it; the pool is history 4 + 1). That frame is
// dropped and counted, never applied, and every frame applied after it is intact: its number at
// both ends of its colour bytes (the publisher marks them) is its own.
TEST(TransportBench, ALoanReaderSlowerThanThePoolDropsTheFrameOverwrittenUnderIt) {
  auto participant = test::TestParticipant("mnemo/slow-reader");
  constexpr dds::TopicSpec kLent{"mnemo/bench/frames_plain", "mnemo::msg::PlainFrame", dds::QosClass::kLoanedFrames};
  struct Seen {
    uint64_t seq;
    bool intact;
  };
  Inbox<Seen> applied;
  bool held = false;  // the listener thread's own, until the reader is gone
  uint64_t held_seq = 0;
  bool reused = false;
  std::string error;
  auto reader = dds::LoanReader<msg::PlainFramePubSubType, Seen>::Create(
      *participant, kLent,
      [&](const msg::PlainFrame& f, const dds::SampleMeta&) -> std::optional<Seen> {
        if (!held) {
          // The slowness under test: hold the first loan until the writer writes over it. There
          // is no event for that; the slot is looked at every millisecond, for at most 20 s.
          held = true;
          held_seq = f.seq();
          const auto deadline = std::chrono::steady_clock::now() + 20s;
          while (!reused && std::chrono::steady_clock::now() < deadline) {
            std::this_thread::sleep_for(1ms);
            std::atomic_signal_fence(std::memory_order_seq_cst);  // read the shared slot afresh
            reused = f.seq() != held_seq;
          }
        }
        // Lengths bounded before use: until is_sample_valid the bytes may be changing.
        const size_t n = std::min<size_t>(f.color_bytes(), f.color().size());
        uint64_t head = ~0ull, tail = ~0ull;
        if (n >= 16) {
          std::memcpy(&head, f.color().data(), 8);
          std::memcpy(&tail, f.color().data() + n - 8, 8);
        }
        return Seen{f.seq(), n == 640u * 480u * 3u && head == f.seq() && tail == f.seq()};
      },
      [&](Seen&& s) { applied.Push(s); }, &error);
  ASSERT_TRUE(reader) << error;
  Subprocess::Options o;
  o.argv = {test::BinaryPath("mnemo"), "bench", "transport-publisher", "--variant", "loans", "--domain",
            std::to_string(test::TestDomain()), "--seconds", "3", "--warmup", "0"};
  auto p = Subprocess::Start(o, &error);
  ASSERT_TRUE(p) << error;
  ASSERT_TRUE(p->WaitForLine("cpu_s ", 60s));
  ASSERT_TRUE(applied.WaitForCount(10, 10s));
  const int64_t overwritten = reader->overwritten();
  reader.reset();
  EXPECT_EQ(p->Wait(30s).value_or(-1), 0);
  EXPECT_TRUE(reused) << "the writer never reused the held frame's slot";
  EXPECT_GE(overwritten, 1);
  const auto seen = applied.Items();
  EXPECT_TRUE(std::none_of(seen.begin(), seen.end(), [&](const Seen& s) { return s.seq == held_seq; }))
      << "the frame overwritten while it was decoded was applied";
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](const Seen& s) { return s.intact; }));
}

TEST(TransportBench, BadSizeExitsNonZero) {
  Subprocess::Options o;
  o.argv = {test::BinaryPath("mnemo"), "bench", "transport", "--width", "4000"};
  std::string error;
  auto p = Subprocess::Start(o, &error);
  ASSERT_TRUE(p) << error;
  EXPECT_NE(p->Wait(30s).value_or(0), 0);
}

}  // namespace
}  // namespace mnemo
