#include "dds/participant.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <set>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>


#ifndef MNEMO_SOURCE_PROFILES
#define MNEMO_SOURCE_PROFILES ""
#endif
#ifndef MNEMO_INSTALL_PROFILES
#define MNEMO_INSTALL_PROFILES ""
#endif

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
    start = end + 1;
  }
  return o;
}

std::string LocalFramesPartition() {
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  return "mnemo.host." + std::string(host);
}

std::string DefaultProfilesFile() {
  if (const char* env = std::getenv("MNEMO_DDS_PROFILES"); env && *env) return env;
  if (FileExists(MNEMO_INSTALL_PROFILES)) return MNEMO_INSTALL_PROFILES;
  return MNEMO_SOURCE_PROFILES;
}

eprosima::fastdds::dds::Publisher* Participant::PublisherFor(const TopicSpec& spec) {
  return spec.qos == QosClass::kFrames ? frames_publisher_ : publisher_;
}

eprosima::fastdds::dds::Subscriber* Participant::SubscriberFor(const TopicSpec& spec) {
  return spec.qos == QosClass::kFrames ? frames_subscriber_ : subscriber_;
}

std::unique_ptr<Participant> Participant::Create(const ParticipantOptions& options, std::string* error) {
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
  qos.name(options.name);
  {
    char host[256] = {0};
    gethostname(host, sizeof(host) - 1);
    const std::string origin = "host=" + std::string(host) + ";pid=" + std::to_string(getpid());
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
  p->participant_ = factory->create_participant(options.domain_id, qos, options.listener,
                                                options.listener ? eprosima::fastdds::dds::StatusMask::none()
                                                                 : eprosima::fastdds::dds::StatusMask::all());
  if (!p->participant_) {
    *error = "Fast DDS could not create a participant on domain " + std::to_string(options.domain_id);
    return nullptr;
  }
  p->publisher_ = p->participant_->create_publisher(eprosima::fastdds::dds::PUBLISHER_QOS_DEFAULT);
  p->subscriber_ = p->participant_->create_subscriber(eprosima::fastdds::dds::SUBSCRIBER_QOS_DEFAULT);
  // Raw frames in a partition of their host's: measured on two network namespaces joined by a
  // veth pair, an off-board reader in the default partition matches no raw-frame writer and pulls
  // nothing across the link, while the robot's own memory (same host, same partition) still gets
  // them by data-sharing. A partition is a filter, not a wall: with DDS-Security's permissions it
  // becomes one (governance can restrict partitions per subject).
  if (p->options_.frames_partition.empty()) p->options_.frames_partition = LocalFramesPartition();
  {
    eprosima::fastdds::dds::PublisherQos pq = eprosima::fastdds::dds::PUBLISHER_QOS_DEFAULT;
    pq.partition().push_back(p->options_.frames_partition.c_str());
    eprosima::fastdds::dds::SubscriberQos sq = eprosima::fastdds::dds::SUBSCRIBER_QOS_DEFAULT;
    sq.partition().push_back(p->options_.frames_partition.c_str());
    p->frames_publisher_ = p->participant_->create_publisher(pq);
    p->frames_subscriber_ = p->participant_->create_subscriber(sq);
  }
  if (!p->publisher_ || !p->subscriber_ || !p->frames_publisher_ || !p->frames_subscriber_) {
    *error = "Fast DDS could not create a publisher/subscriber";
    return nullptr;
  }
  if (options.use_qos_profiles) {
    // Checked once here so that a missing profile is a start-up error, not a silent default.
    for (QosClass c : {QosClass::kFrames, QosClass::kCompressed, QosClass::kState, QosClass::kEvent}) {
      DataWriterQos wq;
      DataReaderQos rq;
      if (p->publisher_->get_datawriter_qos_from_profile(std::string(WriterProfile(c)), wq) != ReturnCode_t::RETCODE_OK ||
          p->subscriber_->get_datareader_qos_from_profile(std::string(ReaderProfile(c)), rq) != ReturnCode_t::RETCODE_OK) {
        *error = "profiles file '" + p->options_.profiles_file + "' lacks " + std::string(WriterProfile(c)) + " or " +
                 std::string(ReaderProfile(c));
        return nullptr;
      }
    }
  }
  return p;
}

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
  if (auto it = topics_.find(spec.name); it != topics_.end()) return it->second;
  // Never put XTypes TypeObject/TypeInformation on the wire (Fast-DDS#2926's workaround): Fast
  // DDS 2.9's makes Cyclone DDS 0.10 drop every endpoint and crashes Fast DDS participants that
  // lack the types (Fast-DDS#3296). Tools get the IDL from mnemo/types instead.
  type->auto_fill_type_information(false);
  type->auto_fill_type_object(false);
  if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
    *error = "could not register type " + std::string(spec.type);
    return nullptr;
  }
  if (type.get_type_name() != spec.type) {
    *error = "topic " + std::string(spec.name) + " expects type " + std::string(spec.type) + ", got " +
             type.get_type_name();
    return nullptr;
  }
  auto* topic = participant_->create_topic(std::string(spec.name), type.get_type_name(),
                                           eprosima::fastdds::dds::TOPIC_QOS_DEFAULT);
  if (!topic) {
    *error = "could not create topic " + std::string(spec.name);
    return nullptr;
  }
  topics_.emplace(std::string(spec.name), topic);
  return topic;
}

DataWriterQos Participant::WriterQos(QosClass qos) const {
  DataWriterQos q = publisher_->get_default_datawriter_qos();
  if (options_.use_qos_profiles) publisher_->get_datawriter_qos_from_profile(std::string(WriterProfile(qos)), q);
  return q;
}

DataReaderQos Participant::ReaderQos(QosClass qos) const {
  DataReaderQos q = subscriber_->get_default_datareader_qos();
  if (options_.use_qos_profiles) subscriber_->get_datareader_qos_from_profile(std::string(ReaderProfile(qos)), q);
  return q;
}

}  // namespace mnemo::dds
