#pragma once
// mnemo's DDS types as a ROS 2 interface package, `mnemo_msgs`, generated from the IDL (common/idl
// parses idl/mnemo/msg), so that a ROS 2 workspace builds it and `ros2 topic echo` decodes mnemo's
// topics. Each struct mnemo::msg::X becomes mnemo_msgs/msg/X with the same members in the same
// order, which is the same XCDR1 layout (member names never reach the wire):
//   boolean -> bool, octet -> uint8, float -> float32, double -> float64, string<N> -> string<=N,
//   sequence<T> -> T[], sequence<T, N> -> T[<=N], a struct -> its message, an enum -> uint32 (CDR
//   writes an enum as 4 bytes) with its enumerators as uint32 constants of the message;
//   member names in lower case (ROS 2 allows no capitals: world_T_camera -> world_t_camera);
//   @key is dropped (ROS 2 topics have no keys; docs/operations/ros2.md says how mnemo copes).
// Plain C++, no DDS.
#include <map>
#include <string>

#include "idl/schema.h"

namespace mnemo::ros2 {

struct MnemoMsgsPackage {
  std::map<std::string, std::string> msgs;     ///< "Health" -> the text of msg/Health.msg
  std::map<std::string, std::string> dds_idl;  ///< "Health" -> msg/Health.idl as rmw sees it
  std::string package_xml;
  std::string cmake_lists;
};

/// Generates the package from every struct of `schema` in module mnemo::msg; `version` goes into
/// package.xml ("0.1.0"). False with `error` naming the struct and member ROS 2 cannot take (a
/// name rosidl refuses, an enum of another module).
bool GenerateMnemoMsgs(const idl::Schema& schema, const std::string& version, MnemoMsgsPackage* out,
                       std::string* error);

/// Writes the ROS 2 package `dir`/mnemo_msgs/ (package.xml, CMakeLists.txt, msg/*.msg); with
/// `dds_idl` instead only `dir`/mnemo_msgs/msg/*.idl, the `mnemo_msgs::msg::dds_::X_` types another
/// DDS compiles to read mnemo's topics in ROS 2 mode (`#include "mnemo_msgs/msg/X.idl"`, so `-I dir`).
/// False with `error` naming the file that could not be written.
bool WriteMnemoMsgs(const MnemoMsgsPackage& package, const std::string& dir, bool dds_idl, std::string* error);

}  // namespace mnemo::ros2
