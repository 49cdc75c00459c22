#include "dds/participant.h"

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <typeinfo>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/common/Locator.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPFinder.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/utils/md5.h>

#include "core/ids.h"
#include "core/paths.h"
#include "ros2/names.h"

namespace mnemo::dds {

using eprosima::fastdds::dds::DataReaderQos;
using eprosima::fastdds::dds::DataWriterQos;
using eprosima::fastdds::dds::DomainParticipantFactory;
using eprosima::fastdds::dds::DomainParticipantQos;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

bool FileExists(const std::string& p) {
  struct stat st;
  return !p.empty() && stat(p.c_str(), &st) == 0;
}

}  // namespace

// Fast DDS's id of this host, as its SHM transport stamps it into SHM locators (bytes 1-2 of the
// address) and checks it on receipt: Fast DDS 2.9.1 src/cpp/utils/Host.hpp, which is not installed,
// so it is recomputed here the same way (MD5 of the host's IPv4 addresses, folded to 16 bits).
// Participants.UnicastGoesByUdp... checks it against a stock peer's SHM locators.
namespace {
uint16_t ComputeFastDdsHostId() {
  eprosima::fastrtps::rtps::LocatorList_t ips;
  eprosima::fastrtps::rtps::IPFinder::getIP4Address(&ips);
  uint16_t id = 0;
  if (ips.empty()) {
    reinterpret_cast<uint8_t*>(&id)[0] = 127;
    reinterpret_cast<uint8_t*>(&id)[1] = 1;
    return id;
  }
  ::MD5 md5;
  for (const auto& l : ips) md5.update(reinterpret_cast<const unsigned char*>(l.address), sizeof(l.address));
  md5.finalize();
  for (size_t i = 0; i < sizeof(md5.digest); i += 2) {
    id ^= static_cast<uint16_t>((static_cast<uint16_t>(md5.digest[i]) << 8) | md5.digest[i + 1]);
  }
  return id;
}
}  // namespace

// Computed once per process, as Fast DDS does (SystemInfo keeps the first value even when the
// interfaces change later).
uint16_t FastDdsHostId() {
  static const uint16_t id = ComputeFastDdsHostId();
  return id;
}

namespace {

bool HasSecurity(const DomainParticipantQos& qos) {
  for (const auto& p : qos.properties().properties()) {
    if (p.name() == "dds.sec.auth.plugin") return true;
  }
  return false;
}

bool HasShm(const DomainParticipantQos& qos) {
  // Fast DDS 2.9's builtin transports are UDPv4 + SHM.
  if (qos.transport().use_builtin_transports) return true;
  for (const auto& t : qos.transport().user_transports) {
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) return true;
  }
  return false;
}

}  // namespace

namespace {

// Simple discovery with Fast DDS's own locators: the profile named no discovery locators and this
// is not a discovery client ($ROS_DISCOVERY_SERVER). Only such participants are re-wired here.
bool SimpleDiscoveryWithDefaultLocators(const DomainParticipantQos& qos) {
  const auto& builtin = qos.wire_protocol().builtin;
  if (builtin.discovery_config.discoveryProtocol != eprosima::fastrtps::rtps::DiscoveryProtocol_t::SIMPLE ||
      !builtin.metatrafficUnicastLocatorList.empty() || !builtin.metatrafficMulticastLocatorList.empty()) {
    return false;
  }
  const char* env = std::getenv("ROS_DISCOVERY_SERVER");
  return !(env && *env);
}

// The UDP transports' interface whitelist (the local profile's loopback), in order.
std::vector<std::string> UdpWhitelist(const DomainParticipantQos& qos) {
  std::vector<std::string> out;
  for (const auto& t : qos.transport().user_transports) {
    if (auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t)) {
      out.insert(out.end(), udp->interfaceWhiteList.begin(), udp->interfaceWhiteList.end());
    }
  }
  return out;
}

// A UDPv4 locator at `address` with port 0: Fast DDS fills in its well-known port for the domain
// and participant id, as for its default locators.
eprosima::fastrtps::rtps::Locator_t UdpAtWellKnownPort(const std::string& address) {
  eprosima::fastrtps::rtps::Locator_t l;
  l.kind = LOCATOR_KIND_UDPv4;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(l, address);
  l.port = 0;
  return l;
}

}  // namespace

void UnicastOverUdpOnly(DomainParticipantQos* qos) {
  using eprosima::fastrtps::rtps::IPLocator;
  using eprosima::fastrtps::rtps::Locator_t;
  auto& builtin = qos->wire_protocol().builtin;
  auto& user_unicast = qos->wire_protocol().default_unicast_locator_list;
  if (!HasShm(*qos) || !SimpleDiscoveryWithDefaultLocators(*qos) || !user_unicast.empty() || HasSecurity(*qos)) {
    return;  // not the case this mends, or the profile chose its own locators
  }
  // The UDP transport's interface whitelist, if any, else every interface.
  std::vector<std::string> addresses = UdpWhitelist(*qos);
  if (addresses.empty()) addresses.push_back("0.0.0.0");
  for (const std::string& a : addresses) {
    builtin.metatrafficUnicastLocatorList.push_back(UdpAtWellKnownPort(a));
    user_unicast.push_back(UdpAtWellKnownPort(a));
  }
  // Discovery's multicast as Fast DDS has it by default: SHM (what reaches local peers: loopback
  // has no multicast) and UDP 239.255.0.1.
  Locator_t shm(LOCATOR_KIND_SHM, 0);
  const uint16_t host = FastDdsHostId();
  shm.address[0] = 'M';
  shm.address[1] = static_cast<eprosima::fastrtps::rtps::octet>(host);
  shm.address[2] = static_cast<eprosima::fastrtps::rtps::octet>(host >> 8);
  builtin.metatrafficMulticastLocatorList.push_back(shm);
  Locator_t udp_mc;
  udp_mc.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(udp_mc, "239.255.0.1");
  udp_mc.port = 0;
  builtin.metatrafficMulticastLocatorList.push_back(udp_mc);
}

bool OneMetatrafficChannel(DomainParticipantQos* qos) {
  if (!HasSecurity(*qos) || !SimpleDiscoveryWithDefaultLocators(*qos)) {
    return false;  // not secured, a discovery client, or the profile chose its own locators
  }
  // One UDP unicast locator and no multicast: the UDP transport then reads all of this
  // participant's discovery and handshake traffic on one socket, in one thread. A whitelist of
  // one address (the local profile's loopback) decides the address; else every interface.
  const std::vector<std::string> whitelist = UdpWhitelist(*qos);
  qos->wire_protocol().builtin.metatrafficUnicastLocatorList.push_back(
      UdpAtWellKnownPort(whitelist.size() == 1 ? whitelist.front() : "0.0.0.0"));
  return true;
}

std::string LocalDiscoveryPeers(uint32_t domain, const eprosima::fastrtps::rtps::PortParameters& ports) {
  std::string out;
  for (uint32_t id = 0; id < kLocalSecuredPeers; ++id) {
    out += (id ? ",127.0.0.1:" : "127.0.0.1:") + std::to_string(ports.getUnicastPort(domain, id));
  }
  return out;
}

namespace {

// Fast DDS logs only errors by default. MNEMO_FASTDDS_LOG=warning|info shows its transport and
// discovery warnings (SHM port resets, dropped buffers), which is where a stuck link is diagnosed.
void ApplyFastDdsLogLevelOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    const char* env = std::getenv("MNEMO_FASTDDS_LOG");
    if (!env || !*env) return;
    using eprosima::fastdds::dds::Log;
    const std::string v = env;
    if (v == "info") {
      Log::SetVerbosity(Log::Info);
    } else if (v == "warning") {
      Log::SetVerbosity(Log::Warning);
    } else if (v == "error") {
      Log::SetVerbosity(Log::Error);
    } else {
      // Before any logger exists (participants come first): stderr, once per process.
      std::fprintf(stderr, "mnemo: MNEMO_FASTDDS_LOG='%s' is not info, warning or error; Fast DDS's log stays off\n",
                   v.c_str());
    }
  });
}

// Fast DDS keeps loaded profiles process-wide; load each file once.
bool LoadProfilesOnce(const std::string& file, std::string* error) {
  static std::mutex m;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(m);
  if (loaded.count(file)) return true;
  if (!FileExists(file)) {
    *error = "Fast DDS profiles file not found: '" + file + "'";
    return false;
  }
  if (DomainParticipantFactory::get_instance()->load_XML_profiles_file(file) != ReturnCode_t::RETCODE_OK) {
    *error = "Fast DDS could not parse profiles file '" + file + "' (see Fast DDS log above)";
    return false;
  }
  loaded.insert(file);
  return true;
}

}  // namespace

ParticipantOrigin ParseOrigin(const std::vector<uint8_t>& user_data) {
  ParticipantOrigin o;
  const std::string s(user_data.begin(), user_data.end());
  size_t start = 0;
  while (start < s.size()) {
    size_t end = s.find(';', start);
    if (end == std::string::npos) end = s.size();
    const std::string field = s.substr(start, end - start);
    if (field.rfind("host=", 0) == 0) o.host = field.substr(5);
    if (field.rfind("pid=", 0) == 0) o.pid = std::atoi(field.c_str() + 4);
    if (field.rfind("start=", 0) == 0) o.start_ns = std::atoll(field.c_str() + 6);
    if (field == "role=observer") o.observer = true;
    start = end + 1;
  }
  return o;
}

class Participant::Directory : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  struct Entry {
    std::string name;
    ParticipantOrigin origin;
  };
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    const std::string prefix = PrefixHex(info.info.m_guid.guidPrefix);
    std::lock_guard<std::mutex> lock(mutex_);
    if (info.status == Status::DISCOVERED_PARTICIPANT || info.status == Status::CHANGED_QOS_PARTICIPANT) {
      entries_[prefix] = {info.info.m_participantName.to_string(), ParseOrigin(info.info.m_userData.data_vec())};
    } else {
      entries_.erase(prefix);
    }
  }
  // Called inside Fast DDS's discovery of the writer, before it is matched to any reader: a
  // writer's first sample always finds its partition here.
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
    const std::string writer = GuidHex(info.info.guid());
    std::lock_guard<std::mutex> lock(mutex_);
    if (info.status == Status::DISCOVERED_WRITER || info.status == Status::CHANGED_QOS_WRITER) {
      std::string robot;
      for (const auto& name : info.info.m_qos.m_partition.getNames()) {
        const std::string r = RobotOfPartition(name);
        // Partitions of two robots bind it to none it may speak for.
        robot = robot.empty() || robot == r ? r : "\n";
      }
      if (robot.empty()) {
        writer_robots_.erase(writer);
      } else {
        writer_robots_[writer] = robot;
      }
    } else {
      writer_robots_.erase(writer);
    }
  }
  std::string WriterRobot(const std::string& writer_id) const {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = writer_robots_.find(writer_id);
    return it == writer_robots_.end() ? std::string() : it->second;
  }
  /// The entry of writer `writer_id` (WriterIdOf: its first 24 hex digits are its participant's prefix).
  std::optional<Entry> Find(const std::string& writer_id) const {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(writer_id.substr(0, 24));
    if (it == entries_.end()) return std::nullopt;
    return it->second;
  }

 private:
  static std::string PrefixHex(const eprosima::fastrtps::rtps::GuidPrefix_t& p) {
    static const char* kHex = "0123456789abcdef";
    std::string out;
    for (auto b : p.value) {
      out.push_back(kHex[b >> 4]);
      out.push_back(kHex[b & 0xf]);
    }
    return out;
  }
  // As WriterIdOf: the prefix, then the entity id.
  static std::string GuidHex(const eprosima::fastrtps::rtps::GUID_t& g) {
    static const char* kHex = "0123456789abcdef";
    std::string out = PrefixHex(g.guidPrefix);
    for (auto b : g.entityId.value) {
      out.push_back(kHex[b >> 4]);
      out.push_back(kHex[b & 0xf]);
    }
    return out;
  }
  mutable std::mutex mutex_;
  std::map<std::string, Entry> entries_;
  std::map<std::string, std::string> writer_robots_;  // writer id -> robot, for writers in a robot partition
};

double Participant::LeaseDurationS() const {
  const auto& d = participant_->get_qos().wire_protocol().builtin.discovery_config.leaseDuration;
  return d.seconds + d.nanosec * 1e-9;
}

bool Participant::Supersedes(const std::string& successor, const std::string& owner) const {
  if (!directory_ || successor.size() < 24 || owner.size() < 24) return false;
  const auto s = directory_->Find(successor), o = directory_->Find(owner);
  if (!s || !o) return false;
  return !s->name.empty() && s->name == o->name && !s->origin.host.empty() && s->origin.host == o->origin.host &&
         s->origin.pid != o->origin.pid && s->origin.start_ns > o->origin.start_ns && o->origin.start_ns > 0;
}

bool Participant::Present(const std::string& writer) const {
  return !directory_ || directory_->Find(writer).has_value();
}

std::optional<ParticipantOrigin> Participant::OriginOf(const std::string& writer) const {
  if (!directory_) return std::nullopt;
  const auto e = directory_->Find(writer);
  if (!e) return std::nullopt;
  return e->origin;
}

std::string Participant::WriterRobot(const std::string& writer) const {
  return directory_ ? directory_->WriterRobot(writer) : std::string();
}

std::string RobotPartition(const std::string& robot) { return "mnemo.robot." + robot; }

// Not "mnemo.robot.<robot>.host...": readers' "mnemo.robot.*" would match it, and so would the
// permissions' criterion that lets every identity read robot partitions, raw frames included.
std::string RobotFramesPartition(const std::string& robot, const std::string& frames_partition) {
  const std::string tail = frames_partition.rfind("mnemo.", 0) == 0 ? frames_partition.substr(6) : frames_partition;
  return "mnemo.frames." + robot + "." + tail;
}

std::string RobotOfPartition(const std::string& partition) {
  for (const std::string prefix : {"mnemo.robot.", "mnemo.frames."}) {
    if (partition.rfind(prefix, 0) != 0) continue;
    const std::string rest = partition.substr(prefix.size());
    const std::string robot = rest.substr(0, rest.find('.'));
    // A pattern ("mnemo.robot.*", a reader's) names no robot.
    if (robot.empty() || robot.find_first_of("*?[]") != std::string::npos) return "";
    return robot;
  }
  return "";
}

std::string LocalFramesPartition() {
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  return "mnemo.host." + std::string(host);
}

std::string DefaultProfilesFile() {
  if (const char* env = std::getenv("MNEMO_DDS_PROFILES"); env && *env) return env;
  return paths::DataPath("fastdds/mnemo_profiles.xml");
}

bool ParseInitialPeers(const std::string& peers, std::vector<std::pair<std::string, uint16_t>>* out, std::string* error) {
  size_t start = 0;
  while (start <= peers.size()) {
    size_t end = peers.find_first_of(",;", start);
    if (end == std::string::npos) end = peers.size();
    std::string entry = peers.substr(start, end - start);
    entry.erase(0, entry.find_first_not_of(" \t"));
    entry.erase(entry.find_last_not_of(" \t") + 1);
    start = end + 1;
    if (entry.empty()) continue;
    std::string ip = entry;
    long port = 0;
    if (const size_t colon = entry.find(':'); colon != std::string::npos) {
      ip = entry.substr(0, colon);
      char* rest = nullptr;
      port = std::strtol(entry.c_str() + colon + 1, &rest, 10);
      if (*rest != '\0' || port < 1 || port > 65535) {
        *error = "initial peer '" + entry + "': the port must be a number in [1, 65535]";
        return false;
      }
    }
    if (!eprosima::fastrtps::rtps::IPLocator::isIPv4(ip)) {
      *error = "initial peer '" + entry + "' is not an IPv4 address (ip or ip:port)";
      return false;
    }
    out->emplace_back(ip, static_cast<uint16_t>(port));
  }
  return true;
}

bool Ros2FromEnvironment() {
  const char* env = std::getenv("MNEMO_ROS2");
  return env && (std::string(env) == "1" || std::string(env) == "true");
}

std::string ToolSecurityIdentity(const std::string& fallback) {
  if (const char* env = std::getenv("MNEMO_SECURITY_IDENTITY"); env && *env) return env;
  return fallback;
}

bool SecurityProperties(const std::string& keystore, const std::string& identity,
                        std::vector<std::pair<std::string, std::string>>* properties, std::string* error) {
  if (identity.empty() || identity.find('/') != std::string::npos || identity == "..") {
    *error = "security identity must be a plain name, got '" + identity + "'";
    return false;
  }
  const std::string id_dir = keystore + "/identities/" + identity;
  const std::pair<const char*, std::string> files[] = {
      {"identity_ca", keystore + "/ca.cert.pem"},          {"identity_certificate", id_dir + "/cert.pem"},
      {"private_key", id_dir + "/key.pem"},                {"permissions_ca", keystore + "/ca.cert.pem"},
      {"governance", keystore + "/governance.p7s"},        {"permissions", id_dir + "/permissions.p7s"}};
  for (const auto& [what, path] : files) {
    if (!FileExists(path)) {
      *error = "security keystore '" + keystore + "' has no " + what + " for identity '" + identity + "': '" + path +
               "' is missing (make one with tools/make-keystore)";
      return false;
    }
  }
  auto put = [&](std::string k, std::string v) { properties->emplace_back(std::move(k), std::move(v)); };
  put("dds.sec.auth.plugin", "builtin.PKI-DH");
  put("dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + files[0].second);
  put("dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + files[1].second);
  put("dds.sec.auth.builtin.PKI-DH.private_key", "file://" + files[2].second);
  put("dds.sec.access.plugin", "builtin.Access-Permissions");
  put("dds.sec.access.builtin.Access-Permissions.permissions_ca", "file://" + files[3].second);
  put("dds.sec.access.builtin.Access-Permissions.governance", "file://" + files[4].second);
  put("dds.sec.access.builtin.Access-Permissions.permissions", "file://" + files[5].second);
  put("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  return true;
}

eprosima::fastdds::dds::Publisher* Participant::PublisherFor(const TopicSpec& spec) {
  return IsRawFrames(spec.qos) ? frames_publisher_ : publisher_;
}

eprosima::fastdds::dds::Subscriber* Participant::SubscriberFor(const TopicSpec& spec) {
  return IsRawFrames(spec.qos) ? frames_subscriber_ : subscriber_;
}

bool Participant::ConfigureQos(eprosima::fastdds::dds::DomainParticipantQos& qos, std::string* error) {
  const ParticipantOptions options = options_;  // as given; options_ takes what the environment adds
  qos.name(options.name);
  if (!options_.ros2 && options.ros2_from_env) options_.ros2 = Ros2FromEnvironment();
  {
    char host[256] = {0};
    gethostname(host, sizeof(host) - 1);
    const int64_t start_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                 std::chrono::system_clock::now().time_since_epoch()).count();
    std::string origin = "host=" + std::string(host) + ";pid=" + std::to_string(getpid()) + ";start=" + std::to_string(start_ns);
    if (options.observer) origin += ";role=observer";
    // rmw_cyclonedds puts a participant into its graph only when its USER_DATA has an enclave
    // (rmw_node.cpp handle_DCPSParticipant); "/" is ROS 2's default enclave.
    if (options_.ros2) origin += ";enclave=/;";
    qos.user_data().data_vec(std::vector<uint8_t>(origin.begin(), origin.end()));
  }
  if (options.lease_duration_s > 0) {
    auto& d = qos.wire_protocol().builtin.discovery_config;
    d.leaseDuration = eprosima::fastrtps::Duration_t(options.lease_duration_s);
    d.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(options.lease_duration_s / 3);
  }
  if (options.statistics) {
    // Every statistics topic Fast DDS 2.9 has (fastdds/statistics/topic_names.hpp).
    qos.properties().properties().emplace_back(
        "fastdds.statistics",
        "HISTORY_LATENCY_TOPIC;NETWORK_LATENCY_TOPIC;PUBLICATION_THROUGHPUT_TOPIC;SUBSCRIPTION_THROUGHPUT_TOPIC;"
        "RTPS_SENT_TOPIC;RTPS_LOST_TOPIC;HEARTBEAT_COUNT_TOPIC;ACKNACK_COUNT_TOPIC;NACKFRAG_COUNT_TOPIC;"
        "GAP_COUNT_TOPIC;DATA_COUNT_TOPIC;RESENT_DATAS_TOPIC;SAMPLE_DATAS_TOPIC;PDP_PACKETS_TOPIC;EDP_PACKETS_TOPIC;"
        "DISCOVERY_TOPIC;PHYSICAL_DATA_TOPIC");
  }
  if (options_.security_keystore.empty() && options.security_from_env) {
    if (const char* env = std::getenv("MNEMO_SECURITY_KEYSTORE"); env && *env) options_.security_keystore = env;
  }
  if (!options_.security_keystore.empty()) {
    if (options_.ros2) {
      // The keystore's governance and permissions name mnemo/* topics; ROS 2 mode's are rt/...
      // (and ROS 2's SROS2 keystores are made by ros2 security, not tools/make-keystore).
      *error = "ROS 2 naming (service.dds.ros2 / --ros2 / MNEMO_ROS2) cannot be used with DDS-Security on: the "
               "keystore's permissions name mnemo/* topics, not rt/mnemo/*";
      return false;
    }
    if (options.statistics) {
      // Measured: the _fastdds_statistics_* writers match no governance rule, Fast DDS 2.9 logs
      // that for each and then crashes (SIGSEGV) in the participant.
      *error = "Fast DDS statistics cannot be used with security on (its topics have no access rule; Fast DDS 2.9 "
               "crashes on them): switch off service.dds.statistics / --statistics";
      return false;
    }
    if (options_.security_identity.empty()) options_.security_identity = ToolSecurityIdentity();
    // "camera_source.robot_0": a robot's own identity, whose permissions let it write in its
    // robot's partitions only (tools/make-keystore --robot).
    if (const auto dot = options_.security_identity.find('.'); dot != std::string::npos) {
      bound_robot_ = options_.security_identity.substr(dot + 1);
      if (std::string why; !ValidRobotId(bound_robot_, &why)) {
        *error = "security identity '" + options_.security_identity + "': its robot id " + why;
        return false;
      }
    }
    std::vector<std::pair<std::string, std::string>> props;
    if (!SecurityProperties(options_.security_keystore, options_.security_identity, &props, error)) return false;
    for (auto& [k, v] : props) qos.properties().properties().emplace_back(k, v);
  }
  if (options_.ros2 && qos.transport().listen_socket_buffer_size == 0) {
    // ROS 2 images (a driver's, the mirrors' for ROS 2 tools) come by UDP from another vendor's
    // DDS (no shared memory across vendors), 64 datagrams of 14 kB per 640x480 colour image from
    // Cyclone DDS. The kernel's default 208 kB socket buffer overflowed: measured, a reliable
    // reader got 80 of 142 colour and 49 of 142 depth images from a 30 Hz Cyclone camera. The
    // kernel caps it at net.core.rmem_max.
    qos.transport().listen_socket_buffer_size = kRos2ListenSocketBuffer;
  }
  UnicastOverUdpOnly(&qos);  // after the security properties: a secured participant is left alone
  const bool one_channel = OneMetatrafficChannel(&qos);
  std::string peers = options.initial_peers;
  if (const char* env = std::getenv("MNEMO_INITIAL_PEERS"); peers.empty() && env) peers = env;
  // Without multicast, a secured participant finds its peers by unicast: those it was given, else
  // this host's, on loopback at the discovery ports of the domain's first kLocalSecuredPeers
  // participants (explicit ports: the UDP transport's own expansion covers only 4 by default).
  if (one_channel && peers.empty() && qos.wire_protocol().builtin.initialPeersList.empty()) {
    peers = LocalDiscoveryPeers(static_cast<uint32_t>(options.domain_id), qos.wire_protocol().port);
  }
  if (!peers.empty()) {
    std::vector<std::pair<std::string, uint16_t>> list;
    if (!ParseInitialPeers(peers, &list, error)) return false;
    auto& initial = qos.wire_protocol().builtin.initialPeersList;
    initial.clear();
    for (const auto& [ip, port] : list) {
      eprosima::fastrtps::rtps::Locator_t l;
      l.kind = LOCATOR_KIND_UDPv4;
      eprosima::fastrtps::rtps::IPLocator::setIPv4(l, ip);
      l.port = port;
      initial.push_back(l);
    }
  }
  return true;
}

bool Participant::CreatePublishersAndSubscribers(std::string* error) {
  const ParticipantOptions& options = options_;
  // Raw frames in a partition of their host's: measured on two network namespaces joined by a
  // veth pair, an off-board reader in the default partition matches no raw-frame writer and pulls
  // nothing across the link, while the robot's own memory (same host, same partition) still gets
  // them by data-sharing. A partition is a filter, not a wall: with DDS-Security's permissions it
  // becomes one (governance can restrict partitions per subject).
  if (options_.frames_partition.empty()) options_.frames_partition = LocalFramesPartition();
  eprosima::fastdds::dds::PublisherQos pq = eprosima::fastdds::dds::PUBLISHER_QOS_DEFAULT;
  eprosima::fastdds::dds::SubscriberQos sq = eprosima::fastdds::dds::SUBSCRIBER_QOS_DEFAULT;
  eprosima::fastdds::dds::PublisherQos fpq = eprosima::fastdds::dds::PUBLISHER_QOS_DEFAULT;
  eprosima::fastdds::dds::SubscriberQos fsq = eprosima::fastdds::dds::SUBSCRIBER_QOS_DEFAULT;
  fsq.partition().push_back(options_.frames_partition.c_str());
  if (!bound_robot_.empty()) {
    // A robot's identity writes in its robot's partitions only (its permissions allow no other).
    pq.partition().push_back(RobotPartition(bound_robot_).c_str());
    fpq.partition().push_back(RobotFramesPartition(bound_robot_, options_.frames_partition).c_str());
  } else {
    fpq.partition().push_back(options_.frames_partition.c_str());
  }
  if (!options_.security_keystore.empty()) {
    // With security, readers also read every robot's partitions ("" keeps the default one).
    sq.partition().push_back("");
    sq.partition().push_back(RobotPartition("*").c_str());
    fsq.partition().push_back(RobotFramesPartition("*", options_.frames_partition).c_str());
  }
  publisher_ = participant_->create_publisher(pq);
  subscriber_ = participant_->create_subscriber(sq);
  frames_publisher_ = participant_->create_publisher(fpq);
  frames_subscriber_ = participant_->create_subscriber(fsq);
  if (!publisher_ || !subscriber_ || !frames_publisher_ || !frames_subscriber_) {
    *error = "Fast DDS could not create a publisher/subscriber";
    return false;
  }
  if (options.use_qos_profiles) {
    // Checked once here so that a missing profile is a start-up error, not a silent default.
    for (QosClass c : kAllQosClasses) {
      DataWriterQos wq;
      DataReaderQos rq;
      if (publisher_->get_datawriter_qos_from_profile(std::string(WriterProfile(c)), wq) != ReturnCode_t::RETCODE_OK ||
          subscriber_->get_datareader_qos_from_profile(std::string(ReaderProfile(c)), rq) != ReturnCode_t::RETCODE_OK) {
        *error = "profiles file '" + options_.profiles_file + "' lacks " + std::string(WriterProfile(c)) + " or " +
                 std::string(ReaderProfile(c));
        return false;
      }
    }
  }
  return true;
}

std::unique_ptr<Participant> Participant::Create(const ParticipantOptions& options, std::string* error) {
  ApplyFastDdsLogLevelOnce();
  std::unique_ptr<Participant> p(new Participant(options));
  auto* factory = DomainParticipantFactory::get_instance();
  DomainParticipantQos qos = factory->get_default_participant_qos();
  if (options.use_qos_profiles || !options.profile.empty()) {
    if (p->options_.profiles_file.empty()) p->options_.profiles_file = DefaultProfilesFile();
    if (!LoadProfilesOnce(p->options_.profiles_file, error)) return nullptr;
  }
  if (!options.profile.empty() &&
      factory->get_participant_qos_from_profile(options.profile, qos) != ReturnCode_t::RETCODE_OK) {
    *error = "no participant profile '" + options.profile + "' in '" + p->options_.profiles_file + "'";
    return nullptr;
  }
  if (!p->ConfigureQos(qos, error)) return nullptr;
  // A service's participant keeps a directory of the participants it discovers (Supersedes); a
  // tool brings its own listener. Either way the mask is none: only discovery reaches it.
  eprosima::fastdds::dds::DomainParticipantListener* listener = options.listener;
  if (!listener) {
    p->directory_ = std::make_unique<Directory>();
    listener = p->directory_.get();
  }
  p->participant_ = factory->create_participant(options.domain_id, qos, listener, eprosima::fastdds::dds::StatusMask::none());
  if (!p->participant_) {
    *error = "Fast DDS could not create a participant on domain " + std::to_string(options.domain_id);
    if (!p->options_.security_keystore.empty()) {
      *error += " with identity '" + p->options_.security_identity + "' of keystore '" + p->options_.security_keystore +
                "' (Fast DDS's log above says which check failed: a certificate or permissions not signed by the "
                "keystore's CA, expired, or for another subject)";
    }
    return nullptr;
  }
  if (!p->CreatePublishersAndSubscribers(error)) return nullptr;
  return p;
}

Participant::Participant(const ParticipantOptions& o) : options_(o) {}

Participant::~Participant() {
  announcer_.reset();  // its writer before the entities it lives in
  if (!participant_) return;
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

eprosima::fastdds::dds::Topic* Participant::GetTopic(const TopicSpec& spec,
                                                     eprosima::fastdds::dds::TypeSupport type,
                                                     std::string* error) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (IsRos2Topic(spec) && !options_.ros2) {
    *error = "topic " + std::string(spec.name) + " is a ROS 2 topic: only in ROS 2 mode (service.dds.ros2, --ros2)";
    return nullptr;
  }
  if (auto it = topics_.find(spec.name); it != topics_.end()) {
    // One type support per type name and participant: a raw (bytes) endpoint on a topic this
    // participant already uses with the generated type, or the reverse, would decode one into
    // the other's sample (seen: a crash in a RawReader on mnemo/types beside the type announcer).
    const auto registered = participant_->find_type(DdsTypeName(spec));
    if (registered.get() && typeid(*registered.get()) != typeid(*type.get())) {
      *error = "topic " + std::string(spec.name) + " is already used with another type support of " +
               std::string(spec.type) + " in this participant (raw and typed endpoints cannot share a participant)";
      return nullptr;
    }
    return it->second;
  }
  // Never put XTypes TypeObject/TypeInformation on the wire (Fast-DDS#2926's workaround): Fast
  // DDS 2.9's makes Cyclone DDS 0.10 drop every endpoint and crashes Fast DDS participants that
  // lack the types (Fast-DDS#3296). Tools get the IDL from mnemo/types instead.
  type->auto_fill_type_information(false);
  type->auto_fill_type_object(false);
  if (type.get_type_name() != spec.type) {
    *error = "topic " + std::string(spec.name) + " expects type " + std::string(spec.type) + ", got " +
             type.get_type_name();
    return nullptr;
  }
  const std::string dds_type = DdsTypeName(spec);
  if (dds_type != spec.type) {
    // ROS 2 naming: the same CDR under ROS 2's type name, and no key (ROS 2 topics have none:
    // Fast DDS makes NO_KEY endpoints of a type without getKey, which is what a ROS 2 reader
    // matches).
    type->setName(dds_type.c_str());
    type->m_isGetKeyDefined = false;
  }
  if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
    *error = "could not register type " + dds_type;
    return nullptr;
  }
  const std::string dds_topic = DdsTopicName(spec);
  auto* topic = participant_->create_topic(dds_topic, dds_type, eprosima::fastdds::dds::TOPIC_QOS_DEFAULT);
  if (!topic) {
    *error = "could not create topic " + dds_topic;
    return nullptr;
  }
  topics_.emplace(std::string(spec.name), topic);
  return topic;
}

std::string Participant::DdsTopicName(const TopicSpec& spec) const {
  if (auto it = remaps_.find(spec.name); it != remaps_.end()) return it->second;
  if (!options_.ros2 || IsRos2Topic(spec) || KeepsMnemoName(spec)) return std::string(spec.name);
  return ros2::DdsTopicName(spec.name);
}

std::string Participant::DdsTypeName(const TopicSpec& spec) const {
  if (!options_.ros2 || IsRos2Topic(spec) || KeepsMnemoName(spec)) return std::string(spec.type);
  return ros2::DdsTypeName(spec.type);
}

void Participant::Remap(std::string_view spec_name, std::string dds_name) {
  std::lock_guard<std::mutex> lock(mutex_);
  remaps_[std::string(spec_name)] = std::move(dds_name);
}

namespace {
template <class Qos>
void AdaptQos(const TopicSpec& spec, const std::string& type_hash, Qos* qos) {
  // Every endpoint says its type's hash, as rmw does on Iron and later (rmw_dds_common
  // encode_type_hash_for_user_data_qos); without it, every ROS 2 node logs a warning per endpoint.
  if (!type_hash.empty()) {
    const std::string user_data = ros2::TypeHashUserData(type_hash);
    qos->user_data().data_vec(std::vector<uint8_t>(user_data.begin(), user_data.end()));
  }
  if (spec.qos == QosClass::kState) {
    qos->history().kind = eprosima::fastdds::dds::KEEP_LAST_HISTORY_QOS;
    qos->history().depth = kRos2StateDepth;
  }
}
}  // namespace

void Participant::AdaptForRos2(const TopicSpec& spec, DataWriterQos* qos) const {
  if (options_.ros2) AdaptQos(spec, ros2::TypeHashOf(DdsTypeName(spec)), qos);
}

void Participant::AdaptForRos2(const TopicSpec& spec, DataReaderQos* qos) const {
  if (options_.ros2) AdaptQos(spec, ros2::TypeHashOf(DdsTypeName(spec)), qos);
}

DataWriterQos Participant::WriterQos(QosClass qos) const {
  DataWriterQos q = publisher_->get_default_datawriter_qos();
  if (options_.use_qos_profiles) publisher_->get_datawriter_qos_from_profile(std::string(WriterProfile(qos)), q);
  return q;
}

DataReaderQos Participant::JournalReplayQos() const {
  DataReaderQos q = ReaderQos(QosClass::kJournal);
  q.durability().kind = eprosima::fastdds::dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  return q;
}

DataReaderQos Participant::ReaderQos(QosClass qos) const {
  DataReaderQos q = subscriber_->get_default_datareader_qos();
  if (options_.use_qos_profiles) subscriber_->get_datareader_qos_from_profile(std::string(ReaderProfile(qos)), q);
  return q;
}

}  // namespace mnemo::dds
