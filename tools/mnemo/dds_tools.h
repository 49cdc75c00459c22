#pragma once
// What the DDS verbs of the mnemo CLI share (topics, echo, hz, record, play, shm-clean, health).
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

#include "dds/contract.h"
#include "dds/participant.h"

namespace mnemo::tools {

/// Where a tool joins: domain and Fast DDS participant profile.
struct DdsOptions {
  int domain = 0;
  std::string profile = "mnemo.participant.local";
  std::string frames_partition;  ///< raw frames' partition; empty: this host's
};
void AddDdsOptions(CLI::App& cmd, DdsOptions* o);
/// `--ros2` on `cmd`: sets MNEMO_ROS2=1, so that every participant of this process and of the
/// services it starts uses ROS 2 naming (dds::ParticipantOptions::ros2). On the command itself
/// and before any subcommand alike.
void AddRos2Flag(CLI::App& cmd);
/// A participant for a tool (`listener`: optional, borrowed). nullptr and `error` on failure.
std::unique_ptr<dds::Participant> OpenToolParticipant(const DdsOptions& o, const std::string& name,
                                                      eprosima::fastdds::dds::DomainParticipantListener* listener,
                                                      std::string* error);
/// The mnemo topic named `name`; nullptr after telling the user (stderr) which topics exist.
const dds::TopicSpec* FindTopicOrExplain(const std::string& command, const std::string& name);
/// CLOCK_REALTIME, ns since the Unix epoch (DDS source timestamps use the same clock).
int64_t NowNs();
/// "reliable, transient local, keep last 1 per key": a QoS class in words.
std::string_view QosSummary(dds::QosClass c);
/// Every process's declared endpoints (dds/contract.h), in the order the topic tables name them.
std::vector<const dds::Endpoints*> AllEndpoints();
/// "10.8 MB": a byte count for people.
std::string HumanBytes(double bytes);

}  // namespace mnemo::tools
