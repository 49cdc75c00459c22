#include "bench_iceoryx.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>
#include <vector>

#include "iceoryx_hoofs/posix_wrapper/posix_access_rights.hpp"
#include "iceoryx_posh/iceoryx_posh_config.hpp"
#include "iceoryx_posh/popo/untyped_publisher.hpp"
#include "iceoryx_posh/popo/untyped_subscriber.hpp"
#include "iceoryx_posh/popo/wait_set.hpp"
#include "iceoryx_posh/roudi/iceoryx_roudi_app.hpp"
#include "iceoryx_posh/runtime/posh_runtime.hpp"

#include "bench_util.h"
#include "core/shutdown.h"

namespace mnemo::tools::iceoryx_bench {
namespace {

using Clock = std::chrono::system_clock;

// What precedes the frame bytes in a chunk. Plain, 8-aligned.
struct Header {
  int64_t stamp_ns;  // system clock at publish, ns since the epoch (one host: one clock)
  uint64_t seq;
  uint32_t bytes;
  uint32_t reserved;
};

constexpr char kService[] = "mnemo";
constexpr char kInstance[] = "bench";
constexpr char kEvent[] = "frames";
// Chunks in the frame pool: the subscriber's queue, the publisher's one in hand, and slack.
constexpr uint32_t kFrameChunks = 16;
constexpr uint64_t kQueue = 4;  // as the project's frame history: 4 frames of slack

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

}  // namespace

int RunRouDi(const FrameShape& shape) {
  iox::RouDiConfig_t config;
  iox::mepoo::MePooConfig mepoo;
  // Small chunks for iceoryx's own introspection topics, and the frame pool. A chunk carries
  // iceoryx's chunk header (about 40 bytes) before the user payload.
  mepoo.addMemPool({128, 1000});
  mepoo.addMemPool({16384, 64});
  mepoo.addMemPool({static_cast<uint32_t>(sizeof(Header) + shape.bytes + 1024), kFrameChunks});
  const auto group = iox::posix::PosixGroup::getGroupOfCurrentProcess().getName();
  config.m_sharedMemorySegments.push_back({group, group, mepoo});
  iox::config::CmdLineArgs_t args;
  args.logLevel = iox::log::LogLevel::kWarn;
  iox::roudi::IceOryxRouDiApp roudi(args, config);
  std::printf("mnemo-ready transport-roudi\n");
  std::fflush(stdout);
  return roudi.run();  // returns on SIGTERM/SIGINT, which it handles itself
}

int RunPublisher(const FrameShape& shape) {
  iox::runtime::PoshRuntime::initRuntime("mnemo-bench-publisher");
  iox::popo::PublisherOptions options;
  options.subscriberTooSlowPolicy = iox::popo::ConsumerTooSlowPolicy::DISCARD_OLDEST_DATA;
  iox::popo::UntypedPublisher publisher({kService, kInstance, kEvent}, options);
  // The camera's image, made once: each frame is copied into its chunk before it is stamped, as
  // the DDS variants fill their sample before stamping it.
  std::vector<uint8_t> image(shape.bytes);
  for (size_t i = 0; i < image.size(); ++i) image[i] = FramePattern(i);
  // iceoryx 2.0 has no matched event on the publisher side: poll, bounded.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!publisher.hasSubscribers()) {
    if (std::chrono::steady_clock::now() > deadline || ShutdownRequested()) {
      std::fprintf(stderr, "transport-iceoryx-publisher: no subscriber within 20 s\n");
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const double cpu0 = SelfCpuSeconds();
  const int total = shape.warmup + shape.frames;
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / shape.rate_hz));
  auto next = std::chrono::steady_clock::now();
  int sent = 0;
  for (int i = 0; i < total && !ShutdownRequested(); ++i) {
    std::this_thread::sleep_until(next);  // the camera's frame clock
    next += period;
    auto chunk = publisher.loan(static_cast<uint32_t>(sizeof(Header) + shape.bytes), alignof(Header));
    if (chunk.has_error()) continue;
    auto* h = static_cast<Header*>(chunk.value());
    std::memcpy(h + 1, image.data(), image.size());
    MarkFrame(reinterpret_cast<uint8_t*>(h + 1), image.size(), static_cast<uint64_t>(i));
    h->seq = static_cast<uint64_t>(i);
    h->bytes = shape.bytes;
    h->stamp_ns = NowNs();
    publisher.publish(chunk.value());
    ++sent;
  }
  std::printf("sent %d\ncpu_s %.6f\n", sent - shape.warmup, SelfCpuSeconds() - cpu0);
  std::fflush(stdout);
  return sent == total ? 0 : 1;
}

int RunSubscriber(const FrameShape& shape) {
  iox::runtime::PoshRuntime::initRuntime("mnemo-bench-subscriber");
  iox::popo::SubscriberOptions options;
  options.queueCapacity = kQueue;
  iox::popo::UntypedSubscriber subscriber({kService, kInstance, kEvent}, options);
  iox::popo::WaitSet<> waitset;
  if (waitset.attachState(subscriber, iox::popo::SubscriberState::HAS_DATA).has_error()) {
    std::fprintf(stderr, "transport-iceoryx-subscriber: could not attach to a wait set\n");
    return 1;
  }
  std::printf("mnemo-ready transport-iceoryx-subscriber\n");
  std::fflush(stdout);
  std::vector<double> latency_ms, warmup_ms;
  std::vector<uint64_t> seqs;
  int corrupt = 0;
  const int total = shape.warmup + shape.frames;
  const double cpu0 = SelfCpuSeconds();
  auto last = std::chrono::steady_clock::now();
  while (static_cast<int>(latency_ms.size() + warmup_ms.size()) < total && !ShutdownRequested()) {
    waitset.timedWait(iox::units::Duration::fromMilliseconds(100));
    for (;;) {
      auto taken = subscriber.take();
      if (taken.has_error()) break;
      const auto* h = static_cast<const Header*>(taken.value());
      const double ms = (NowNs() - h->stamp_ns) / 1e6;
      // Decoded in place: the header, and the frame's number at both ends of its bytes.
      const auto* bytes = reinterpret_cast<const uint8_t*>(h + 1);
      if (h->bytes != shape.bytes || !FrameIntact(bytes, shape.bytes, h->seq)) ++corrupt;
      if (h->seq < static_cast<uint64_t>(shape.warmup)) {
        warmup_ms.push_back(ms);
      } else {
        latency_ms.push_back(ms);
        seqs.push_back(h->seq);
      }
      subscriber.release(taken.value());
      last = std::chrono::steady_clock::now();
    }
    if (std::chrono::steady_clock::now() - last > std::chrono::seconds(10)) break;
  }
  const double cpu = SelfCpuSeconds() - cpu0;
  std::sort(seqs.begin(), seqs.end());
  const auto unique = std::unique(seqs.begin(), seqs.end()) - seqs.begin();
  nlohmann::json r = {
      {"received", unique},
      {"latency_ms", Summary(latency_ms)},
      {"warmup",
       {{"frames", shape.warmup},
        {"received", warmup_ms.size()},
        {"latency_ms_max", warmup_ms.empty() ? 0.0 : *std::max_element(warmup_ms.begin(), warmup_ms.end())}}},
      {"cpu_s", cpu},
      {"corrupt", corrupt},
  };
  std::printf("result %s\n", r.dump().c_str());
  std::fflush(stdout);
  waitset.detachState(subscriber, iox::popo::SubscriberState::HAS_DATA);
  return 0;
}

}  // namespace mnemo::tools::iceoryx_bench
