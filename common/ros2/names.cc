#include "ros2/names.h"

#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <set>

#include "core/version.h"
#include "idl/builtin.h"

namespace mnemo::ros2 {
namespace {

constexpr std::string_view kMnemoModule = "mnemo::msg::";
constexpr std::string_view kDds = "::msg::dds_::";

}  // namespace

std::string DdsTopicName(std::string_view mnemo_topic) { return "rt/" + std::string(mnemo_topic); }

std::string DdsTypeName(std::string_view mnemo_type) {
  if (mnemo_type.rfind(kMnemoModule, 0) != 0) return std::string(mnemo_type);
  return "mnemo_msgs::msg::dds_::" + std::string(mnemo_type.substr(kMnemoModule.size())) + "_";
}

std::string InterfaceName(std::string_view type) {
  if (type.rfind(kMnemoModule, 0) == 0) return "mnemo_msgs/msg/" + std::string(type.substr(kMnemoModule.size()));
  const size_t dds = type.find(kDds);
  if (dds == std::string_view::npos || dds == 0 || type.size() < dds + kDds.size() + 2 || type.back() != '_') return "";
  const std::string_view pkg = type.substr(0, dds);
  const std::string_view name = type.substr(dds + kDds.size(), type.size() - dds - kDds.size() - 1);
  if (pkg.find("::") != std::string_view::npos || name.find("::") != std::string_view::npos) return "";
  return std::string(pkg) + "/msg/" + std::string(name);
}

std::string RosTopicName(std::string_view dds_topic) {
  if (dds_topic.rfind("rt/", 0) == 0) return std::string(dds_topic.substr(2));
  return "/" + std::string(dds_topic);
}

const MnemoMsgsPackage& BuiltinMnemoMsgs() {
  static const MnemoMsgsPackage package = [] {
    MnemoMsgsPackage p;
    std::string error;
    if (!GenerateMnemoMsgs(idl::BuiltinSchema(), Version(), &p, &error)) {
      // mnemo's own IDL is compiled in and tested (tests/ros2): this is a build that is broken.
      std::fprintf(stderr, "mnemo: mnemo_msgs cannot be generated from the built-in IDL: %s\n", error.c_str());
      std::abort();
    }
    return p;
  }();
  return package;
}

const MsgStore& BuiltinStore() {
  static const MsgStore store = [] {
    MsgStore s;
    std::string error;
    bool ok = true;
    for (const auto& [name, text] : StandardMsgFiles()) ok = ok && s.Add(std::string(name), std::string(text), &error);
    for (const auto& [name, text] : BuiltinMnemoMsgs().msgs) ok = ok && s.Add("mnemo_msgs/msg/" + name, text, &error);
    if (!ok) {
      std::fprintf(stderr, "mnemo: a compiled-in ROS 2 message does not parse: %s\n", error.c_str());
      std::abort();
    }
    return s;
  }();
  return store;
}

std::string TypeHashOf(std::string_view type) {
  static std::mutex mutex;
  static std::map<std::string, std::string, std::less<>> cache;
  const std::string name = InterfaceName(type);
  if (name.empty()) return "";
  std::lock_guard<std::mutex> lock(mutex);
  if (auto it = cache.find(name); it != cache.end()) return it->second;
  std::string hash, error;
  if (!BuiltinStore().TypeHash(name, &hash, &error)) hash.clear();
  cache.emplace(name, hash);
  return hash;
}

std::string TypeHashUserData(std::string_view hash) { return "typehash=" + std::string(hash) + ";"; }

namespace {

// "pkg/msg/Name" -> "pkg::msg::dds_::Name_".
std::string DdsNameOf(const std::string& interface) {
  const size_t a = interface.find('/'), b = interface.rfind('/');
  return interface.substr(0, a) + "::msg::dds_::" + interface.substr(b + 1) + "_";
}

// The decoder's type of a field, from its FieldType id (interfaces.h).
bool FieldTypeOf(const MsgField& f, idl::TypeRef* out) {
  const int base = f.type_id % kFieldArrayOffset, container = f.type_id - base;
  idl::TypeRef e;
  switch (base) {
    case kFieldNested: e.kind = idl::Kind::kStruct; e.name = DdsNameOf(f.nested_type); break;
    case 2: e.kind = idl::Kind::kInt8; break;
    case 3: e.kind = idl::Kind::kUInt8; break;
    case 4: e.kind = idl::Kind::kInt16; break;
    case 5: e.kind = idl::Kind::kUInt16; break;
    case 6: e.kind = idl::Kind::kInt32; break;
    case 7: e.kind = idl::Kind::kUInt32; break;
    case 8: e.kind = idl::Kind::kInt64; break;
    case 9: e.kind = idl::Kind::kUInt64; break;
    case 10: e.kind = idl::Kind::kFloat32; break;
    case 11: e.kind = idl::Kind::kFloat64; break;
    case 15: e.kind = idl::Kind::kBool; break;
    case 16: e.kind = idl::Kind::kOctet; break;
    case 17: e.kind = idl::Kind::kString; break;
    case kFieldBoundedString: e.kind = idl::Kind::kString; e.bound = static_cast<uint32_t>(f.string_capacity); break;
    default: return false;  // wstrings: not in the messages mnemo speaks
  }
  if (container == 0) {
    *out = e;
    return true;
  }
  out->kind = container == kFieldArrayOffset ? idl::Kind::kArray : idl::Kind::kSequence;
  out->bound = static_cast<uint32_t>(f.capacity);
  out->element = std::make_shared<const idl::TypeRef>(e);
  return true;
}

}  // namespace

const idl::Schema* Ros2Schema(std::string_view dds_type) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<idl::Schema>, std::less<>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  if (auto it = cache.find(dds_type); it != cache.end()) return it->second.get();
  auto& slot = cache[std::string(dds_type)];
  const std::string root = InterfaceName(dds_type);
  if (root.empty() || dds_type.rfind("mnemo::", 0) == 0 || !BuiltinStore().Find(root)) return nullptr;
  auto schema = std::make_unique<idl::Schema>();
  std::vector<std::string> todo = {root};
  std::set<std::string> done;
  while (!todo.empty()) {
    const std::string name = todo.back();
    todo.pop_back();
    if (!done.insert(name).second) continue;
    const MsgDefinition* d = BuiltinStore().Find(name);
    if (!d) return nullptr;
    idl::StructDef s;
    s.name = DdsNameOf(name);
    for (const auto& f : d->fields) {
      idl::Field field;
      field.name = f.name;
      if (!FieldTypeOf(f, &field.type)) return nullptr;
      s.fields.push_back(std::move(field));
      if (!f.nested_type.empty()) todo.push_back(f.nested_type);
    }
    schema->AddStruct(std::move(s));
  }
  slot = std::move(schema);
  return slot.get();
}

}  // namespace mnemo::ros2
