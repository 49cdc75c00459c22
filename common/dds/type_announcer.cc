// Participant::AnnounceType: the mnemo/types writer. Kept apart from participant.cc because it
// needs the typed endpoints, which themselves need the participant.
#include <set>

#include <spdlog/spdlog.h>

#include "dds/endpoint.h"
#include "idl/builtin.h"
#include "core/version.h"
#include "mnemo/msg/typesPubSubTypes.h"
#include "ros2/names.h"

namespace mnemo::dds {

class TypeAnnouncer {
 public:
  std::unique_ptr<Writer<msg::TypeDescriptionPubSubType>> writer;
  std::set<std::string, std::less<>> announced;
};

void TypeAnnouncerDeleter::operator()(TypeAnnouncer* a) const { delete a; }

void Participant::AnnounceType(std::string_view type_name) {
  if (!options_.announce_types) return;
  std::lock_guard<std::mutex> lock(types_mutex_);
  if (!announcer_) {
    announcer_.reset(new TypeAnnouncer());
    std::string error;
    announcer_->writer = Writer<msg::TypeDescriptionPubSubType>::Create(*this, topics::kTypes, &error);
    if (!announcer_->writer) {
      spdlog::warn("no {} writer, tools will not learn the types: {}", topics::kTypes.name, error);
      return;
    }
  }
  if (!announcer_->writer) return;
  const std::string types_type = DdsTypeName(topics::kTypes);
  for (std::string_view name : {type_name, std::string_view(types_type)}) {
    if (announcer_->announced.count(name)) continue;
    announcer_->announced.emplace(name);
    msg::TypeDescription d;
    d.type_name(std::string(name));
    d.version(Version());
    if (name.find("::msg::dds_::") != std::string_view::npos) {
      // A ROS 2 type (ROS 2 mode): its definition as rosbag2 and Foxglove read it.
      std::string text, why;
      ros2::BuiltinStore().SchemaText(ros2::InterfaceName(name), &text, &why);
      d.encoding("ros2msg");
      d.text(text);
    } else {
      d.encoding("omgidl");
      d.text(idl::BuiltinSchemaText(name));
    }
    if (d.text().empty()) {
      spdlog::warn("{}: no IDL text for type {}", topics::kTypes.name, name);
      continue;
    }
    if (!announcer_->writer->Write(d)) spdlog::warn("{}: could not write type {}", topics::kTypes.name, name);
  }
}

}  // namespace mnemo::dds
