// The stack's participants keep unicast off Fast DDS's SHM transport (UnicastOverUdpOnly) and
// must still be found by, and find, a stock Fast DDS participant, whose discovery on this host
// goes by SHM multicast (loopback has no multicast).
#include "dds/participant.h"

#include <fnmatch.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <map>
#include <mutex>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <gtest/gtest.h>

#include "dds/endpoint.h"
#include "dds/topics.h"
#include "dds_test_support.h"
#include "mnemo/msg/trainingPubSubTypes.h"

namespace mnemo::dds {
namespace {

using namespace std::chrono_literals;
using eprosima::fastdds::dds::DomainParticipant;
using eprosima::fastdds::dds::DomainParticipantFactory;
using eprosima::fastrtps::rtps::Locator_t;
using eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;

// The locators each discovered participant announced, by participant name.
struct Announced {
  std::vector<Locator_t> meta_unicast, meta_multicast, user_unicast;
};
class Recorder : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_participant_discovery(DomainParticipant*, ParticipantDiscoveryInfo&& info) override {
    if (info.status != ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) return;
    Announced a;
    for (const auto& l : info.info.metatraffic_locators.unicast) a.meta_unicast.push_back(l);
    for (const auto& l : info.info.metatraffic_locators.multicast) a.meta_multicast.push_back(l);
    for (const auto& l : info.info.default_locators.unicast) a.user_unicast.push_back(l);
    std::lock_guard<std::mutex> lock(m_);
    seen_[info.info.m_participantName.to_string()] = a;
    cv_.notify_all();
  }
  void onParticipantAuthentication(DomainParticipant*, eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    std::lock_guard<std::mutex> lock(m_);
    authorized_ += info.status == info.AUTHORIZED_PARTICIPANT;
    cv_.notify_all();
  }
  bool WaitForAuthorized(int n) {
    std::unique_lock<std::mutex> lock(m_);
    return cv_.wait_for(lock, 20s, [&] { return authorized_ >= n; });
  }
  bool WaitFor(const std::string& name, Announced* out) {
    std::unique_lock<std::mutex> lock(m_);
    if (!cv_.wait_for(lock, 20s, [&] { return seen_.count(name) > 0; })) return false;
    *out = seen_[name];
    return true;
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::map<std::string, Announced> seen_;
  int authorized_ = 0;
};

size_t CountKind(const std::vector<Locator_t>& ls, int32_t kind) {
  size_t n = 0;
  for (const auto& l : ls) n += l.kind == kind;
  return n;
}

// Robot partitions parse back to their robot; host partitions, readers' patterns and others name
// none. A robot's frames partition must not fall under "mnemo.robot.*", the pattern every
// identity may read (docs/operations/security.md).
TEST(Participants, RobotPartitionsNameTheirRobotAndFramesPartitionsStayOutOfTheReadersPattern) {
  EXPECT_EQ(RobotPartition("robot_0"), "mnemo.robot.robot_0");
  EXPECT_EQ(RobotFramesPartition("robot_0", "mnemo.host.box"), "mnemo.frames.robot_0.host.box");
  EXPECT_EQ(RobotOfPartition("mnemo.robot.robot_0"), "robot_0");
  EXPECT_EQ(RobotOfPartition("mnemo.frames.robot-7.host.box"), "robot-7");
  for (const std::string none : {"", "mnemo.host.box", "mnemo.robot.*", "mnemo.frames.*.host.box", "mnemo.robot.",
                                 "other.robot.robot_0"}) {
    EXPECT_EQ(RobotOfPartition(none), "") << none;
  }
  EXPECT_NE(fnmatch("mnemo.robot.*", RobotFramesPartition("robot_0", "mnemo.host.box").c_str(), 0), 0);
  EXPECT_EQ(fnmatch("mnemo.frames.*", RobotFramesPartition("robot_0", "mnemo.host.box").c_str(), 0), 0);
}

TEST(Participants, UnicastGoesByUdpAndAStockFastDdsPeerAndTheStackFindEachOther) {
  Recorder ours_saw, stock_saw;
  ParticipantOptions o;
  o.domain_id = test::TestDomain();
  o.name = "mnemo/test/ours";
  o.listener = &ours_saw;
  std::string error;
  auto ours = Participant::Create(o, &error);
  ASSERT_TRUE(ours) << error;

  auto* factory = DomainParticipantFactory::get_instance();
  auto qos = factory->get_default_participant_qos();  // Fast DDS's defaults: UDPv4 + SHM
  qos.name("stock");
  DomainParticipant* stock = factory->create_participant(o.domain_id, qos, &stock_saw);
  ASSERT_NE(stock, nullptr);

  Announced a_ours, a_stock;
  ASSERT_TRUE(stock_saw.WaitFor("mnemo/test/ours", &a_ours)) << "a stock participant did not discover ours";
  ASSERT_TRUE(ours_saw.WaitFor("stock", &a_stock)) << "ours did not discover a stock participant";
  factory->delete_participant(stock);

  EXPECT_EQ(CountKind(a_ours.meta_unicast, LOCATOR_KIND_SHM), 0u);
  EXPECT_EQ(CountKind(a_ours.user_unicast, LOCATOR_KIND_SHM), 0u);
  EXPECT_GE(CountKind(a_ours.meta_unicast, LOCATOR_KIND_UDPv4), 1u);
  EXPECT_GE(CountKind(a_ours.user_unicast, LOCATOR_KIND_UDPv4), 1u);
  // The stock peer keeps SHM unicast; its SHM locators carry Fast DDS's host id (address bytes
  // 1-2), which ours recomputes for its SHM multicast locator: a wrong one would make every SHM
  // transport on the host ignore it. (Multicast locators are not announced: Fast DDS avoids
  // builtin multicast once unicast is known.)
  ASSERT_GE(CountKind(a_stock.meta_unicast, LOCATOR_KIND_SHM), 1u);
  for (const auto& l : a_stock.meta_unicast) {
    if (l.kind != LOCATOR_KIND_SHM) continue;
    EXPECT_EQ(l.address[1], static_cast<uint8_t>(FastDdsHostId()));
    EXPECT_EQ(l.address[2], static_cast<uint8_t>(FastDdsHostId() >> 8));
  }
}

TEST(Participants, UnicastOverUdpOnlyLeavesAProfileWithoutShmOrWithItsOwnLocatorsAlone) {
  eprosima::fastdds::dds::DomainParticipantQos udp_only;
  udp_only.transport().use_builtin_transports = false;
  udp_only.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
  UnicastOverUdpOnly(&udp_only);
  EXPECT_TRUE(udp_only.wire_protocol().builtin.metatrafficUnicastLocatorList.empty());
  EXPECT_TRUE(udp_only.wire_protocol().default_unicast_locator_list.empty());

  eprosima::fastdds::dds::DomainParticipantQos own;  // builtin transports (SHM among them)
  Locator_t l;
  l.kind = LOCATOR_KIND_UDPv4;
  l.port = 7777;
  own.wire_protocol().default_unicast_locator_list.push_back(l);
  UnicastOverUdpOnly(&own);
  EXPECT_TRUE(own.wire_protocol().builtin.metatrafficUnicastLocatorList.empty());
  EXPECT_EQ(own.wire_protocol().default_unicast_locator_list.size(), 1u);
}

// A secured participant keeps SHM unicast (README, "Restarts after SIGKILL"), whoever calls this.
TEST(Participants, UnicastOverUdpOnlyLeavesASecuredParticipantAlone) {
  eprosima::fastdds::dds::DomainParticipantQos plain, secured;  // builtin transports (SHM among them)
  secured.properties().properties().emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  UnicastOverUdpOnly(&plain);
  UnicastOverUdpOnly(&secured);
  EXPECT_FALSE(plain.wire_protocol().builtin.metatrafficUnicastLocatorList.empty()) << "the plain one is the control";
  EXPECT_TRUE(secured.wire_protocol().builtin.metatrafficUnicastLocatorList.empty());
  EXPECT_TRUE(secured.wire_protocol().builtin.metatrafficMulticastLocatorList.empty());
  EXPECT_TRUE(secured.wire_protocol().default_unicast_locator_list.empty());
}

// A secured participant reads all its discovery and handshake traffic on one UDP socket (Fast DDS
// 2.9.1's unlocked SecurityManager temporaries; participant.h), and still finds, and authenticates
// with, a secured peer on this host by its loopback initial peers.
TEST(Participants, ASecuredParticipantHasOneMetatrafficChannelAndStillFindsItsLocalPeers) {
  std::string error;
  eprosima::fastdds::dds::DomainParticipantQos plain, secured, own;  // builtin transports
  secured.properties().properties().emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  own = secured;
  Locator_t mine;
  mine.kind = LOCATOR_KIND_UDPv4;
  mine.port = 7777;
  own.wire_protocol().builtin.metatrafficUnicastLocatorList.push_back(mine);
  EXPECT_FALSE(OneMetatrafficChannel(&plain));
  EXPECT_TRUE(plain.wire_protocol().builtin.metatrafficUnicastLocatorList.empty()) << "the plain one is the control";
  EXPECT_TRUE(OneMetatrafficChannel(&secured));
  ASSERT_EQ(secured.wire_protocol().builtin.metatrafficUnicastLocatorList.size(), 1u);
  EXPECT_EQ(secured.wire_protocol().builtin.metatrafficUnicastLocatorList.begin()->kind, LOCATOR_KIND_UDPv4);
  EXPECT_TRUE(secured.wire_protocol().builtin.metatrafficMulticastLocatorList.empty());
  EXPECT_FALSE(OneMetatrafficChannel(&own)) << "a profile's own locators are kept";
  EXPECT_EQ(own.wire_protocol().builtin.metatrafficUnicastLocatorList.size(), 1u);
  // Where such a participant looks for its local peers: loopback, the RTPS well-known unicast
  // discovery ports 7400 + 250 domain + 10 + 2 id, for the first kLocalSecuredPeers ids.
  std::vector<std::pair<std::string, uint16_t>> local;
  ASSERT_TRUE(ParseInitialPeers(LocalDiscoveryPeers(3), &local, &error)) << error;
  ASSERT_EQ(local.size(), kLocalSecuredPeers);
  EXPECT_EQ(local.front(), (std::pair<std::string, uint16_t>{"127.0.0.1", 8160}));
  EXPECT_EQ(local.back().second, 8160 + 2 * (kLocalSecuredPeers - 1));

  const std::string keystore = test::MakeKeystore("keystore");
  Recorder a_saw, b_saw;
  std::vector<std::unique_ptr<Participant>> peers;
  for (auto* rec : {&a_saw, &b_saw}) {
    ParticipantOptions o;
    o.domain_id = test::TestDomain();
    o.name = rec == &a_saw ? "mnemo/test/secured-a" : "mnemo/test/secured-b";
    o.listener = rec;
    o.security_from_env = false;
    o.security_keystore = keystore;
    o.security_identity = "monitor";
    peers.push_back(Participant::Create(o, &error));
    ASSERT_TRUE(peers.back()) << error;
  }
  Announced b;
  ASSERT_TRUE(a_saw.WaitFor("mnemo/test/secured-b", &b)) << "no discovery without multicast";
  EXPECT_TRUE(b.meta_multicast.empty());
  EXPECT_EQ(CountKind(b.meta_unicast, LOCATOR_KIND_UDPv4), b.meta_unicast.size());
  EXPECT_EQ(b.meta_unicast.size(), 1u);
  EXPECT_TRUE(a_saw.WaitForAuthorized(1));
  EXPECT_TRUE(b_saw.WaitForAuthorized(1));
}

// A tool's participant (mnemo record, echo) says so in its USER_DATA, and a writer tells its
// readers apart: the trainer's wait for the workers' readers counts no recorder's.
TEST(Participants, AToolsReadersAreKnownAsAnObserversToTheWritersTheyMatch) {
  std::string error;
  ParticipantOptions o;
  o.domain_id = test::TestDomain();
  o.name = "mnemo/test/trainer";
  auto trainer = Participant::Create(o, &error);
  ASSERT_TRUE(trainer) << error;
  o.name = "mnemo/test/worker";
  auto worker = Participant::Create(o, &error);
  ASSERT_TRUE(worker) << error;
  o.name = "mnemo/test/recorder";
  o.observer = true;
  auto recorder = Participant::Create(o, &error);
  ASSERT_TRUE(recorder) << error;
  auto writer = Writer<msg::EpisodeAssignmentPubSubType>::Create(*trainer, topics::kAssignments, &error);
  ASSERT_TRUE(writer) << error;
  auto heard = [](const msg::EpisodeAssignment&) {};
  auto recorded = Reader<msg::EpisodeAssignmentPubSubType>::Create(*recorder, topics::kAssignments, heard, &error);
  ASSERT_TRUE(recorded) << error;
  auto worked = Reader<msg::EpisodeAssignmentPubSubType>::Create(*worker, topics::kAssignments, heard, &error);
  ASSERT_TRUE(worked) << error;
  ASSERT_TRUE(writer->WaitForMatched(2, 30s));
  auto observers = [&] {
    std::vector<bool> out;
    for (const auto& r : writer->matched_readers()) {
      const auto origin = trainer->OriginOf(r);
      EXPECT_TRUE(origin) << r;
      if (origin) EXPECT_EQ(origin->pid, getpid());
      out.push_back(origin && origin->observer);
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  EXPECT_EQ(observers(), (std::vector<bool>{false, true}));
  recorded.reset();
  ASSERT_TRUE(writer->WaitForMatchedAtMost(1, 30s));
  EXPECT_EQ(observers(), (std::vector<bool>{false}));
}

}  // namespace
}  // namespace mnemo::dds
