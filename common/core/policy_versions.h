#pragma once
// Which policy versions (mnemo/trainer/policy) a follower adopts, per trainer writer. A trainer's
// versions only go up: an older one from the same writer is a replay and refused, the same one
// again (transient local, a reconnect) is ignored. A restarted trainer is a new writer and starts
// its own count. Bounded against a flood of writers, never evicting the one just adopted.
#include <cstdint>
#include <map>
#include <string>

namespace mnemo {

class PolicyVersions {
 public:
  /// Whether `version` from `writer` is new: false with `why` empty when it was seen already
  /// (ignore it), with `why` saying so when it is older than the writer's newest (refuse it).
  bool IsNew(const std::string& writer, uint32_t version, std::string* why) const {
    why->clear();
    const auto it = by_writer_.find(writer);
    if (it == by_writer_.end() || version > it->second) return true;
    if (version < it->second) *why = "older than v" + std::to_string(it->second) + " from the same trainer (a replay)";
    return false;
  }
  /// `version` from `writer` was adopted.
  void Adopted(const std::string& writer, uint32_t version) {
    by_writer_[writer] = version;
    if (by_writer_.size() > kMaxWriters) {
      auto victim = by_writer_.begin();
      if (victim->first == writer) ++victim;
      by_writer_.erase(victim);
    }
  }

 private:
  static constexpr size_t kMaxWriters = 64;
  std::map<std::string, uint32_t> by_writer_;
};

}  // namespace mnemo
