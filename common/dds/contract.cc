#include "dds/contract.h"

namespace mnemo::dds {
namespace {

bool Lists(const std::vector<TopicUse>& uses, std::string_view topic) {
  for (const auto& u : uses) {
    if (u.topic->name == topic) return true;
  }
  return false;
}

std::string Cell(const TopicSpec& topic, const std::vector<const Endpoints*>& processes, bool writes) {
  std::string out;
  for (const Endpoints* p : processes) {
    for (const auto& u : writes ? p->writes : p->reads) {
      if (u.topic->name != topic.name) continue;
      if (!out.empty()) out += ", ";
      out += std::string(p->process);
      if (!u.when.empty()) out += " (" + std::string(u.when) + ")";
    }
  }
  return out;
}

}  // namespace

bool Endpoints::Writes(std::string_view topic) const { return Lists(writes, topic) || EveryServiceWrites(topic); }
bool Endpoints::Reads(std::string_view topic) const { return Lists(reads, topic); }

bool EveryServiceWrites(std::string_view topic) {
  // /diagnostics: in ROS 2 mode, the health again in ROS 2's type (common/service).
  return topic == topics::kHealth.name || topic == topics::kTypes.name || topic == topics::kRosDiagnostics.name;
}

bool MayUse(const Endpoints& declared, const TopicSpec& topic, bool write, std::string* error) {
  if (write ? declared.Writes(topic.name) : declared.Reads(topic.name)) return true;
  *error = std::string(declared.process) + " makes a " + (write ? "writer" : "reader") + " on " + std::string(topic.name) +
           ", which its declared endpoints (services/" + std::string(declared.process) + "/" +
           std::string(declared.process) + "_topics.h) do not list";
  return false;
}

std::string WritersOf(const TopicSpec& topic, const std::vector<const Endpoints*>& processes) {
  std::string cell = Cell(topic, processes, true);
  if (EveryServiceWrites(topic.name)) {
    const std::string every = IsRos2Topic(topic) ? "every service (ros2)" : "every service";
    cell = cell.empty() ? every : every + ", " + cell;
  }
  return cell;
}

std::string ReadersOf(const TopicSpec& topic, const std::vector<const Endpoints*>& processes) {
  return Cell(topic, processes, false);
}

}  // namespace mnemo::dds
