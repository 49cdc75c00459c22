#pragma once
// ROS 2 message definitions (.msg) and what ROS 2 derives from them, in plain C++ (no DDS, no
// ROS): the REP 2011 type hash (RIHS01) every endpoint announces, and the `ros2msg` schema text
// rosbag2 writes into MCAP files. Both follow the ROS 2 tools exactly, so that a ROS 2 node
// computes the same hash from the same file and Foxglove reads mnemo's bags like rosbag2's:
//  - fields and types as rosidl_adapter reads a .msg (a `char` is a uint8, a `byte` an octet;
//    text after '#' is a comment; `TYPE NAME=VALUE` is a constant, not a field);
//  - the hash as rosidl_generator_type_description computes it (ros2/rosidl jazzy 1d92ce39,
//    `calculate_type_hash`): the type and every type it references, sorted by name, as JSON with
//    ", " and ": " separators and no default values, SHA-256, "RIHS01_" + lowercase hex;
//  - the schema as rosbag2_cpp's LocalMessageDefinitionSource::get_full_text (ros2/rosbag2 jazzy
//    64717ee8): the root .msg verbatim, then each dependency once, depth first in sorted order,
//    after a line of 80 '=' and "MSG: pkg/Name".
// tests/ros2/interfaces_test.cc checks the hashes against the values ROS 2 builds publish.
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace mnemo::ros2 {

/// type_description_interfaces/msg/FieldType ids (the hash's "type_id").
enum FieldTypeId : int {
  kFieldNested = 1,
  kFieldBoundedString = 21,
  kFieldArrayOffset = 48,           ///< T[N]
  kFieldBoundedSequenceOffset = 96, ///< T[<=N]
  kFieldSequenceOffset = 144,       ///< T[]
};

struct MsgField {
  std::string name;
  std::string type;             ///< as written: "float64[9]", "std_msgs/Header", "string<=64"
  int type_id = 0;              ///< FieldType id, array/sequence offset included
  uint64_t capacity = 0;        ///< array size or sequence bound
  uint64_t string_capacity = 0; ///< string bound
  std::string nested_type;      ///< "pkg/msg/Name" for a message field, else empty
};

struct MsgDefinition {
  std::string type_name;  ///< "sensor_msgs/msg/Image"
  std::string text;       ///< the .msg file as written
  std::vector<MsgField> fields;
  /// Message types the fields name, as rosbag2 lists them ("std_msgs/Header", no "/msg/"), sorted.
  std::vector<std::string> schema_dependencies;
};

/// Parses one .msg file of `type_name` ("pkg/msg/Name"). False with the line and what is wrong in
/// `error` (a line with a type but no name, a bad array bound).
bool ParseMsg(const std::string& type_name, const std::string& text, MsgDefinition* out, std::string* error);

/// A set of message definitions that reference each other.
class MsgStore {
 public:
  /// Adds (or replaces) `type_name` ("pkg/msg/Name"); false with `error` when it does not parse.
  bool Add(const std::string& type_name, const std::string& text, std::string* error);
  const MsgDefinition* Find(std::string_view type_name) const;
  const std::map<std::string, MsgDefinition, std::less<>>& types() const { return types_; }

  /// The text the type hash is the SHA-256 of. False with `error` naming a referenced type that is
  /// not in the store.
  bool HashedJson(std::string_view type_name, std::string* json, std::string* error) const;
  /// "RIHS01_<64 lowercase hex>", as ROS 2 Iron and later compute it.
  bool TypeHash(std::string_view type_name, std::string* hash, std::string* error) const;
  /// The `ros2msg` schema of an MCAP channel, as rosbag2 writes it.
  bool SchemaText(std::string_view type_name, std::string* text, std::string* error) const;

 private:
  std::map<std::string, MsgDefinition, std::less<>> types_;
};

/// Lowercase hex SHA-256 of `data`.
std::string Sha256Hex(std::string_view data);

}  // namespace mnemo::ros2
