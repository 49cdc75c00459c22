// `mnemo ros2 msgs --out DIR`: the mnemo_msgs package a ROS 2 workspace builds (colcon build) so
// that ROS 2 tools decode mnemo's topics; `--dds-idl`: the same types as IDL for another DDS.
// `mnemo ros2 hash TYPE...`: REP 2011 type hashes. `mnemo ros2 topics`: what a ROS 2 graph sees of
// mnemo in ROS 2 mode (docs/operations/ros2.md holds its output).
#include "ros2.h"

#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "dds/topics.h"
#include "dds_tools.h"
#include "ros2/names.h"

namespace mnemo::tools {
namespace {

std::string RosQos(const dds::TopicSpec& t) {
  if (t.qos == dds::QosClass::kState) {
    return "reliable, transient local, keep last " + std::to_string(dds::kRos2StateDepth);
  }
  return std::string(QosSummary(t.qos));
}

void PrintTopicMap(bool json) {
  const auto processes = AllEndpoints();
  nlohmann::json rows = nlohmann::json::array();
  std::vector<dds::TopicSpec> topics(dds::topics::kAll.begin(), dds::topics::kAll.end());
  topics.insert(topics.end(), dds::topics::kRos2.begin(), dds::topics::kRos2.end());
  for (const auto& t : topics) {
    const bool keeps = dds::KeepsMnemoName(t);
    // The DDS name a ROS 2 mode participant uses (dds::Participant::DdsTopicName).
    const std::string dds_name = keeps || dds::IsRos2Topic(t) ? std::string(t.name) : ros2::DdsTopicName(t.name);
    const std::string name = keeps ? dds_name : ros2::RosTopicName(dds_name);
    const std::string type = keeps ? std::string(t.type) : ros2::InterfaceName(t.type);
    const std::string readers = dds::ReadersOf(t, processes), writers = dds::WritersOf(t, processes);
    rows.push_back({{"ros2_topic", name}, {"dds_topic", dds_name},
                    {"type", type}, {"type_hash", ros2::TypeHashOf(t.type)}, {"qos", RosQos(t)},
                    {"published_by", writers.empty() ? "ROS 2 nodes" : writers}, {"read_by", readers.empty() ? "ROS 2 nodes" : readers},
                    {"ros2_topic_of_its_own", !keeps}});
  }
  if (json) {
    std::cout << rows.dump(2) << std::endl;
    return;
  }
  std::cout << "| ROS 2 topic | type | QoS | published by | read by |\n|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    const bool own = r["ros2_topic_of_its_own"].get<bool>();
    std::cout << "| `" << r["ros2_topic"].get<std::string>() << "`" << (own ? "" : " (DDS only, not ROS 2)") << " | `"
              << r["type"].get<std::string>() << "` | " << r["qos"].get<std::string>() << " | "
              << r["published_by"].get<std::string>() << " | " << r["read_by"].get<std::string>() << " |\n";
  }
}

}  // namespace

void AddRos2Commands(CLI::App& app, int* exit_code) {
  auto* ros2 = app.add_subcommand("ros2", "ROS 2: mnemo_msgs for a ROS 2 workspace, type hashes, the ROS 2 topic map");
  ros2->require_subcommand(1);

  struct MsgsOptions {
    std::string out;
    bool dds_idl = false;
  };
  auto m = std::make_shared<MsgsOptions>();
  auto* msgs = ros2->add_subcommand("msgs", "write the mnemo_msgs ROS 2 package (package.xml, CMakeLists.txt, msg/*.msg) "
                                            "generated from mnemo's IDL");
  msgs->add_option("--out", m->out, "the folder to write mnemo_msgs/ into, e.g. a ROS 2 workspace's src/")->required();
  msgs->add_flag("--dds-idl", m->dds_idl,
                 "instead: mnemo_msgs/msg/*.idl, the types as ROS 2 puts them on the wire (mnemo_msgs::msg::dds_::X_), "
                 "for another DDS");
  msgs->callback([m, exit_code] {
    std::string error;
    if (!ros2::WriteMnemoMsgs(ros2::BuiltinMnemoMsgs(), m->out, m->dds_idl, &error)) {
      std::cerr << "mnemo ros2 msgs: " << error << "\n";
      *exit_code = 1;
      return;
    }
    std::cerr << "mnemo ros2 msgs: " << ros2::BuiltinMnemoMsgs().msgs.size() << " messages in " << m->out
              << "/mnemo_msgs\n";
    *exit_code = 0;
  });

  auto types = std::make_shared<std::vector<std::string>>();
  auto* hash = ros2->add_subcommand("hash", "the REP 2011 type hash (RIHS01) of ROS 2 types mnemo knows");
  hash->add_option("type", *types, "pkg/msg/Name (mnemo_msgs/msg/Health, sensor_msgs/msg/Image) or a DDS type name")
      ->required();
  hash->callback([types, exit_code] {
    *exit_code = 0;
    for (const auto& t : *types) {
      std::string name = t.find("::") != std::string::npos ? ros2::InterfaceName(t) : t;
      std::string h, error;
      if (name.empty() || !ros2::BuiltinStore().TypeHash(name, &h, &error)) {
        std::cerr << "mnemo ros2 hash: unknown type '" << t << "'\n";
        *exit_code = 2;
        continue;
      }
      std::cout << name << "\t" << h << "\n";
    }
  });

  auto json = std::make_shared<bool>(false);
  auto* topics = ros2->add_subcommand("topics", "the ROS 2 topic map: every mnemo topic's ROS 2 name, type, QoS and "
                                                "who publishes and reads it in ROS 2 mode");
  topics->add_flag("--json", *json, "JSON, with DDS names and type hashes");
  topics->callback([json, exit_code] {
    PrintTopicMap(*json);
    *exit_code = 0;
  });
}

}  // namespace mnemo::tools
