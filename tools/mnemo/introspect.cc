// `mnemo topics`, `mnemo echo`, `mnemo hz`, `mnemo shm-clean`: the DDS tools a user reaches for.
// Debian 12 ships no generic DDS command line (no ros2, no python cyclonedds; `fastdds` has only
// `discovery` and `shm`), and since mnemo sends no XTypes type objects on the wire (they break
// Cyclone DDS 0.10 and crash Fast DDS 2.9 peers, see participant.cc), these decode with the IDL
// compiled in (common/idl), the same text the mnemo/types topic and recordings carry.
#include "introspect.h"

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "camera_source_topics.h"
#include "cli_topics.h"
#include "core/shutdown.h"
#include "dds/contract.h"
#include "dds/raw_type.h"
#include "dds/topics.h"
#include "detector_topics.h"
#include "feedback_topics.h"
#include "memory_topics.h"
#include "planner_topics.h"
#include "trainer_topics.h"
#include "idl/builtin.h"
#include "idl/cdr_json.h"
#include "ros2/names.h"

namespace mnemo::tools {

using eprosima::fastdds::dds::DomainParticipant;
using eprosima::fastdds::dds::DomainParticipantListener;
using eprosima::fastrtps::rtps::GuidPrefix_t;
using eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
using eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
using eprosima::fastrtps::rtps::WriterDiscoveryInfo;

void AddRos2Flag(CLI::App& cmd) {
  cmd.add_flag_function(
         "--ros2", [](int64_t) { setenv("MNEMO_ROS2", "1", 1); },
         "ROS 2 on the wire (sets MNEMO_ROS2=1): topics rt/mnemo/..., types mnemo_msgs::msg::dds_::X_, the ROS 2 "
         "mirror topics (docs/operations/ros2.md)")
      ->trigger_on_parse();
}

void AddDdsOptions(CLI::App& cmd, DdsOptions* o) {
  AddRos2Flag(cmd);
  cmd.add_option("--domain", o->domain, "DDS domain id")->capture_default_str()->check(CLI::Range(0, 232));
  cmd.add_option("--participant-profile", o->profile,
                 "Fast DDS participant profile: mnemo.participant.local (this host) | mnemo.participant.network")
      ->capture_default_str();
  cmd.add_option("--frames-partition", o->frames_partition,
                 "the DDS partition of raw frames: default this host's (mnemo.host.<hostname>); name a robot's to read its "
                 "raw frames from another host");
}

std::unique_ptr<dds::Participant> OpenToolParticipant(const DdsOptions& o, const std::string& name,
                                                      DomainParticipantListener* listener, std::string* error) {
  dds::ParticipantOptions po;
  po.domain_id = o.domain;
  po.profile = o.profile;
  po.name = name;
  po.listener = listener;
  po.frames_partition = o.frames_partition;
  return dds::Participant::Create(po, error);
}

const dds::TopicSpec* FindTopicOrExplain(const std::string& command, const std::string& name) {
  if (const auto* t = dds::topics::Find(name)) return t;
  std::cerr << "mnemo " << command << ": unknown topic '" << name << "'. mnemo's topics are:\n";
  for (const auto& t : dds::topics::kAll) std::cerr << "  " << t.name << "\n";
  std::cerr << "and in ROS 2 mode (--ros2) also:\n";
  for (const auto& t : dds::topics::kRos2) std::cerr << "  " << t.name.substr(2) << "\n";
  return nullptr;
}

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string_view QosSummary(dds::QosClass c) {
  switch (c) {
    case dds::QosClass::kFrames: return "reliable, volatile, keep last 4, data-sharing";
    case dds::QosClass::kLoanedFrames: return "best effort, volatile, keep last 4, data-sharing, lent (zero-copy)";
    case dds::QosClass::kCompressed: return "best effort, volatile, keep last 2";
    case dds::QosClass::kState: return "reliable, transient local, keep last 1 per key";
    case dds::QosClass::kEvent: return "reliable, volatile, keep all";
    case dds::QosClass::kJournal: return "reliable, transient local, keep last 4096 per key (read back by the collector only)";
    case dds::QosClass::kSensorData: return "best effort, volatile, keep last 5";
    case dds::QosClass::kRosInput: return "reliable, volatile, keep last 5";
    case dds::QosClass::kTf: return "reliable, volatile, keep last 100";
    case dds::QosClass::kTfStatic: return "reliable, transient local, keep last 1 (readers 100)";
    case dds::QosClass::kRosDefault: return "reliable, volatile, keep last 10";
    case dds::QosClass::kLatched: return "reliable, transient local, keep last 1";
  }
  return "";
}

// Every process's declared endpoints (dds/contract.h), in the order the table names them.
std::vector<const dds::Endpoints*> AllEndpoints() {
  return {&camera_source::Endpoints(), &detector::Endpoints(), &memory::Endpoints(), &planner::Endpoints(),
          &feedback::Endpoints(), &trainer::Endpoints(), &CliEndpoints()};
}

namespace {

// mnemo's topics, then ROS 2 mode's topics in ROS 2's own types.
std::vector<dds::TopicSpec> ContractTopics() {
  std::vector<dds::TopicSpec> out(dds::topics::kAll.begin(), dds::topics::kAll.end());
  out.insert(out.end(), dds::topics::kRos2.begin(), dds::topics::kRos2.end());
  return out;
}

void PrintContract(bool json) {
  const auto processes = AllEndpoints();
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& t : ContractTopics()) {
      out.push_back({{"name", t.name}, {"type", t.type}, {"qos", dds::QosClassName(t.qos)},
                     {"publishers", dds::WritersOf(t, processes)}, {"subscribers", dds::ReadersOf(t, processes)}});
    }
    std::cout << out.dump(2) << std::endl;
    return;
  }
  std::cout << "| topic | type | QoS | published by | read by |\n|---|---|---|---|---|\n";
  for (const auto& t : ContractTopics()) {
    const std::string readers = dds::ReadersOf(t, processes);
    std::cout << "| `" << t.name << "` | `" << t.type << "` | " << dds::QosClassName(t.qos) << ": " << QosSummary(t.qos)
              << " | " << dds::WritersOf(t, processes) << " | " << (readers.empty() ? "DDS tools" : readers) << " |\n";
  }
}

std::string Hex(const uint8_t* p, size_t n) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s;
  for (size_t i = 0; i < n; ++i) {
    s += kDigits[p[i] >> 4];
    s += kDigits[p[i] & 15];
  }
  return s;
}

std::string VendorName(const eprosima::fastrtps::rtps::VendorId_t& v) {
  // The RTPS vendor ids of the implementations one meets (OMG's registry).
  if (v[0] == 0x01 && v[1] == 0x0F) return "eProsima Fast DDS";
  if (v[0] == 0x01 && v[1] == 0x10) return "Eclipse Cyclone DDS";
  if (v[0] == 0x01 && v[1] == 0x01) return "RTI Connext";
  if (v[0] == 0x01 && v[1] == 0x12) return "OpenDDS";
  return "vendor " + Hex(v.data(), 2);
}

// What discovery told us: participants by GUID prefix, endpoints by GUID. Fast DDS calls the
// listener from its discovery thread; the command reads it after the listening window.
class DiscoveryCollector : public DomainParticipantListener {
 public:
  struct ParticipantInfo {
    std::string name, vendor, host;
    int pid = 0;
  };
  struct EndpointInfo {
    bool writer = true;
    std::string topic, type, participant_prefix, reliability, durability;
  };

  void on_participant_discovery(DomainParticipant*, ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string prefix = Hex(info.info.m_guid.guidPrefix.value, 12);
    if (info.status == ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT ||
        info.status == ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT) {
      ParticipantInfo p;
      p.name = info.info.m_participantName.to_string();
      p.vendor = VendorName(info.info.m_VendorId);
      const auto origin = dds::ParseOrigin(info.info.m_userData.data_vec());
      p.host = origin.host;
      p.pid = origin.pid;
      participants_[prefix] = p;
    } else {
      participants_.erase(prefix);
      for (auto it = endpoints_.begin(); it != endpoints_.end();) {
        it = it->second.participant_prefix == prefix ? endpoints_.erase(it) : std::next(it);
      }
    }
  }

  void on_publisher_discovery(DomainParticipant*, WriterDiscoveryInfo&& info) override {
    const auto& d = info.info;
    Endpoint(info.status == WriterDiscoveryInfo::REMOVED_WRITER, true, d.guid(), d.topicName().to_string(),
             d.typeName().to_string(), d.m_qos.m_reliability.kind, d.m_qos.m_durability.kind);
  }

  void on_subscriber_discovery(DomainParticipant*, ReaderDiscoveryInfo&& info) override {
    const auto& d = info.info;
    Endpoint(info.status == ReaderDiscoveryInfo::REMOVED_READER, false, d.guid(), d.topicName().to_string(),
             d.typeName().to_string(), d.m_qos.m_reliability.kind, d.m_qos.m_durability.kind);
  }

  // Blocks until every topic in `topics` has an endpoint of another participant, or `deadline`,
  // or a shutdown signal; true when all were seen.
  bool WaitForTopics(const std::vector<std::string>& topics, std::chrono::steady_clock::time_point deadline) {
    std::unique_lock<std::mutex> lock(mutex_);
    const auto all_seen = [&] {
      for (const auto& t : topics) {
        if (!std::any_of(endpoints_.begin(), endpoints_.end(), [&](const auto& e) { return e.second.topic == t; })) {
          return false;
        }
      }
      return true;
    };
    // Shutdown has no condition of its own here: look at it a few times a second.
    while (!all_seen()) {
      if (ShutdownRequested() || std::chrono::steady_clock::now() >= deadline) return false;
      changed_.wait_until(lock, std::min(deadline, std::chrono::steady_clock::now() + std::chrono::milliseconds(200)));
    }
    return true;
  }

  nlohmann::json Snapshot(const GuidPrefix_t& self) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string own = Hex(self.value, 12);
    std::map<std::string, nlohmann::json> by_topic;
    for (const auto& [guid, e] : endpoints_) {
      if (e.participant_prefix == own) continue;
      auto& t = by_topic[e.topic];
      if (t.is_null()) {
        t = {{"topic", e.topic}, {"type", e.type}, {"writers", nlohmann::json::array()},
             {"readers", nlohmann::json::array()}};
        const auto* spec = dds::topics::Find(e.topic);
        t["mnemo_topic"] = spec != nullptr;
      }
      nlohmann::json ep = {{"guid", guid}, {"reliability", e.reliability}, {"durability", e.durability}};
      if (e.type != t["type"].get<std::string>()) ep["type"] = e.type;  // a type mismatch: say so
      if (auto it = participants_.find(e.participant_prefix); it != participants_.end()) {
        ep["participant"] = it->second.name;
        ep["vendor"] = it->second.vendor;
        if (!it->second.host.empty()) ep["host"] = it->second.host;
        if (it->second.pid) ep["pid"] = it->second.pid;
      }
      t[e.writer ? "writers" : "readers"].push_back(ep);
    }
    nlohmann::json out = nlohmann::json::array();
    for (auto& [name, t] : by_topic) out.push_back(std::move(t));
    return out;
  }

 private:
  void Endpoint(bool removed, bool writer, const eprosima::fastrtps::rtps::GUID_t& guid, std::string topic,
                std::string type, eprosima::fastdds::dds::ReliabilityQosPolicyKind rel,
                eprosima::fastdds::dds::DurabilityQosPolicyKind dur) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string id = Hex(guid.guidPrefix.value, 12) + Hex(guid.entityId.value, 4);
    if (removed) {
      endpoints_.erase(id);
      return;
    }
    EndpointInfo e;
    e.writer = writer;
    e.topic = std::move(topic);
    e.type = std::move(type);
    e.participant_prefix = Hex(guid.guidPrefix.value, 12);
    e.reliability = rel == eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS ? "reliable" : "best effort";
    switch (dur) {
      case eprosima::fastdds::dds::VOLATILE_DURABILITY_QOS: e.durability = "volatile"; break;
      case eprosima::fastdds::dds::TRANSIENT_LOCAL_DURABILITY_QOS: e.durability = "transient local"; break;
      case eprosima::fastdds::dds::TRANSIENT_DURABILITY_QOS: e.durability = "transient"; break;
      case eprosima::fastdds::dds::PERSISTENT_DURABILITY_QOS: e.durability = "persistent"; break;
    }
    endpoints_[id] = std::move(e);
    changed_.notify_all();
  }

  std::mutex mutex_;
  std::condition_variable changed_;
  std::map<std::string, ParticipantInfo> participants_;
  std::map<std::string, EndpointInfo> endpoints_;
};

std::string Who(const nlohmann::json& ep) {
  std::string s = ep.value("participant", std::string("?"));
  if (ep.contains("host")) s += "@" + ep["host"].get<std::string>();
  if (ep.contains("pid")) s += ":" + std::to_string(ep["pid"].get<int>());
  if (ep.value("vendor", std::string()) != "eProsima Fast DDS" && ep.contains("vendor")) {
    s += " (" + ep["vendor"].get<std::string>() + ")";
  }
  return s;
}

int ListLiveTopics(const DdsOptions& o, double seconds, const std::vector<std::string>& until, bool json) {
  DiscoveryCollector collector;
  std::string error;
  auto participant = OpenToolParticipant(o, "mnemo/cli topics", &collector, &error);
  if (!participant) {
    std::cerr << "mnemo topics: " << error << "\n";
    return 1;
  }
  // Discovery has no "done": listen for a window. Announcements repeat, and a participant
  // answers a new one at once, so a second or two sees every live endpoint on a LAN. With
  // --until, the window ends as soon as the named topics are seen (scripts, tests under load).
  const auto window = std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000));
  bool seen = true;
  if (until.empty()) {
    WaitForShutdown(window);
  } else {
    seen = collector.WaitForTopics(until, std::chrono::steady_clock::now() + window);
  }
  const nlohmann::json topics = collector.Snapshot(participant->raw()->guid().guidPrefix);
  participant.reset();
  if (!seen) {
    std::cerr << "mnemo topics: not every --until topic was seen on domain " << o.domain << " in " << seconds << " s\n";
  }
  const int rc = seen ? 0 : 1;
  if (json) {
    std::cout << topics.dump(2) << std::endl;
    return rc;
  }
  if (topics.empty()) {
    std::cout << "no topics discovered on domain " << o.domain << " in " << seconds
              << " s (is the stack running, on this domain and --participant-profile?)\n";
    return rc;
  }
  for (const auto& t : topics) {
    std::cout << t["topic"].get<std::string>() << "  [" << t["type"].get<std::string>() << "]"
              << (t["mnemo_topic"].get<bool>() ? "" : "  (not a mnemo topic)") << "\n";
    for (const char* side : {"writers", "readers"}) {
      for (const auto& ep : t[side]) {
        std::cout << "  " << (side[0] == 'w' ? "writer " : "reader ") << Who(ep) << "  "
                  << ep["reliability"].get<std::string>() << ", " << ep["durability"].get<std::string>()
                  << (ep.contains("type") ? "  TYPE MISMATCH: " + ep["type"].get<std::string>() : "") << "\n";
      }
    }
  }
  return rc;
}

struct EchoOptions {
  DdsOptions dds;
  std::string topic;
  int count = 0;
  double seconds = 0;
  size_t max_inline_bytes = 64;
  bool enum_numbers = false;
  bool meta = false;
};

int Echo(const EchoOptions& o) {
  const auto* spec = FindTopicOrExplain("echo", o.topic);
  if (!spec) return 2;
  // mnemo's types by mnemo's IDL (the same CDR in ROS 2 mode), ROS 2's by their .msg definitions.
  const idl::Schema* ros2_schema = dds::IsRos2Topic(*spec) ? ros2::Ros2Schema(spec->type) : nullptr;
  const idl::Schema& schema = ros2_schema ? *ros2_schema : idl::BuiltinSchema();
  idl::DecodeOptions decode;
  decode.max_inline_bytes = o.max_inline_bytes;
  decode.enum_names = !o.enum_numbers;
  std::string error;
  auto participant = OpenToolParticipant(o.dds, "mnemo/cli echo", nullptr, &error);
  if (!participant) {
    std::cerr << "mnemo echo: " << error << "\n";
    return 1;
  }
  std::mutex m;
  int printed = 0;
  int64_t undecodable = 0;
  auto reader = dds::RawReader::Create(
      *participant, *spec,
      [&](const dds::RawSample& s, const dds::RawMeta& meta) {
        if (!meta.valid_data) return;
        nlohmann::json data;
        std::string why;
        std::lock_guard<std::mutex> lock(m);
        if (o.count > 0 && printed >= o.count) return;
        if (!idl::DecodeCdr(schema, spec->type, s.bytes.data(), s.bytes.size(), decode, &data, &why)) {
          ++undecodable;
          std::cerr << "mnemo echo: a sample on " << spec->name << " does not decode as " << spec->type << ": " << why
                    << "\n";
          return;
        }
        if (o.meta) {
          data = {{"topic", spec->name}, {"writer", meta.writer}, {"source_time", meta.source_ns * 1e-9},
                  {"receive_time", NowNs() * 1e-9}, {"data", std::move(data)}};
        }
        std::cout << data.dump() << std::endl;
        if (o.count > 0 && ++printed >= o.count) RequestShutdown();
      },
      &error, /*observer=*/true);
  if (!reader) {
    std::cerr << "mnemo echo: " << error << "\n";
    return 1;
  }
  if (o.seconds > 0) {
    WaitForShutdown(std::chrono::milliseconds(static_cast<int64_t>(o.seconds * 1000)));
  } else {
    WaitForShutdown();
  }
  reader.reset();
  if (undecodable > 0) return 1;
  return (o.count > 0 && printed < o.count) ? 1 : 0;
}

struct HzOptions {
  DdsOptions dds;
  std::string topic;
  double period = 1.0;
  double seconds = 0;
  bool json = false;
};

// One reporting period's samples.
struct Window {
  int64_t samples = 0, bytes = 0;
  std::vector<double> latency_ms;
  int64_t first_ns = 0, last_ns = 0;
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::min<double>(v.size() - 1, std::floor(q * (v.size() - 1) + 0.5)))];
}

nlohmann::json Stats(const Window& w, double period_s) {
  nlohmann::json j = {{"samples", w.samples}, {"rate_hz", w.samples / period_s}, {"bandwidth_Bps", w.bytes / period_s}};
  if (w.samples > 0) j["mean_size_B"] = static_cast<double>(w.bytes) / w.samples;
  if (!w.latency_ms.empty()) {
    double sum = 0;
    for (double l : w.latency_ms) sum += l;
    j["latency_ms"] = {{"mean", sum / w.latency_ms.size()}, {"p50", Percentile(w.latency_ms, 0.5)},
                       {"p95", Percentile(w.latency_ms, 0.95)},
                       {"max", *std::max_element(w.latency_ms.begin(), w.latency_ms.end())}};
  }
  return j;
}

std::string HumanBytes(double b) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1);
  if (b >= 1e6) s << b / 1e6 << " MB";
  else if (b >= 1e3) s << b / 1e3 << " kB";
  else s << b << " B";
  return s.str();
}

int Hz(const HzOptions& o) {
  const auto* spec = FindTopicOrExplain("hz", o.topic);
  if (!spec) return 2;
  if (o.period <= 0) {
    std::cerr << "mnemo hz: --period must be positive\n";
    return 2;
  }
  std::string error;
  auto participant = OpenToolParticipant(o.dds, "mnemo/cli hz", nullptr, &error);
  if (!participant) {
    std::cerr << "mnemo hz: " << error << "\n";
    return 1;
  }
  std::mutex m;
  Window window, total;
  auto reader = dds::RawReader::Create(
      *participant, *spec,
      [&](const dds::RawSample& s, const dds::RawMeta& meta) {
        if (!meta.valid_data) return;
        const int64_t now = NowNs();
        std::lock_guard<std::mutex> lock(m);
        for (Window* w : {&window, &total}) {
          ++w->samples;
          w->bytes += static_cast<int64_t>(s.bytes.size());
          // Latency: writer's source timestamp to now, both CLOCK_REALTIME (meaningful on one
          // host, or across hosts as far as their clocks agree).
          if (meta.source_ns > 0) w->latency_ms.push_back((now - meta.source_ns) * 1e-6);
          if (!w->first_ns) w->first_ns = now;
          w->last_ns = now;
        }
      },
      &error, /*observer=*/true);
  if (!reader) {
    std::cerr << "mnemo hz: " << error << "\n";
    return 1;
  }
  const auto start = std::chrono::steady_clock::now();
  const auto period = std::chrono::milliseconds(static_cast<int64_t>(o.period * 1000));
  while (!ShutdownRequested()) {
    if (WaitForShutdown(period)) break;
    Window w;
    {
      std::lock_guard<std::mutex> lock(m);
      std::swap(w, window);
    }
    nlohmann::json j = Stats(w, o.period);
    j["topic"] = spec->name;
    j["writers"] = reader->matched();  // so a script can tell "no samples" from "no writer yet"
    if (o.json) {
      std::cout << j.dump() << std::endl;
    } else if (w.samples == 0) {
      std::cout << spec->name << ": no samples in the last " << o.period << " s\n" << std::flush;
    } else {
      std::cout << spec->name << ": " << std::fixed << std::setprecision(2) << j["rate_hz"].get<double>() << " Hz  "
                << HumanBytes(j["bandwidth_Bps"].get<double>()) << "/s  ";
      if (j.contains("latency_ms")) {
        std::cout << "latency mean " << std::setprecision(2) << j["latency_ms"]["mean"].get<double>() << " ms, p95 "
                  << j["latency_ms"]["p95"].get<double>() << " ms";
      }
      std::cout << "  (" << w.samples << " samples)\n" << std::flush;
    }
    if (o.seconds > 0 &&
        std::chrono::steady_clock::now() - start >= std::chrono::milliseconds(static_cast<int64_t>(o.seconds * 1000))) {
      break;
    }
  }
  reader.reset();
  std::lock_guard<std::mutex> lock(m);
  const double span_s = total.samples > 1 ? (total.last_ns - total.first_ns) * 1e-9 : 0;
  nlohmann::json summary = {{"topic", spec->name}, {"summary", true}, {"samples", total.samples}};
  if (span_s > 0) {
    // Rate over the samples' own span: (n-1) intervals, not the listening time.
    summary["rate_hz"] = (total.samples - 1) / span_s;
    summary["bandwidth_Bps"] = total.bytes / span_s;
  }
  if (!total.latency_ms.empty()) summary["latency_ms"] = Stats(total, 1.0)["latency_ms"];
  if (o.json) std::cout << summary.dump() << std::endl;
  return 0;
}

// Which of `wanted` (names in /dev/shm) some process maps, from /proc/*/maps.
bool MappedByAnyone(const std::set<std::string>& wanted, std::set<std::string>* mapped) {
  DIR* d = opendir("/proc");
  if (!d) return false;
  while (dirent* e = readdir(d)) {
    if (!std::isdigit(static_cast<unsigned char>(e->d_name[0]))) continue;
    std::ifstream maps(std::string("/proc/") + e->d_name + "/maps");
    std::string line;
    while (std::getline(maps, line)) {
      const size_t slash = line.find("/dev/shm/");
      if (slash == std::string::npos) continue;
      std::string file = line.substr(slash + 9);
      if (const size_t del = file.find(" (deleted)"); del != std::string::npos) file.resize(del);
      if (wanted.count(file)) mapped->insert(file);
    }
  }
  closedir(d);
  return true;
}

// Fast DDS's files in /dev/shm: data-sharing pools ("fast_datasharing_<writer guid>"), SHM
// transport ports ("fastrtps_port<N>") and segments ("fastrtps_<id>"), their semaphores
// ("sem.fastrtps_...") and lock files ("..._el").
bool IsPool(const std::string& name) { return name.rfind("fast_datasharing_", 0) == 0; }
bool IsPortFile(const std::string& name) {
  return name.rfind("fastrtps_", 0) == 0 || name.rfind("sem.fastrtps_", 0) == 0;
}

// The process that made a data-sharing pool: Fast DDS 2.9 names a pool by its writer's GUID,
// whose prefix holds the low 16 bits of the creator's pid in bytes 4-5, little-endian
// ("fast_datasharing_01.0f.78.fd.43.25.d4.87..." is pid 0x2543's). 0 when the name says nothing.
int PoolPidLow16(const std::string& name) {
  // "fast_datasharing_" (17) + "vv.vv.hh.hh." (12) + "p0.p1"
  if (name.size() < 17 + 12 + 5) return 0;
  const std::string p0 = name.substr(29, 2), p1 = name.substr(32, 2);
  char* end = nullptr;
  const long lo = std::strtol(p0.c_str(), &end, 16);
  if (*end) return 0;
  const long hi = std::strtol(p1.c_str(), &end, 16);
  if (*end) return 0;
  return static_cast<int>(lo | (hi << 8));
}

// The low 16 bits of every live pid: a pool whose maker's bits are here is kept (a reused pid
// keeps a stale pool: conservative).
std::set<int> LivePidsLow16() {
  std::set<int> out;
  if (DIR* d = opendir("/proc")) {
    while (dirent* e = readdir(d)) {
      if (std::isdigit(static_cast<unsigned char>(e->d_name[0]))) out.insert(std::atoi(e->d_name) & 0xffff);
    }
    closedir(d);
  }
  return out;
}

int ShmClean(bool dry_run, bool ports) {
  // 1. Fast DDS's own cleaner: the segments and ports whose lock no process holds.
  int rc = 0;
  if (!dry_run) {
    rc = std::system("fastdds shm clean >/dev/null 2>&1");
    if (rc != 0) std::cerr << "mnemo shm-clean: `fastdds shm clean` failed (is fastdds-tools installed?)\n";
  }
  // 2. What it leaves: the data-sharing pools (a SIGKILLed camera_source leaves 10.8 MB). A pool
  // is stale when the process that made it is gone and no process maps it (readers map a pool
  // for as long as they read from it). Both conditions: a pool being made right now has a live
  // maker, so stacks starting beside this command are safe.
  // 3. With --ports, also SHM port files and semaphores that no process maps. Those names carry
  // no owner: a participant that is creating one this instant may lose it, so only run that
  // when no Fast DDS process is starting on this host.
  std::set<std::string> files;
  if (DIR* d = opendir("/dev/shm")) {
    while (dirent* e = readdir(d)) {
      const std::string name = e->d_name;
      if (IsPool(name) || (ports && IsPortFile(name))) files.insert(name);
    }
    closedir(d);
  }
  std::set<std::string> mapped;
  if (!MappedByAnyone(files, &mapped)) {
    std::cerr << "mnemo shm-clean: cannot read /proc\n";
    return 1;
  }
  const std::set<int> live = LivePidsLow16();
  int removed = 0, kept = 0;
  int64_t freed = 0;
  for (const auto& f : files) {
    const bool lock_file = f.size() > 3 && f.compare(f.size() - 3, 3, "_el") == 0;
    const std::string locked = lock_file ? f.substr(0, f.size() - 3) : "";
    bool in_use = mapped.count(f) || (lock_file && mapped.count(locked));
    if (IsPool(f) && !in_use) {
      const int owner = PoolPidLow16(f);
      in_use = owner == 0 || live.count(owner) > 0;
    }
    if (in_use) {
      ++kept;
      continue;
    }
    const std::string path = "/dev/shm/" + f;
    struct stat st {};
    if (stat(path.c_str(), &st) == 0) freed += st.st_size;
    if (dry_run) {
      std::cout << "stale: " << path << "\n";
      ++removed;
    } else if (unlink(path.c_str()) == 0 || errno == ENOENT) {
      ++removed;
    } else {
      std::cerr << "mnemo shm-clean: cannot remove " << path << ": " << std::strerror(errno) << "\n";
      rc = 1;
    }
  }
  std::cout << (dry_run ? "would remove " : "removed ") << removed << " stale Fast DDS file(s) ("
            << HumanBytes(static_cast<double>(freed)) << "), kept " << kept << " in use\n";
  return rc == 0 ? 0 : 1;
}

}  // namespace

void AddIntrospectionCommands(CLI::App& app, int* exit_code) {
  struct TopicsOpts {
    DdsOptions dds;
    bool json = false, contract = false;
    double seconds = 2.0;
    std::vector<std::string> until;
  };
  auto t = std::make_shared<TopicsOpts>();
  auto* topics = app.add_subcommand(
      "topics", "the topics live on a domain: type, writers and readers with their hosts, processes and QoS");
  AddDdsOptions(*topics, &t->dds);
  topics->add_flag("--json", t->json, "JSON for machines");
  topics->add_flag("--contract", t->contract,
                   "print mnemo's topic contract (name, type, QoS, who publishes and reads) instead of discovering");
  topics->add_option("--seconds", t->seconds, "listen to discovery this long")->capture_default_str()->check(
      CLI::PositiveNumber);
  topics->add_option("--until", t->until,
                     "stop listening once these topics (DDS names) are seen; exit 1 if --seconds passes first");
  topics->callback([t, exit_code] {
    if (t->contract) {
      PrintContract(t->json);
      *exit_code = 0;
      return;
    }
    *exit_code = ListLiveTopics(t->dds, t->seconds, t->until, t->json);
  });

  auto e = std::make_shared<EchoOptions>();
  auto* echo = app.add_subcommand("echo", "print a topic's samples as JSON lines (decoded by mnemo's IDL)");
  echo->add_option("topic", e->topic, "topic name, e.g. mnemo/health")->required();
  AddDdsOptions(*echo, &e->dds);
  echo->add_option("--count", e->count, "stop after this many samples (exit 1 if fewer came)");
  echo->add_option("--seconds", e->seconds, "stop after this long (0: at Ctrl-C)");
  echo->add_option("--bytes", e->max_inline_bytes, "octet sequences up to this long print as base64, longer as their size")
      ->capture_default_str();
  echo->add_flag("--enum-numbers", e->enum_numbers, "enums as numbers, not names");
  echo->add_flag("--meta", e->meta, "wrap each sample with its topic, writer and source/receive times");
  echo->callback([e, exit_code] { *exit_code = Echo(*e); });

  auto h = std::make_shared<HzOptions>();
  auto* hz = app.add_subcommand("hz", "a topic's rate, bandwidth and latency (writer's source timestamp to receipt)");
  hz->add_option("topic", h->topic, "topic name")->required();
  AddDdsOptions(*hz, &h->dds);
  hz->add_option("--period", h->period, "report every this many seconds")->capture_default_str();
  hz->add_option("--seconds", h->seconds, "stop after this long (0: at Ctrl-C)");
  hz->add_flag("--json", h->json, "JSON lines, and a summary line at the end");
  hz->callback([h, exit_code] { *exit_code = Hz(*h); });

  auto dry = std::make_shared<bool>(false);
  auto ports = std::make_shared<bool>(false);
  auto* clean = app.add_subcommand(
      "shm-clean", "remove the shared-memory files crashed Fast DDS processes left in /dev/shm: `fastdds shm clean`, "
                   "then the data-sharing pools it leaves (maker gone, mapped by no process)");
  clean->add_flag("--dry-run", *dry, "list the stale files, remove nothing");
  clean->add_flag("--ports", *ports,
                  "also SHM port files and semaphores no process maps (only when no Fast DDS process is starting on "
                  "this host: their names carry no owner)");
  clean->callback([dry, ports, exit_code] { *exit_code = ShmClean(*dry, *ports); });
}

}  // namespace mnemo::tools
