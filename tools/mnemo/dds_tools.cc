// What the DDS verbs of the mnemo CLI share (topics, echo, hz, record, play, shm-clean, health):
// where a tool joins the domain, and how it names topics and QoS to a user.
#include "dds_tools.h"

#include <chrono>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "camera_source_topics.h"
#include "cli_topics.h"
#include "dds/contract.h"
#include "dds/topics.h"
#include "detector_topics.h"
#include "feedback_topics.h"
#include "memory_topics.h"
#include "planner_topics.h"
#include "trainer_topics.h"

namespace mnemo::tools {

using eprosima::fastdds::dds::DomainParticipantListener;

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
  po.observer = true;  // its readers count in no wait of the stack's (the trainer's wait_for_readers)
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

std::string HumanBytes(double b) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1);
  if (b >= 1e6) s << b / 1e6 << " MB";
  else if (b >= 1e3) s << b / 1e3 << " kB";
  else s << b << " B";
  return s.str();
}

}  // namespace mnemo::tools
