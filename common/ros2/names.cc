#include "ros2/names.h"

#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>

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

}  // namespace mnemo::ros2
