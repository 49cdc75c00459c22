#pragma once
// The iceoryx floor of `mnemo bench transport`: the same frame bytes at the same rate through
// Debian's iceoryx 2.0 (shared-memory chunks lent by the publisher and read in place by the
// subscriber, no serialization). Three processes, all children of the bench: RouDi (iceoryx's
// broker, with a mempool sized for one frame), the subscriber and the publisher. The bench itself
// never joins iceoryx: RouDi terminates the processes registered with it when it shuts down.
//
// iceoryx 2.0 names its shared memory after nothing but the user: one RouDi per host at a time.
// Two iceoryx runs at once fail: the second's processes meet the first's RouDi, and its subscriber
// is refused ("an application with the name ... is still running"), which the bench reports.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace mnemo::tools::iceoryx_bench {

struct FrameShape {
  uint32_t bytes = 0;   ///< payload after the header: width*height*5 (rgb8 + 16-bit depth)
  double rate_hz = 30;  ///< publisher's frame clock
  int frames = 0;       ///< measured frames
  int warmup = 0;       ///< frames sent first and left out
};

/// RouDi with one mempool of frame-sized chunks; runs until SIGTERM/SIGINT. Exit status.
int RunRouDi(const FrameShape& shape);
/// Publishes warmup + frames frames once a subscriber is connected; prints "sent N" and
/// "cpu_s S". Exit status.
int RunPublisher(const FrameShape& shape);
/// Receives until warmup + frames arrived or 10 s passed without one; prints "result <json>":
/// received, latency_ms {p50, p99, max, mean}, warmup, cpu_s, corrupt. Exit status.
int RunSubscriber(const FrameShape& shape);

}  // namespace mnemo::tools::iceoryx_bench
