#pragma once
// One DomainParticipant per process (Fast DDS discovery and transport threads are per
// participant; more of them only cost memory and discovery traffic). QoS comes from the XML
// profiles in deploy/fastdds/, looked up by the topic's QoS class.
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "dds/contract.h"
#include "dds/topics.h"

namespace mnemo::dds {

class TypeAnnouncer;
/// Defined with TypeAnnouncer (type_announcer.cc), so this header need not know it.
struct TypeAnnouncerDeleter {
  void operator()(TypeAnnouncer* a) const;
};

struct ParticipantOptions {
  int domain_id = 0;
  /// Fast DDS XML file; empty: DefaultProfilesFile().
  std::string profiles_file;
  /// Participant profile in that file.
  std::string profile = "mnemo.participant.local";
  /// Shown to DDS tools (participant name).
  std::string name = "mnemo";
  /// False: every endpoint gets Fast DDS's default QoS instead of the class's profile, and the
  /// participant its default QoS too. Only the transport benchmark's baseline wants this.
  bool use_qos_profiles = true;
  /// How long peers keep this participant after it stops announcing itself (a crash, a cut
  /// link), seconds; it announces every third of it. 0: the profile's (Fast DDS: 20 s).
  double lease_duration_s = 0;
  /// Fast DDS statistics writers (every _fastdds_statistics_* topic), for Fast DDS Monitor.
  bool statistics = false;
  /// Publish the IDL of each type this participant writes on mnemo/types (see topics.h).
  bool announce_types = true;
  /// A tool that watches or plays (mnemo record, echo, hz, topics, health, play): said in its
  /// USER_DATA ("role=observer"), so that the stack's waits for its own readers
  /// (WriterBase::matched_readers, Participant::OriginOf) do not count this one's.
  bool observer = false;
  /// The DDS partition raw frames (mnemo/camera/frames) are written and read in; every other
  /// topic uses the default partition. Empty: LocalFramesPartition(), this host's own, so raw
  /// frames reach only readers on the same host unless a reader elsewhere names the robot's
  /// partition on purpose (compressed frames are what crosses hosts).
  std::string frames_partition;
  /// DDS-Security keystore (made by tools/make-keystore). Empty: $MNEMO_SECURITY_KEYSTORE; both
  /// empty: no security. With one, the participant authenticates (PKI-DH), is held to its
  /// identity's signed permissions and encrypts mnemo's topics (AES-GCM-GMAC), and it talks only
  /// to participants that do the same.
  std::string security_keystore;
  /// False: an empty security_keystore means security off even when the variable is set.
  bool security_from_env = true;
  /// The identity in the keystore (identities/<name>/): whose certificate and permissions this
  /// participant uses. A service sets its name; empty: ToolSecurityIdentity().
  std::string security_identity;
  /// Unicast discovery peers, "ip[:port]" separated by commas: where to look for other
  /// participants instead of multicast (the secured split: Fast DDS 2.9's discovery server has no
  /// security). A bare ip covers the first participants of each host (profile
  /// mnemo.participant.peers: 16 per host). Empty: $MNEMO_INITIAL_PEERS; both empty: the profile's.
  std::string initial_peers;
  /// Told of every participant, writer and reader discovered (`mnemo topics`). Borrowed: it
  /// must outlive the Participant. Set at creation so that no discovery is missed.
  eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr;
  /// ROS 2 naming (docs/operations/ros2.md): mnemo's topics as "rt/mnemo/..." with the types
  /// "mnemo_msgs::msg::dds_::X_", unkeyed (ROS 2 topics have no keys, and a keyed writer matches no
  /// unkeyed reader), state topics kept KEEP_LAST kRos2StateDepth instead of 1 per key, and every
  /// endpoint's USER_DATA "typehash=RIHS01_...;" (REP 2011). Raw frames keep their name and type.
  /// False: $MNEMO_ROS2 (set by `mnemo --ros2`) switches it on when it is "1" or "true".
  bool ros2 = false;
  /// False: ros2 false means off even when the variable is set.
  bool ros2_from_env = true;
};

/// The history depth of state topics in ROS 2 mode. Unkeyed, KEEP_LAST 1 would hand a late joiner
/// only the newest sample of any robot; this many keeps the newest of up to this many robots (and
/// every type on mnemo/types). The memory serves at most 64 robots by default (max_robots).
inline constexpr int32_t kRos2StateDepth = 64;

/// The UDP receive buffer of a participant in ROS 2 mode, bytes (participant.cc says why).
inline constexpr uint32_t kRos2ListenSocketBuffer = 4u << 20;

/// Whether $MNEMO_ROS2 asks for ROS 2 naming ("1" or "true").
bool Ros2FromEnvironment();

/// Moves a participant's unicast traffic (discovery's and user data's) off Fast DDS's SHM
/// transport onto UDP (the UDP transport's whitelisted interfaces, else all), keeping SHM for
/// discovery's multicast and data-sharing for raw frames. Why: Fast DDS 2.9 keeps an SHM port's
/// name across a SIGKILL; the restarted process resets the port and makes a new one, while peers
/// whose watchdog did not see the dead listener (it was not waiting when killed) keep pushing into
/// the old one: the restarted process then received no user data for good, or was matched only
/// seconds later (docs/known-issues.md, "Restarts after SIGKILL"). A UDP port is the kernel's and
/// is freed with the process. Leaves `qos` alone when it has no SHM transport, names its own
/// locators, is a discovery client ($ROS_DISCOVERY_SERVER, or a non-simple discovery protocol), or
/// has DDS-Security on (a dds.sec.auth.plugin property): OneMetatrafficChannel is for those, and
/// their user data keeps SHM unicast.
void UnicastOverUdpOnly(eprosima::fastdds::dds::DomainParticipantQos* qos);

/// Fast DDS's 16-bit id of this host, which its SHM transport writes into SHM locators and
/// checks on receipt (recomputed: Fast DDS 2.9 does not install its Host.hpp).
uint16_t FastDdsHostId();

/// A secured participant (a dds.sec.auth.plugin property) with simple discovery and no locators of
/// its profile's: gets one UDP unicast metatraffic locator and no multicast, so that all its
/// discovery and handshake traffic is read by one thread, and returns true. Why: Fast DDS 2.9.1's
/// SecurityManager fills shared temporaries without a lock when it matches a new participant's
/// builtin endpoints (match_builtin_endpoints, match_builtin_key_exchange_endpoints; fixed in 2.9.2
/// by eProsima/Fast-DDS#3373). Two new participants handled at once by two receive threads (UDP
/// and SHM, multicast and unicast) then leave one of them unmatched for good: measured, a secured
/// monitor never authenticated one service, or never matched its writers, in about 1 run in 10
/// under load, and a secured `mnemo up` never got ready. Participant::Create then gives it
/// initial peers: the configured ones, else loopback at the domain's first kLocalSecuredPeers
/// participant ports. The cost: no multicast discovery with security on (peers across hosts are
/// configured, as Fast DDS 2.9 has no secure discovery server anyway).
bool OneMetatrafficChannel(eprosima::fastdds::dds::DomainParticipantQos* qos);

/// How many participants of one domain on this host a secured participant looks for by default.
inline constexpr uint32_t kLocalSecuredPeers = 32;
/// "127.0.0.1:port,..." at the unicast discovery ports of `domain`'s first kLocalSecuredPeers
/// participants (`ports`: the participant's port parameters; Fast DDS's defaults unless a profile
/// changed them): the initial peers a secured participant uses on one host, and what a peer that
/// is not secured needs to reach a secured stack at all.
std::string LocalDiscoveryPeers(uint32_t domain, const eprosima::fastrtps::rtps::PortParameters& ports = {});

/// "mnemo.host.<hostname>": the raw frames partition of this host.
std::string LocalFramesPartition();

/// Robot partitions (docs/operations/security.md, "Per-robot identities"): a participant bound
/// to a robot writes in "mnemo.robot.<robot>", and its raw frames in
/// RobotFramesPartition(robot, frames_partition): "mnemo.frames.<robot>.host.<hostname>" for the
/// host partition "mnemo.host.<hostname>". Robot ids hold no '.', so the robot parses back.
std::string RobotPartition(const std::string& robot);
std::string RobotFramesPartition(const std::string& robot, const std::string& frames_partition);
/// The robot of a robot partition (either kind), "" for any other partition.
std::string RobotOfPartition(const std::string& partition);

/// The identity a tool's participant takes with security on: $MNEMO_SECURITY_IDENTITY, else
/// `fallback` ("monitor": read everything, publish nothing). Services never read the variable:
/// they inherit their launcher's environment, and one identity for all would defeat the
/// permissions.
std::string ToolSecurityIdentity(const std::string& fallback = "monitor");

/// The Fast DDS properties that switch on DDS-Security's builtin plugins for `identity` of
/// `keystore`; false with `error` naming the missing file.
bool SecurityProperties(const std::string& keystore, const std::string& identity,
                        std::vector<std::pair<std::string, std::string>>* properties, std::string* error);

/// Parses an initial_peers list into UDPv4 locators (port 0: the peer's first participants);
/// false with `error` naming the bad entry.
bool ParseInitialPeers(const std::string& peers, std::vector<std::pair<std::string, uint16_t>>* out, std::string* error);

/// $MNEMO_DDS_PROFILES, else the profiles mnemo ships: paths::DataPath("fastdds/mnemo_profiles.xml")
/// (<prefix>/share/mnemo/fastdds/, or the build tree's link to deploy/fastdds/).
std::string DefaultProfilesFile();

/// Who runs a participant, as mnemo participants announce it in their USER_DATA QoS
/// ("host=<hostname>;pid=<pid>", readable by any DDS tool). Empty fields when absent.
struct ParticipantOrigin {
  std::string host;
  int pid = 0;
  int64_t start_ns = 0;  ///< when the participant was made, unix ns ("start=")
  bool observer = false;  ///< a tool's ("role=observer"; ParticipantOptions::observer)
};
ParticipantOrigin ParseOrigin(const std::vector<uint8_t>& user_data);

class Participant {
 public:
  /// nullptr and `error` filled when the profiles cannot be loaded or the participant not made.
  static std::unique_ptr<Participant> Create(const ParticipantOptions& options, std::string* error);

  /// Deletes every entity it made. Writers and readers must be destroyed before it.
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// The topic of `spec`, created with `type` on first use. Owned by the participant.
  eprosima::fastdds::dds::Topic* GetTopic(const TopicSpec& spec, eprosima::fastdds::dds::TypeSupport type,
                                          std::string* error);

  eprosima::fastdds::dds::DataWriterQos WriterQos(QosClass qos) const;
  eprosima::fastdds::dds::DataReaderQos ReaderQos(QosClass qos) const;
  /// A journal topic's reader that also gets what the writers kept (QosClass::kJournal): the
  /// feedback collector's, and only its.
  eprosima::fastdds::dds::DataReaderQos JournalReplayQos() const;
  /// What ROS 2 mode changes in an endpoint's QoS for `spec`: the type hash in its USER_DATA, and
  /// the deeper history of state topics (their keys are gone). Nothing outside ROS 2 mode.
  void AdaptForRos2(const TopicSpec& spec, eprosima::fastdds::dds::DataWriterQos* qos) const;
  void AdaptForRos2(const TopicSpec& spec, eprosima::fastdds::dds::DataReaderQos* qos) const;

  /// True in ROS 2 naming (ParticipantOptions::ros2 or $MNEMO_ROS2).
  bool ros2() const { return options_.ros2; }
  /// The DDS topic and type `spec` goes by on this participant: its own, or in ROS 2 mode
  /// "rt/<name>" and "mnemo_msgs::msg::dds_::<Type>_" (raw frames and ROS 2 topics as they are).
  std::string DdsTopicName(const TopicSpec& spec) const;
  std::string DdsTypeName(const TopicSpec& spec) const;
  /// From now on `spec_name` (a declared topic) is created as the DDS topic `dds_name` (ROS 2
  /// remapping: a driver's topics under another namespace). Before the endpoint is made.
  void Remap(std::string_view spec_name, std::string dds_name);

  /// Publishes `type_name`'s IDL on mnemo/types once (transient-local, so tools that join later
  /// get it). Writers call it when they are made; failures are logged, never fatal: the type
  /// description is for tools, the data flows without it.
  void AnnounceType(std::string_view type_name);

  eprosima::fastdds::dds::DomainParticipant* raw() { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() { return subscriber_; }
  /// The publisher / subscriber for `spec`: raw frames get the frames partition's.
  eprosima::fastdds::dds::Publisher* PublisherFor(const TopicSpec& spec);
  eprosima::fastdds::dds::Subscriber* SubscriberFor(const TopicSpec& spec);
  const std::string& frames_partition() const { return options_.frames_partition; }
  int domain_id() const { return options_.domain_id; }
  const ParticipantOptions& options() const { return options_; }

  /// The endpoints this participant's process declared (dds/contract.h): from now on a writer or
  /// reader on a topic it does not list is refused. Borrowed: a declaration lives as long as the
  /// process. Tools declare nothing and may use any topic.
  void Declare(const Endpoints& endpoints) { declared_ = &endpoints; }
  const Endpoints* declared() const { return declared_; }

  /// Whether writer `successor` (SampleMeta::writer) is a restart of writer `owner`: both of
  /// participants this one discovered, of the same name (the same service), on the same host,
  /// different processes, `successor`'s made later. A supervised service's restart takes over its
  /// robot at once, not after the dead process's lease; a tool (another name) or a peer on
  /// another host never does. False for a participant made with its own listener (tools), which
  /// keeps no directory.
  bool Supersedes(const std::string& successor, const std::string& owner) const;
  /// Whether the participant of writer `writer` (its first 24 hex digits suffice) is on the
  /// domain: discovered, and neither gone nor dropped at its lease's end. True for a participant
  /// made with its own listener (tools keep no directory), which cannot tell.
  bool Present(const std::string& writer) const;

  /// Where writer `writer`'s participant runs (host, pid, start; from its USER_DATA), if it was
  /// discovered (nullopt for a participant made with its own listener).
  std::optional<ParticipantOrigin> OriginOf(const std::string& writer) const;
  /// The robot writer `writer` (SampleMeta::writer) is bound to: the robot of its partition
  /// RobotPartition(robot) (or a frames partition in it), "" for a writer in no robot's partition
  /// or not discovered (and for a participant made with its own listener). With DDS-Security the
  /// binding is the permissions': a robot identity may write in its robot's partitions only
  /// (tools/make-keystore --robot), and remote writers are checked against them at matching.
  std::string WriterRobot(const std::string& writer) const;
  /// The robot this participant speaks for only ("" for none): the ROBOT of a security identity
  /// "<service>.<ROBOT>" while security is on. Its writers are in the robot's partitions.
  const std::string& bound_robot() const { return bound_robot_; }

  /// How long peers keep this participant after its last announcement (its QoS: the profile's or
  /// ParticipantOptions::lease_duration_s), seconds.
  double LeaseDurationS() const;

 private:
  class Directory;  // participant GUID prefix -> name and origin, from discovery
  explicit Participant(const ParticipantOptions& o);  // in the .cc: Directory is complete there
  /// Create's parts: the participant's QoS from the options (user data, lease, statistics,
  /// security, transports, initial peers), and its publishers and subscribers (the frames
  /// partition's too) once it exists, with the QoS profiles checked.
  bool ConfigureQos(eprosima::fastdds::dds::DomainParticipantQos& qos, std::string* error);
  bool CreatePublishersAndSubscribers(std::string* error);

  ParticipantOptions options_;
  std::string bound_robot_;  // set with security on, from the identity
  const Endpoints* declared_ = nullptr;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::Publisher* frames_publisher_ = nullptr;    // in the frames partition
  eprosima::fastdds::dds::Subscriber* frames_subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*, std::less<>> topics_;
  std::map<std::string, std::string, std::less<>> remaps_;  // spec name -> DDS topic name
  std::mutex types_mutex_;  // not mutex_: announcing makes a writer, which takes mutex_
  std::unique_ptr<TypeAnnouncer, TypeAnnouncerDeleter> announcer_;
  std::unique_ptr<Directory> directory_;  // outlives participant_ (deleted after it)
};

}  // namespace mnemo::dds
