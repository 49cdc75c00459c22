#include "ros2/mnemo_msgs.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <regex>
#include <set>

namespace mnemo::ros2 {
namespace {

constexpr std::string_view kModule = "mnemo::msg::";

bool LocalName(const std::string& scoped, std::string* out) {
  if (scoped.rfind(kModule, 0) != 0 || scoped.find("::", kModule.size()) != std::string::npos) return false;
  *out = scoped.substr(kModule.size());
  return true;
}

std::string Lower(const std::string& s) {
  std::string out = s;
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// rosidl_adapter's rules for names (parser.py: VALID_FIELD_NAME_PATTERN, VALID_MESSAGE_NAME_PATTERN,
// VALID_CONSTANT_NAME_PATTERN).
bool ValidFieldName(const std::string& s) {
  static const std::regex kRe("[a-z][a-z0-9_]*");
  return std::regex_match(s, kRe) && s.find("__") == std::string::npos && s.back() != '_';
}
bool ValidMessageName(const std::string& s) {
  static const std::regex kRe("[A-Z][A-Za-z0-9]*");
  return std::regex_match(s, kRe);
}
bool ValidConstantName(const std::string& s) {
  static const std::regex kRe("[A-Z]([A-Z0-9_]?[A-Z0-9]+)*");
  return std::regex_match(s, kRe);
}

// A primitive's name in a ROS 2 .msg file and in the .idl rosidl generates from it.
struct PrimitiveNames {
  idl::Kind kind;
  const char* msg;
  const char* idl;
};
constexpr PrimitiveNames kPrimitives[] = {
    {idl::Kind::kBool, "bool", "boolean"},
    {idl::Kind::kOctet, "uint8", "uint8"},  // uint8[] is what sensor_msgs uses for bytes
    {idl::Kind::kChar, "char", "uint8"},
    {idl::Kind::kInt8, "int8", "int8"},
    {idl::Kind::kUInt8, "uint8", "uint8"},
    {idl::Kind::kInt16, "int16", "int16"},
    {idl::Kind::kUInt16, "uint16", "uint16"},
    {idl::Kind::kInt32, "int32", "int32"},
    {idl::Kind::kUInt32, "uint32", "uint32"},
    {idl::Kind::kInt64, "int64", "int64"},
    {idl::Kind::kUInt64, "uint64", "uint64"},
    {idl::Kind::kFloat32, "float32", "float"},
    {idl::Kind::kFloat64, "float64", "double"},
    {idl::Kind::kEnum, "uint32", "uint32"},
};

const PrimitiveNames* NamesOf(idl::Kind k) {
  for (const auto& p : kPrimitives)
    if (p.kind == k) return &p;
  return nullptr;
}

const char* MsgPrimitive(idl::Kind k) {
  const auto* p = NamesOf(k);
  return p ? p->msg : nullptr;
}

const char* IdlPrimitive(idl::Kind k) {
  const auto* p = NamesOf(k);
  return p ? p->idl : nullptr;
}

struct Context {
  const idl::Schema& schema;
  std::string owner;               // "mnemo::msg::Health.counters", for errors
  std::set<std::string> enums;     // enums the struct's members use
  std::set<std::string> includes;  // messages its members use
  std::string* error;
};

// The .msg type of `t` ("string<=64", "Counter[]", "uint8[<=921600]").
bool MsgType(const idl::TypeRef& t, Context* c, std::string* out) {
  if (t.kind == idl::Kind::kString) {
    *out = t.bound ? "string<=" + std::to_string(t.bound) : "string";
    return true;
  }
  if (t.kind == idl::Kind::kSequence) {
    std::string element;
    if (!t.element || t.element->kind == idl::Kind::kSequence) {
      *c->error = c->owner + ": a sequence of sequences has no ROS 2 form";
      return false;
    }
    if (!MsgType(*t.element, c, &element)) return false;
    *out = element + (t.bound ? "[<=" + std::to_string(t.bound) + "]" : "[]");
    return true;
  }
  if (t.kind == idl::Kind::kArray) {
    // ROS 2 messages have one-dimensional fixed arrays of anything but arrays and sequences.
    std::string element;
    if (!t.element || t.element->kind == idl::Kind::kSequence || t.element->kind == idl::Kind::kArray) {
      *c->error = c->owner + ": an array of arrays or sequences has no ROS 2 form";
      return false;
    }
    if (!MsgType(*t.element, c, &element)) return false;
    *out = element + "[" + std::to_string(t.bound) + "]";
    return true;
  }
  if (t.kind == idl::Kind::kStruct) {
    if (!LocalName(t.name, out)) {
      *c->error = c->owner + ": " + t.name + " is not in module mnemo::msg";
      return false;
    }
    c->includes.insert(*out);
    return true;
  }
  if (t.kind == idl::Kind::kEnum) c->enums.insert(t.name);
  *out = MsgPrimitive(t.kind);
  return true;
}

// A member's IDL declaration: "string<64> robot_id", "octet color[921600]" (an array's size
// follows the name).
std::string IdlMember(const idl::TypeRef& t, const std::string& name);

std::string IdlType(const idl::TypeRef& t) {
  if (t.kind == idl::Kind::kArray) return IdlType(*t.element);  // the size goes after the name (IdlMember)
  if (t.kind == idl::Kind::kString) return t.bound ? "string<" + std::to_string(t.bound) + ">" : "string";
  if (t.kind == idl::Kind::kSequence) {
    return "sequence<" + IdlType(*t.element) + (t.bound ? ", " + std::to_string(t.bound) : "") + ">";
  }
  if (t.kind == idl::Kind::kStruct) return "mnemo_msgs::msg::dds_::" + t.name.substr(kModule.size()) + "_";
  return IdlPrimitive(t.kind);
}

std::string IdlMember(const idl::TypeRef& t, const std::string& name) {
  return IdlType(t) + " " + name + (t.kind == idl::Kind::kArray ? "[" + std::to_string(t.bound) + "]" : "");
}

std::string PackageXml(const std::string& version) {
  return R"(<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- Generated by `mnemo ros2 msgs` from mnemo's IDL (idl/mnemo/msg): regenerate, do not edit. -->
<package format="3">
  <name>mnemo_msgs</name>
  <version>)" + version + R"(</version>
  <description>mnemo's DDS types as ROS 2 messages: what mnemo publishes on rt/mnemo/... with service.dds.ros2 (mnemo --ros2).</description>
  <maintainer email="mnemo@example.org">mnemo developers</maintainer>
  <license>other</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
)";
}

std::string CMakeLists(const std::map<std::string, std::string>& msgs) {
  std::string files;
  for (const auto& [name, text] : msgs) files += "  \"msg/" + name + ".msg\"\n";
  return "# Generated by `mnemo ros2 msgs` from mnemo's IDL (idl/mnemo/msg): regenerate, do not edit.\n"
         "cmake_minimum_required(VERSION 3.8)\n"
         "project(mnemo_msgs)\n"
         "find_package(ament_cmake REQUIRED)\n"
         "find_package(rosidl_default_generators REQUIRED)\n"
         "rosidl_generate_interfaces(${PROJECT_NAME}\n" +
         files +
         ")\n"
         "ament_export_dependencies(rosidl_default_runtime)\n"
         "ament_package()\n";
}

bool MakeDirs(const std::string& path, std::string* error) {
  size_t pos = 0;
  while (pos != std::string::npos) {
    pos = path.find('/', pos + 1);
    const std::string part = path.substr(0, pos);
    if (part.empty()) continue;
    if (mkdir(part.c_str(), 0755) != 0 && errno != EEXIST) {
      *error = "cannot create '" + part + "': " + std::strerror(errno);
      return false;
    }
  }
  return true;
}

bool WriteText(const std::string& path, const std::string& text, std::string* error) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  if (!f) {
    *error = "cannot write '" + path + "'";
    return false;
  }
  return true;
}

}  // namespace

bool GenerateMnemoMsgs(const idl::Schema& schema, const std::string& version, MnemoMsgsPackage* out,
                       std::string* error) {
  MnemoMsgsPackage pkg;
  for (const auto& [scoped, def] : schema.structs()) {
    std::string name;
    if (!LocalName(scoped, &name)) continue;
    if (!ValidMessageName(name)) {
      *error = scoped + ": '" + name + "' is not a ROS 2 message name (CamelCase, letters and digits)";
      return false;
    }
    Context c{schema, scoped, {}, {}, error};
    std::string fields, idl_fields;
    std::set<std::string> names;
    for (const auto& f : def.fields) {
      c.owner = scoped + "." + f.name;
      const std::string field = Lower(f.name);
      if (!ValidFieldName(field)) {
        *error = c.owner + ": '" + field + "' is not a ROS 2 field name (lower case, digits and single underscores)";
        return false;
      }
      if (!names.insert(field).second) {
        *error = c.owner + ": two members are '" + field + "' in lower case";
        return false;
      }
      std::string type;
      if (!MsgType(f.type, &c, &type)) return false;
      fields += type + " " + field;
      if (field != f.name) fields += "  # " + f.name + " in the IDL";
      if (f.key) fields += std::string(field != f.name ? ";" : "  #") + " a DDS key in mnemo's own naming";
      fields += "\n";
      idl_fields += "  " + IdlMember(f.type, field) + ";\n";
    }
    std::string constants, idl_constants;
    for (const auto& e : c.enums) {
      const idl::EnumDef* en = schema.FindEnum(e);
      if (!en) {
        *error = scoped + ": no enum " + e;
        return false;
      }
      constants += "# " + e + " (an IDL enum: uint32 on the wire)\n";
      for (size_t i = 0; i < en->enumerators.size(); ++i) {
        const std::string& k = en->enumerators[i];
        if (!ValidConstantName(k)) {
          *error = e + ": '" + k + "' is not a ROS 2 constant name (upper case)";
          return false;
        }
        if (names.count(Lower(k))) {
          *error = scoped + ": enumerator " + k + " collides with a member";
          return false;
        }
        constants += "uint32 " + k + "=" + std::to_string(i) + "\n";
        idl_constants += "  const uint32 " + k + " = " + std::to_string(i) + ";\n";
      }
      constants += "\n";
    }
    pkg.msgs[name] = "# " + scoped +
                     ", generated from mnemo's IDL (idl/mnemo/msg) by `mnemo ros2 msgs`: edit the IDL, not this file.\n\n" +
                     constants + fields;
    std::string guard = "MNEMO_MSGS__MSG__" + name + "__IDL";
    for (char& ch : guard) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    std::string idl = "// " + scoped + " as ROS 2 puts it on the wire (type mnemo_msgs::msg::dds_::" + name +
                      "_, XCDR1, final, no key), generated by `mnemo ros2 msgs --dds-idl`.\n#ifndef " + guard +
                      "\n#define " + guard + "\n";
    for (const auto& inc : c.includes) idl += "#include \"mnemo_msgs/msg/" + inc + ".idl\"\n";
    idl += "module mnemo_msgs { module msg { module dds_ {\n";
    if (!idl_constants.empty()) idl += "module " + name + "_Constants {\n" + idl_constants + "};\n";
    idl += "@final\nstruct " + name + "_ {\n" + idl_fields + "};\n}; }; };\n#endif\n";
    pkg.dds_idl[name] = idl;
  }
  if (pkg.msgs.empty()) {
    *error = "no struct in module mnemo::msg";
    return false;
  }
  pkg.package_xml = PackageXml(version);
  pkg.cmake_lists = CMakeLists(pkg.msgs);
  *out = std::move(pkg);
  return true;
}

bool WriteMnemoMsgs(const MnemoMsgsPackage& package, const std::string& dir, bool dds_idl, std::string* error) {
  const std::string root = dir + "/mnemo_msgs";
  if (!MakeDirs(root + "/msg", error)) return false;
  if (dds_idl) {
    for (const auto& [name, text] : package.dds_idl) {
      if (!WriteText(root + "/msg/" + name + ".idl", text, error)) return false;
    }
    return true;
  }
  if (!WriteText(root + "/package.xml", package.package_xml, error) ||
      !WriteText(root + "/CMakeLists.txt", package.cmake_lists, error)) {
    return false;
  }
  for (const auto& [name, text] : package.msgs) {
    if (!WriteText(root + "/msg/" + name + ".msg", text, error)) return false;
  }
  return true;
}

}  // namespace mnemo::ros2
