#include "bench_transport.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <numeric>
#include <thread>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_iceoryx.h"
#include "bench_util.h"
#include "core/domain_lease.h"
#include "core/paths.h"
#include "core/shutdown.h"
#include "core/subprocess.h"
#include "dds/convert.h"
#include "dds/endpoint.h"
#include "mnemo/msg/plain_framePubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"

namespace mnemo::tools {
namespace {

using Clock = std::chrono::system_clock;

struct Options {
  int width = 640;
  int height = 480;
  double rate_hz = 30.0;
  double seconds = 10.0;
  // Frames sent first and left out of the latency figures: the first write into each slot of a
  // writer's data-sharing pool page-faults ~2 MB of fresh shared memory (measured: ~5 ms per
  // slot, depth+1 slots), a one-off start-up cost, not the steady state a camera lives in.
  int warmup = 10;
  std::vector<std::string> variants{"project", "fastdds_defaults", "fastdds_defaults_unbounded", "loans", "iceoryx", "memcpy"};
};

// A variant is a transport + QoS set-up under test. All stay on this host (loopback UDP + SHM)
// so that the benchmark sends nothing to the network; "defaults" means Fast DDS's default QoS
// and transport sizes for the endpoints.
enum class Path {
  kBounded,    // the real Frame type, written and taken by copy
  kUnbounded,  // the same bytes in an unbounded type
  kLoans,      // PlainFrame, lent by the writer and taken by loan: written once, read in place
  kIceoryx,    // Debian's iceoryx: the same bytes in a shared-memory chunk (the floor)
  kMemcpy,     // one in-process copy of the frame's bytes (the copy floor)
};

struct Variant {
  std::string name;
  Path path;
  bool project_qos;  // QoS from mnemo_profiles.xml (else Fast DDS defaults)
  std::string description;
  bool secured = false;  // DDS-Security on, from $MNEMO_SECURITY_KEYSTORE (`mnemo --security DIR`)
};

bool FindVariant(const std::string& name, Variant* v) {
  static const Variant kVariants[] = {
      {"project", Path::kBounded, true,
       "mnemo/camera/frames, bounded unkeyed Frame, mnemo.frames.* profile (data-sharing)"},
      {"fastdds_defaults", Path::kBounded, false, "same topic and type, Fast DDS default QoS"},
      {"fastdds_defaults_unbounded", Path::kUnbounded, false,
       "same bytes in an unbounded type (CompressedFrame), Fast DDS default QoS: fragmented over SHM/UDP"},
      {"project_secured", Path::kBounded, true,
       "as project, with DDS-Security (PKI-DH, permissions, AES-GCM payload encryption) from `mnemo --security DIR`",
       true},
      {"loans", Path::kLoans, true,
       "PlainFrame (fixed arrays), mnemo.loaned_frames.* profile (best effort, data-sharing): the writer lends a "
       "sample of its pool (loan_sample), the camera fills it, the reader takes it by loan and reads it in place"},
      {"iceoryx", Path::kIceoryx, false,
       "Debian's iceoryx 2.0.3: the same bytes in a chunk the publisher lends and the subscriber reads in place "
       "(no DDS, no serialization): the floor"},
      {"memcpy", Path::kMemcpy, false, "one in-process memcpy of the frame's bytes: the copy floor"},
  };
  for (const auto& k : kVariants) {
    if (k.name == name) {
      *v = k;
      return true;
    }
  }
  return false;
}

dds::ParticipantOptions MakeParticipantOptions(const Variant& v, int domain, const std::string& name) {
  dds::ParticipantOptions po;
  // The secured variant plays the real writer and reader of raw frames; the others stay plain
  // even when the keystore variable is set, so that one run compares both.
  po.security_from_env = v.secured;
  po.security_identity = name == "mnemo/bench-publisher" ? "camera_source" : "memory";
  po.domain_id = domain;
  po.profile = "mnemo.participant.local";
  po.use_qos_profiles = v.project_qos;
  po.name = name;
  return po;
}

// The unbounded baseline carries the same bytes in CompressedFrame, on its own topic (a topic has
// one type).
constexpr dds::TopicSpec kUnboundedFrames{"mnemo/bench/frames_unbounded", "mnemo::msg::CompressedFrame",
                                          dds::QosClass::kFrames};

// The plain type on its own topic, with the lent frames' QoS class (data-sharing, best effort).
constexpr dds::TopicSpec kPlainFrames{"mnemo/bench/frames_plain", "mnemo::msg::PlainFrame", dds::QosClass::kLoanedFrames};

template <class PST>
constexpr bool kPlain = std::is_same_v<PST, msg::PlainFramePubSubType>;

template <class PST>
const dds::TopicSpec& FrameTopic() {
  if constexpr (std::is_same_v<PST, msg::FramePubSubType>) {
    return dds::topics::kFrames;
  } else if constexpr (kPlain<PST>) {
    return kPlainFrames;
  } else {
    return kUnboundedFrames;
  }
}

size_t FrameBytes(const Options& o) { return static_cast<size_t>(o.width) * o.height * 5; }

// Fills a frame with a deterministic colour gradient and depth ramp (content does not matter for
// transport, but all-zero pages could be deduplicated or compressed somewhere on the way).
msg::CameraIntrinsics Intrinsics(const Options& o) {
  msg::CameraIntrinsics k;
  k.width(o.width);
  k.height(o.height);
  k.fx(525.0 * o.width / 640.0);
  k.fy(525.0 * o.width / 640.0);
  k.cx(o.width / 2.0);
  k.cy(o.height / 2.0);
  k.depth_scale(0.001);
  return k;
}

// The camera's image as the bytes of a frame: colour then depth, made once.
struct Image {
  std::vector<uint8_t> color, depth;
};

Image MakeImage(const Options& o) {
  Image im;
  im.color.resize(static_cast<size_t>(o.width) * o.height * 3);
  for (size_t i = 0; i < im.color.size(); ++i) im.color[i] = FramePattern(i);
  im.depth.resize(static_cast<size_t>(o.width) * o.height * 2);
  for (size_t i = 0; i < im.depth.size(); i += 2) {
    const uint16_t mm = static_cast<uint16_t>(500 + (i / 2) % 4000);
    im.depth[i] = static_cast<uint8_t>(mm & 0xff);
    im.depth[i + 1] = static_cast<uint8_t>(mm >> 8);
  }
  return im;
}

// Fills a lent PlainFrame: every field a reader reads, since a lent slot holds an older sample.
void FillPlain(msg::PlainFrame& f, const Options& o, const Image& im, uint64_t seq) {
  f.intrinsics(Intrinsics(o));
  f.robot_id().fill(0);
  std::memcpy(f.robot_id().data(), "bench", 5);
  f.episode_id().fill(0);
  f.color_bytes(static_cast<uint32_t>(im.color.size()));
  f.depth_bytes(static_cast<uint32_t>(im.depth.size()));
  f.mask_bytes(0);
  f.detection_count(0);
  std::memcpy(f.color().data(), im.color.data(), im.color.size());
  std::memcpy(f.depth().data(), im.depth.data(), im.depth.size());
  MarkFrame(f.color().data(), im.color.size(), seq);
  f.seq(seq);
}

template <class F>
void FillFrame(F& f, const Options& o) {
  f.intrinsics(Intrinsics(o));
  f.robot_id("bench");
  Image im = MakeImage(o);
  f.color() = std::move(im.color);
  f.depth() = std::move(im.depth);
}

template <class PST>
int PublishFrames(const Variant& v, int domain, const Options& o) {
  std::string error;
  auto participant = dds::Participant::Create(MakeParticipantOptions(v, domain, "mnemo/bench-publisher"), &error);
  if (!participant) {
    std::fprintf(stderr, "transport-publisher: %s\n", error.c_str());
    return 1;
  }
  int rc = 0;
  {
    auto writer = dds::Writer<PST>::Create(*participant, FrameTopic<PST>(), &error);
    if (!writer) {
      std::fprintf(stderr, "transport-publisher: %s\n", error.c_str());
      return 1;
    }
    // A plain frame is 2.16 MB: on the heap, never on the stack.
    auto frame = std::make_unique<typename PST::type>();
    const Image image = MakeImage(o);
    if constexpr (!kPlain<PST>) FillFrame(*frame, o);
    std::printf("mnemo-ready transport-publisher\n");
    std::fflush(stdout);
    if (!writer->WaitForMatched(1, std::chrono::seconds(20))) {
      std::fprintf(stderr, "transport-publisher: no reader matched within 20 s\n");
      return 1;
    }
    const int frames = o.warmup + static_cast<int>(o.seconds * o.rate_hz + 0.5);
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / o.rate_hz));
    auto next = std::chrono::steady_clock::now();
    int sent = 0;
    std::string why;
    const double cpu0 = SelfCpuSeconds();
    for (int i = 0; i < frames && !ShutdownRequested(); ++i) {
      std::this_thread::sleep_until(next);  // the camera's frame clock, not a wait for an event
      next += period;
      if constexpr (kPlain<PST>) {
        // The camera writes its image straight into the lent sample (here a copy of a made
        // image; a renderer or driver would write it there), then it is stamped and published.
        auto loan = writer->Borrow(&why);
        if (!loan) {
          std::fprintf(stderr, "transport-publisher: frame %d: %s\n", i, why.c_str());
          continue;
        }
        FillPlain(*loan, o, image, static_cast<uint64_t>(i));
        loan->stamp(dds::NowTime());
        if (writer->Publish(std::move(loan))) ++sent;
      } else {
        frame->seq(static_cast<uint64_t>(i));
        frame->stamp(dds::NowTime());
        if (writer->Write(*frame)) ++sent;
      }
    }
    const double cpu = SelfCpuSeconds() - cpu0;
    writer->WaitForAcknowledgments(std::chrono::seconds(5));
    std::printf("sent %d\ncpu_s %.6f\n", sent - o.warmup, cpu);
    std::fflush(stdout);
    // Stay until the bench's reader has gone: a best-effort reader acknowledges nothing, and on
    // data-sharing a sample not yet taken is dropped with its writer's pool.
    writer->WaitForMatchedAtMost(0, std::chrono::seconds(10));
    if (sent != frames) rc = 1;
  }
  return rc;
}

struct Received {
  std::mutex mutex;
  std::vector<double> latency_ms;         // measured frames
  std::vector<double> warmup_latency_ms;  // the first `warmup` frames
  std::vector<uint64_t> seqs;             // measured frames
  int corrupt = 0;                        // frames whose bytes were not the camera's

  void Add(double ms, uint64_t seq, bool intact, int warmup) {
    std::lock_guard<std::mutex> lock(mutex);
    if (!intact) ++corrupt;
    if (seq < static_cast<uint64_t>(warmup)) {
      warmup_latency_ms.push_back(ms);
      return;
    }
    latency_ms.push_back(ms);
    seqs.push_back(seq);
  }
};

// What one variant measured, whatever carried the frames.
struct Measured {
  int sent = 0;
  size_t received = 0;
  nlohmann::json latency_ms;
  nlohmann::json warmup;
  double publisher_cpu_s = 0;  // over the publishing loop
  double receiver_cpu_s = 0;   // the receiving process, over the same time
  int corrupt = 0;
  std::vector<uint64_t> missing;  // the first lost frames' numbers (the DDS variants)
  int64_t reader_lost = 0;        // what the DDS reader itself counted lost (lost, rejected, overwritten)
};

nlohmann::json Report(const Variant& v, const Options& o, const Measured& m) {
  const int frames = m.sent + o.warmup;
  const double wall_s = frames / o.rate_hz;
  auto per_frame_ms = [&](double cpu_s) { return frames > 0 ? cpu_s * 1000.0 / frames : 0.0; };
  return {
      {"variant", v.name},
      {"description", v.description},
      {"sent", m.sent},
      {"received", m.received},
      {"lost", m.sent - static_cast<int>(m.received)},
      {"lost_first", m.missing},
      {"reader_lost", m.reader_lost},
      {"corrupt", m.corrupt},
      {"latency_ms", m.latency_ms},
      {"warmup", m.warmup},
      // CPU per frame, warm-up included; percent of one core at the frame rate.
      {"cpu_ms_per_frame", {{"publisher", per_frame_ms(m.publisher_cpu_s)}, {"receiver", per_frame_ms(m.receiver_cpu_s)}}},
      {"cpu_percent",
       {{"publisher", 100.0 * m.publisher_cpu_s / wall_s}, {"receiver", 100.0 * m.receiver_cpu_s / wall_s}}},
  };
}

Measured FromReceived(Received& rx, int sent, const Options& o) {
  std::lock_guard<std::mutex> lock(rx.mutex);
  Measured m;
  m.sent = sent;
  std::vector<uint64_t> seqs = rx.seqs;
  std::sort(seqs.begin(), seqs.end());
  seqs.erase(std::unique(seqs.begin(), seqs.end()), seqs.end());
  m.received = seqs.size();
  // The first lost frames by number: a loss at the start is a matching race, one in the middle
  // a slow reader or an overwritten slot.
  for (uint64_t k = static_cast<uint64_t>(o.warmup), j = 0; k < static_cast<uint64_t>(o.warmup + sent) && m.missing.size() < 10; ++k) {
    while (j < seqs.size() && seqs[j] < k) ++j;
    if (j == seqs.size() || seqs[j] != k) m.missing.push_back(k);
  }
  nlohmann::json lat = Summary(rx.latency_ms);
  lat.erase("n");
  m.latency_ms = lat;
  m.warmup = {{"frames", o.warmup},
              {"received", rx.warmup_latency_ms.size()},
              {"latency_ms_max", rx.warmup_latency_ms.empty()
                                     ? 0.0
                                     : *std::max_element(rx.warmup_latency_ms.begin(), rx.warmup_latency_ms.end())}};
  m.corrupt = rx.corrupt;
  return m;
}

// The figure a line "<key> <value>" of a child's output gives; nullopt when it printed none.
std::optional<std::string> LineValue(const Subprocess& child, const std::string& key) {
  std::optional<std::string> value;
  for (const auto& line : child.Lines()) {
    if (line.rfind(key + " ", 0) == 0) value = line.substr(key.size() + 1);
  }
  return value;
}

std::string Tail(const Subprocess& child) {
  std::string tail;
  for (const auto& l : child.Lines()) tail += "\n  " + l;
  return tail;
}

// Runs a child to its end within `budget`; false with `error` when it failed or overran.
bool Finish(Subprocess& child, const std::string& what, std::chrono::milliseconds budget, std::string* error) {
  auto status = child.Wait(budget);
  if (!status) {
    child.Stop();
    *error = what + " did not finish in time" + Tail(child);
    return false;
  }
  if (*status != 0) {
    *error = what + " failed (exit " + std::to_string(*status) + "):" + Tail(child);
    return false;
  }
  return true;
}

std::chrono::milliseconds Budget(const Options& o) {
  return std::chrono::milliseconds(static_cast<int64_t>(o.seconds * 1000) + 40000);
}

// The DDS variants' receiving process (`bench transport-receiver`): one participant and its
// reader, as in a service. The receiver ran in the bench's own process before, after the earlier
// variants' participants there: after `project` and `fastdds_defaults` the loans' p99 read
// 1.01-1.04 ms in every full run of 2026-12-25, and 0.21-0.28 ms with loans alone or after one
// other variant; what the earlier participants leave in a process is not isolated, and a
// service never has it. It stops once it has every frame the publisher sends, or when its stdin
// closes (frames were lost), and prints what it measured as one line "received {json}".
template <class PST>
int ReceiveFrames(const Variant& v, int domain, const Options& o) {
  std::string error;
  auto participant = dds::Participant::Create(MakeParticipantOptions(v, domain, "mnemo/bench-receiver"), &error);
  if (!participant) {
    std::fprintf(stderr, "transport-receiver: %s\n", error.c_str());
    return 1;
  }
  Received rx;
  auto latency_of = [](const msg::Time& stamp) {
    return std::chrono::duration<double, std::milli>(Clock::now() - dds::FromMsgTime(stamp)).count();
  };
  std::unique_ptr<dds::ReaderBase> reader;
  if constexpr (kPlain<PST>) {
    // Decoded in place, while the loan is held: the stamp, and the frame's number at both ends
    // of its colour bytes (a stale or overwritten slot would show there).
    struct Seen {
      double ms;
      uint64_t seq;
      bool intact;
    };
    const size_t color = static_cast<size_t>(o.width) * o.height * 3;
    reader = dds::LoanReader<PST, Seen>::Create(
        *participant, FrameTopic<PST>(),
        [&, color](const msg::PlainFrame& f, const dds::SampleMeta&) -> std::optional<Seen> {
          const bool intact = f.color_bytes() == color && FrameIntact(f.color().data(), color, f.seq());
          return Seen{latency_of(f.stamp()), f.seq(), intact};
        },
        [&](Seen&& s) { rx.Add(s.ms, s.seq, s.intact, o.warmup); }, &error);
  } else {
    reader = dds::Reader<PST>::Create(
        *participant, FrameTopic<PST>(),
        [&](const typename PST::type& f) { rx.Add(latency_of(f.stamp()), f.seq(), true, o.warmup); }, &error);
  }
  if (!reader) {
    std::fprintf(stderr, "transport-receiver: %s\n", error.c_str());
    return 1;
  }
  // The bench closes stdin when the publisher is done and the drain is over.
  std::thread([] {
    while (std::getc(stdin) != EOF) {
    }
    RequestShutdown();
  }).detach();
  const double cpu0 = SelfCpuSeconds();
  std::printf("mnemo-ready transport-receiver\n");
  std::fflush(stdout);
  const int64_t total = o.warmup + static_cast<int64_t>(o.seconds * o.rate_hz + 0.5);  // as the publisher sends
  while (reader->received() < total && !WaitForShutdown(std::chrono::milliseconds(10))) {
  }
  const double cpu = SelfCpuSeconds() - cpu0;
  const int64_t reader_lost = reader->lost();
  reader.reset();
  std::lock_guard<std::mutex> lock(rx.mutex);
  const nlohmann::json out = {{"latency_ms", rx.latency_ms}, {"warmup_latency_ms", rx.warmup_latency_ms}, {"seqs", rx.seqs},
                              {"corrupt", rx.corrupt},       {"reader_lost", reader_lost},           {"cpu_s", cpu}};
  std::printf("received %s\n", out.dump().c_str());
  std::fflush(stdout);
  return 0;
}

// A type passed as a value (C++17 has no std::type_identity).
template <class T>
struct TypeTag {
  using type = T;
};

// One DDS variant: the receiving and the publishing process, each on its own, on a domain of
// their own.
bool RunDds(const Variant& v, const Options& o, Measured* m, std::string* error) {
  auto lease = DomainLease::Acquire(error);
  if (!lease) return false;
  auto argv = [&](const char* role) {
    return std::vector<std::string>{paths::ExecutablePath(), "bench", role, "--variant", v.name, "--domain",
                                    std::to_string(lease->domain_id()), "--width", std::to_string(o.width), "--height",
                                    std::to_string(o.height), "--rate", std::to_string(o.rate_hz), "--seconds",
                                    std::to_string(o.seconds), "--warmup", std::to_string(o.warmup)};
  };
  Subprocess::Options ro;
  ro.argv = argv("transport-receiver");
  ro.pipe_stdin = true;
  auto receiver = Subprocess::Start(ro, error);
  if (!receiver) return false;
  if (!receiver->WaitForLine("mnemo-ready transport-receiver", std::chrono::seconds(20))) {
    receiver->Stop();
    *error = v.name + ": the receiver did not start" + Tail(*receiver);
    return false;
  }
  Subprocess::Options so;
  so.argv = argv("transport-publisher");
  auto child = Subprocess::Start(so, error);
  if (!child) return false;
  // The publisher prints its figures when done, then waits for the reader to go.
  if (!child->WaitForLine("cpu_s ", Budget(o))) {
    child->Stop();
    *error = v.name + ": publisher did not finish" + Tail(*child);
    return false;
  }
  const auto sent = LineValue(*child, "sent");
  const auto cpu = LineValue(*child, "cpu_s");
  if (!sent || !cpu) {
    *error = v.name + ": publisher reported no count" + Tail(*child);
    return false;
  }
  // The receiver stops by itself once it has every frame; frames still on their way through its
  // listener get 2 s, then it is told to stop (what it misses is lost).
  if (!receiver->Wait(std::chrono::seconds(2))) receiver->CloseStdin();
  if (!Finish(*receiver, v.name + ": receiver", std::chrono::seconds(20), error)) return false;
  const auto line = LineValue(*receiver, "received");
  if (!line) {
    *error = v.name + ": the receiver reported nothing" + Tail(*receiver);
    return false;
  }
  if (!Finish(*child, v.name + ": publisher", std::chrono::seconds(20), error)) return false;
  const auto r = nlohmann::json::parse(*line, nullptr, false);
  if (r.is_discarded()) {
    *error = v.name + ": the receiver's report is not JSON";
    return false;
  }
  Received rx;
  rx.latency_ms = r["latency_ms"].get<std::vector<double>>();
  rx.warmup_latency_ms = r["warmup_latency_ms"].get<std::vector<double>>();
  rx.seqs = r["seqs"].get<std::vector<uint64_t>>();
  rx.corrupt = r["corrupt"].get<int>();
  *m = FromReceived(rx, std::stoi(*sent), o);
  m->reader_lost = r["reader_lost"].get<int64_t>();
  m->publisher_cpu_s = std::stod(*cpu);
  m->receiver_cpu_s = r["cpu_s"].get<double>();
  return true;
}

iceoryx_bench::FrameShape ShapeOf(const Options& o) {
  iceoryx_bench::FrameShape shape;
  shape.bytes = static_cast<uint32_t>(FrameBytes(o));
  shape.rate_hz = o.rate_hz;
  shape.frames = static_cast<int>(o.seconds * o.rate_hz + 0.5);
  shape.warmup = o.warmup;
  return shape;
}

std::vector<std::string> IceoryxArgv(const char* role, const iceoryx_bench::FrameShape& shape) {
  return {paths::ExecutablePath(), "bench", "transport-iceoryx", "--role", role, "--bytes", std::to_string(shape.bytes),
          "--rate", std::to_string(shape.rate_hz), "--frames", std::to_string(shape.frames), "--warmup",
          std::to_string(shape.warmup)};
}

// Starts one iceoryx child; with `ready`, waits for that line (nullptr and `error` if it does not come).
std::unique_ptr<Subprocess> StartIceoryx(const char* role, const iceoryx_bench::FrameShape& shape, const char* ready,
                                         const std::string& hint, std::string* error) {
  Subprocess::Options so;
  so.argv = IceoryxArgv(role, shape);
  auto child = Subprocess::Start(so, error);
  if (child && ready && !child->WaitForLine(ready, std::chrono::seconds(20))) {
    *error = std::string("iceoryx: ") + role + " did not start" + hint + Tail(*child);
    return nullptr;
  }
  return child;
}

// RouDi, then the subscriber, then the publisher: three children (see bench_iceoryx.h for why
// the bench itself stays out of iceoryx).
bool RunIceoryx(const Variant& v, const Options& o, Measured* m, std::string* error) {
  const auto shape = ShapeOf(o);
  auto roudi = StartIceoryx("roudi", shape, "mnemo-ready transport-roudi", " (another iceoryx RouDi on this host?)", error);
  if (!roudi) return false;
  auto sub = StartIceoryx("subscriber", shape, "mnemo-ready transport-iceoryx-subscriber", " (another iceoryx run on this host?)", error);
  if (!sub) return false;
  auto pub = StartIceoryx("publisher", shape, nullptr, "", error);
  if (!pub) return false;
  const bool ok = Finish(*pub, v.name + ": publisher", Budget(o), error) &&
                  Finish(*sub, v.name + ": subscriber", std::chrono::seconds(30), error);
  roudi->Stop();
  if (!ok) return false;
  const auto sent = LineValue(*pub, "sent");
  const auto cpu = LineValue(*pub, "cpu_s");
  const auto result = LineValue(*sub, "result");
  if (!sent || !cpu || !result) {
    *error = v.name + ": no figures" + Tail(*pub) + Tail(*sub);
    return false;
  }
  const auto r = nlohmann::json::parse(*result, nullptr, false);
  if (r.is_discarded()) {
    *error = v.name + ": subscriber's result is not JSON: " + *result;
    return false;
  }
  m->sent = std::stoi(*sent);
  m->received = r.value("received", size_t{0});
  m->latency_ms = r["latency_ms"];
  m->latency_ms.erase("n");
  m->warmup = r["warmup"];
  m->corrupt = r.value("corrupt", 0);
  m->publisher_cpu_s = std::stod(*cpu);
  m->receiver_cpu_s = r.value("cpu_s", 0.0);
  return true;
}

// One memcpy of the frame's bytes per frame, at the frame rate, in this process: what a single
// copy costs when the cache is as cold as 33 ms between frames leaves it.
void RunMemcpy(const Options& o, Measured* m) {
  const Image im = MakeImage(o);
  std::vector<uint8_t> src(im.color);
  src.insert(src.end(), im.depth.begin(), im.depth.end());
  std::vector<uint8_t> dst(src.size());
  Received rx;
  const int frames = o.warmup + static_cast<int>(o.seconds * o.rate_hz + 0.5);
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / o.rate_hz));
  auto next = std::chrono::steady_clock::now();
  double copy_s = 0;
  for (int i = 0; i < frames && !ShutdownRequested(); ++i) {
    std::this_thread::sleep_until(next);
    next += period;
    const auto t0 = std::chrono::steady_clock::now();
    std::memcpy(dst.data(), src.data(), src.size());
    const auto t1 = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(t1 - t0).count();
    copy_s += s;
    rx.Add(s * 1000.0, static_cast<uint64_t>(i), dst[dst.size() - 1] == src[src.size() - 1], o.warmup);
  }
  *m = FromReceived(rx, frames - o.warmup, o);
  m->publisher_cpu_s = copy_s;
}

bool RunOne(const Variant& v, const Options& o, Measured* m, std::string* error) {
  switch (v.path) {
    case Path::kBounded: case Path::kUnbounded: case Path::kLoans: return RunDds(v, o, m, error);
    case Path::kIceoryx: return RunIceoryx(v, o, m, error);
    case Path::kMemcpy: RunMemcpy(o, m); return true;
  }
  return false;
}

double P50(const nlohmann::json& r) { return r["latency_ms"]["p50"].get<double>(); }

// The targets (README): the project profile's and the loans' own, then loans against the
// defaults and the iceoryx floor when those ran in the same run.
void Judge(const nlohmann::json& variants, const std::map<std::string, nlohmann::json>& by_name, BenchResults* results) {
  for (const auto& r : variants) {  // in the order they ran
    const std::string name = r["variant"];
    if (name == "project") {
      results->AtMost("frames lost, project profile", r["lost"].get<double>(), 0);
      results->AtMost("latency p50, project profile", P50(r), 1.0, std::nullopt, " ms");
      results->AtMost("latency p99, project profile", r["latency_ms"]["p99"].get<double>(), 5.0, std::nullopt, " ms");
    } else if (name == "loans") {
      results->AtMost("frames lost or corrupt, loans", r["lost"].get<double>() + r["corrupt"].get<double>(), 0);
      results->AtMost("latency p50, loans", P50(r), 0.15, std::nullopt, " ms");
      results->AtMost("latency p99, loans", r["latency_ms"]["p99"].get<double>(), 1.0, std::nullopt, " ms");
    } else if (name != "fastdds_defaults_unbounded") {  // its losses are the point: in the JSON
      results->Reported("latency p50, " + name, P50(r), std::nullopt, " ms");
    }
  }
  const auto loans = by_name.find("loans");
  if (loans == by_name.end() || P50(loans->second) <= 0) return;
  if (const auto d = by_name.find("fastdds_defaults"); d != by_name.end()) {
    results->AtLeast("loans faster than Fast DDS defaults, p50", P50(d->second) / P50(loans->second), 3.0, std::nullopt, "x");
  }
  if (const auto x = by_name.find("iceoryx"); x != by_name.end() && P50(x->second) > 0) {
    results->AtMost("loans p50 over the iceoryx floor's", P50(loans->second) / P50(x->second), 5.0, std::nullopt, "x");
  }
}

int RunBench(const Options& o) {
  if (o.width <= 0 || o.height <= 0 || o.width * o.height * 3 > 921600 || o.rate_hz <= 0 || o.seconds <= 0 || o.warmup < 0) {
    std::fprintf(stderr, "bench transport: need 0 < width*height <= 640*480, rate > 0, seconds > 0\n");
    return 2;
  }
  std::vector<Variant> chosen;
  for (const auto& name : o.variants) {
    Variant v;
    if (!FindVariant(name, &v)) {
      std::fprintf(stderr, "bench transport: unknown variant '%s'\n", name.c_str());
      return 2;
    }
    if (v.secured && !std::getenv("MNEMO_SECURITY_KEYSTORE")) {
      std::fprintf(stderr, "bench transport: variant '%s' needs a keystore: mnemo --security DIR bench transport ... "
                   "(tools/make-keystore DIR makes one)\n", name.c_str());
      return 2;
    }
    chosen.push_back(v);
  }
  nlohmann::json variants = nlohmann::json::array();
  std::map<std::string, nlohmann::json> by_name;
  for (const auto& v : chosen) {
    std::fprintf(stderr, "bench transport: %s ...\n", v.name.c_str());
    Measured m;
    std::string error;
    if (!RunOne(v, o, &m, &error)) {
      std::fprintf(stderr, "bench transport: %s\n", error.c_str());
      return 1;
    }
    const auto r = Report(v, o, m);
    by_name[v.name] = r;
    variants.push_back(r);
  }
  BenchResults results;
  Judge(variants, by_name, &results);
  nlohmann::json out = {
      {"benchmark", "transport"},
      {"config",
       {{"width", o.width}, {"height", o.height}, {"rate_hz", o.rate_hz}, {"seconds", o.seconds}, {"warmup_frames", o.warmup},
        {"frame_bytes", FrameBytes(o)}}},
      {"variants", variants},
  };
  PrintBenchJson(out, results);
  return 0;
}

}  // namespace

void AddTransportBench(CLI::App& bench, int* exit_code) {
  auto opts = std::make_shared<Options>();
  auto* cmd = bench.add_subcommand("transport", "RGB-D frame latency, loss and CPU: project profile, loans, Fast DDS defaults, iceoryx and memcpy floors");
  cmd->add_option("--width", opts->width, "frame width, px")->capture_default_str();
  cmd->add_option("--height", opts->height, "frame height, px")->capture_default_str();
  cmd->add_option("--rate", opts->rate_hz, "frames per second")->capture_default_str();
  cmd->add_option("--seconds", opts->seconds, "publishing time per variant")->capture_default_str();
  cmd->add_option("--variants", opts->variants, "which set-ups to measure")->capture_default_str();
  cmd->add_option("--warmup", opts->warmup, "frames sent first and left out of the figures")->capture_default_str();
  cmd->callback([opts, exit_code] { *exit_code = RunBench(*opts); });

  // The two processes of a DDS variant; both hidden from help.
  for (const bool publisher : {true, false}) {
    auto popts = std::make_shared<Options>();
    auto variant = std::make_shared<std::string>("project");
    auto domain = std::make_shared<int>(0);
    auto* sub = bench.add_subcommand(publisher ? "transport-publisher" : "transport-receiver",
                                     publisher ? "internal: the publishing process of `bench transport`"
                                               : "internal: the receiving process of `bench transport`");
    sub->group("");
    sub->add_option("--variant", *variant)->required();
    sub->add_option("--domain", *domain)->required();
    sub->add_option("--width", popts->width);
    sub->add_option("--height", popts->height);
    sub->add_option("--rate", popts->rate_hz);
    sub->add_option("--seconds", popts->seconds);
    sub->add_option("--warmup", popts->warmup);
    sub->callback([popts, variant, domain, exit_code, publisher] {
      Variant v;
      if (!FindVariant(*variant, &v)) {
        *exit_code = 2;
        return;
      }
      auto run = [&](auto tag) {
        using PST = typename decltype(tag)::type;
        return publisher ? PublishFrames<PST>(v, *domain, *popts) : ReceiveFrames<PST>(v, *domain, *popts);
      };
      switch (v.path) {
        case Path::kBounded: *exit_code = run(TypeTag<msg::FramePubSubType>()); break;
        case Path::kUnbounded: *exit_code = run(TypeTag<msg::CompressedFramePubSubType>()); break;
        case Path::kLoans: *exit_code = run(TypeTag<msg::PlainFramePubSubType>()); break;
        default: *exit_code = 2;
      }
    });
  }

  auto shape = std::make_shared<iceoryx_bench::FrameShape>();
  auto role = std::make_shared<std::string>();
  auto* iox = bench.add_subcommand("transport-iceoryx", "internal: RouDi, publisher or subscriber of the iceoryx variant");
  iox->group("");  // hidden from help
  iox->add_option("--role", *role)->required()->check(CLI::IsMember({"roudi", "publisher", "subscriber"}));
  iox->add_option("--bytes", shape->bytes)->required();
  iox->add_option("--rate", shape->rate_hz);
  iox->add_option("--frames", shape->frames);
  iox->add_option("--warmup", shape->warmup);
  iox->callback([shape, role, exit_code] {
    if (*role == "roudi") *exit_code = iceoryx_bench::RunRouDi(*shape);
    if (*role == "publisher") *exit_code = iceoryx_bench::RunPublisher(*shape);
    if (*role == "subscriber") *exit_code = iceoryx_bench::RunSubscriber(*shape);
  });
}

}  // namespace mnemo::tools
