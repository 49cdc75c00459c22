// `mnemo topics`: what discovery sees live on a domain (types, writers and readers with their
// hosts, processes, vendors and QoS), or mnemo's own topic contract (--contract).
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <iostream>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "core/shutdown.h"
#include "dds/contract.h"
#include "dds/topics.h"
#include "dds_tools.h"

namespace mnemo::tools {
using eprosima::fastdds::dds::DomainParticipant;
using eprosima::fastdds::dds::DomainParticipantListener;
using eprosima::fastrtps::rtps::GuidPrefix_t;
using eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
using eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
using eprosima::fastrtps::rtps::WriterDiscoveryInfo;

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

}  // namespace

void AddTopicsCommand(CLI::App& app, int* exit_code) {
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
}

}  // namespace mnemo::tools
