#pragma once
// How mnemo's topics and types look on a ROS 2 graph (service.dds.ros2, `mnemo --ros2`): what
// rmw_fastrtps and rmw_cyclonedds put on the wire for a ROS topic /x of type pkg/msg/T is the DDS
// topic "rt/x" with the type "pkg::msg::dds_::T_" (rmw_cyclonedds make_fqtopic and
// MessageTypeSupport_impl.hpp; rmw_fastrtps _create_type_name), and each endpoint's USER_DATA
// "typehash=RIHS01_...;" (rmw_dds_common encode_type_hash_for_user_data_qos, ROS 2 Iron and later).
// Plain C++, no DDS.
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "idl/schema.h"
#include "ros2/interfaces.h"
#include "ros2/mnemo_msgs.h"

namespace mnemo::ros2 {

/// "mnemo/health" -> "rt/mnemo/health".
std::string DdsTopicName(std::string_view mnemo_topic);
/// "mnemo::msg::Health" -> "mnemo_msgs::msg::dds_::Health_".
std::string DdsTypeName(std::string_view mnemo_type);
/// The ROS 2 interface of a type in any of its names: "mnemo::msg::Health" and
/// "mnemo_msgs::msg::dds_::Health_" -> "mnemo_msgs/msg/Health", "sensor_msgs::msg::dds_::Image_" ->
/// "sensor_msgs/msg/Image". Empty for anything else.
std::string InterfaceName(std::string_view type);
/// The ROS name of a DDS topic: "rt/tf" -> "/tf"; a topic outside ROS's "rt/" prefix
/// ("mnemo/camera/frames") -> "/mnemo/camera/frames" (what a bag of it calls it).
std::string RosTopicName(std::string_view dds_topic);

/// ROS 2's standard messages mnemo uses (idl/ros2/msg, compiled in; "pkg/msg/Name" -> text).
const std::vector<std::pair<std::string_view, std::string_view>>& StandardMsgFiles();
/// mnemo_msgs generated once from mnemo's compiled-in IDL (common/idl/builtin.h).
const MnemoMsgsPackage& BuiltinMnemoMsgs();
/// Those standard messages and mnemo_msgs, in one store.
const MsgStore& BuiltinStore();

/// RIHS01 of `type` (any name InterfaceName takes) from BuiltinStore(); empty when unknown.
std::string TypeHashOf(std::string_view type);
/// What mnemo's CDR decoder (idl/cdr_json.h) reads a ROS 2 standard type's samples with
/// (`mnemo echo /tf`): the message of `dds_type` ("tf2_msgs::msg::dds_::TFMessage_") and every one
/// it references, each struct named as rmw registers it. nullptr when unknown or not decodable
/// (a wstring).
const idl::Schema* Ros2Schema(std::string_view dds_type);

/// "typehash=<hash>;", the USER_DATA of a ROS 2 endpoint.
std::string TypeHashUserData(std::string_view hash);

}  // namespace mnemo::ros2
