#pragma once
// Who may change a robot's state (no DDS). Per key (a robot id), the first writer to speak owns
// it; a sample from any other writer is foreign and refused, until the owner is gone (its writer
// no longer matched, e.g. the process died) or the new writer supersedes it (a restart of the
// owner's service on the owner's host: the dead process's writer stays matched for its whole
// lease, 20 s by default, and waiting that long stalled a restarted camera_source's robot), when
// the new writer takes over and the key's version history starts again. This is the defence that
// holds without authentication: a buggy or hostile peer on another host, or a tool, cannot take
// over a robot whose owner is alive. DDS-Security authenticates writers on top of it.
#include <map>
#include <string>

namespace mnemo {

class Ownership {
 public:
  enum class Verdict {
    kOwner,     ///< from the key's owner
    kNewOwner,  ///< the first writer for the key, or one taking over from a gone owner
    kHandover,  ///< a restart of the owner's service taking over while the old writer is still matched
    kForeign,   ///< from another writer while the owner is alive: refuse
  };

  /// `writer` speaks for `key`; `owner_alive(owner)` says whether the current owner (if any) is
  /// still there, `supersedes(writer, owner)` whether `writer` is its restart. kNewOwner and
  /// kHandover make `writer` the owner.
  template <class OwnerAlive, class Supersedes>
  Verdict Check(const std::string& key, const std::string& writer, OwnerAlive owner_alive, Supersedes supersedes) {
    auto it = owners_.find(key);
    if (it == owners_.end()) {
      if (owners_.size() >= kMaxKeys && !EvictGone(owner_alive)) return Verdict::kForeign;
      owners_[key] = writer;
      return Verdict::kNewOwner;
    }
    if (it->second == writer) return Verdict::kOwner;
    Verdict v = Verdict::kNewOwner;
    if (owner_alive(it->second)) {
      if (!supersedes(writer, it->second)) return Verdict::kForeign;
      v = Verdict::kHandover;
    }
    it->second = writer;
    return v;
  }
  template <class OwnerAlive>
  Verdict Check(const std::string& key, const std::string& writer, OwnerAlive owner_alive) {
    return Check(key, writer, owner_alive, [](const std::string&, const std::string&) { return false; });
  }
  /// True when `writer` owns `key` now (no claim made).
  bool Owns(const std::string& key, const std::string& writer) const {
    auto it = owners_.find(key);
    return it != owners_.end() && it->second == writer;
  }
  void Forget(const std::string& key) { owners_.erase(key); }
  /// Keys kept at most: a flood of made-up robot ids costs a bounded table. When full, a key whose
  /// owner is gone makes room; while every owner is alive a new key is refused (kForeign), never
  /// a live owner's evicted.
  static constexpr size_t kMaxKeys = 4096;
  size_t size() const { return owners_.size(); }

 private:
  template <class OwnerAlive>
  bool EvictGone(OwnerAlive owner_alive) {
    for (auto it = owners_.begin(); it != owners_.end(); ++it) {
      if (!owner_alive(it->second)) {
        owners_.erase(it);
        return true;
      }
    }
    return false;
  }
  std::map<std::string, std::string> owners_;  // key -> writer id
};

}  // namespace mnemo
