#pragma once
// Who may change a robot's state (no DDS). Per key (a robot id), the first writer to speak owns
// it; a sample from any other writer is foreign and refused, until the owner is gone (its writer
// no longer matched, e.g. the process died), when the next writer to speak takes over and the
// key's version history starts again. This is the defence that holds without authentication:
// a buggy or hostile peer cannot take over a robot whose owner is alive. DDS-Security
// authenticates writers on top of it.
#include <map>
#include <string>

namespace mnemo {

class Ownership {
 public:
  enum class Verdict {
    kOwner,     ///< from the key's owner
    kNewOwner,  ///< the first writer for the key, or one taking over from a gone owner
    kForeign,   ///< from another writer while the owner is alive: refuse
  };

  /// `writer` speaks for `key`; `owner_alive` says whether the current owner (if any) is still
  /// there. kNewOwner makes `writer` the owner.
  template <class OwnerAlive>
  Verdict Check(const std::string& key, const std::string& writer, OwnerAlive owner_alive) {
    auto it = owners_.find(key);
    if (it == owners_.end()) {
      owners_[key] = writer;
      return Verdict::kNewOwner;
    }
    if (it->second == writer) return Verdict::kOwner;
    if (owner_alive(it->second)) return Verdict::kForeign;
    it->second = writer;
    return Verdict::kNewOwner;
  }
  void Forget(const std::string& key) { owners_.erase(key); }
  size_t size() const { return owners_.size(); }

 private:
  std::map<std::string, std::string> owners_;  // key -> writer id
};

}  // namespace mnemo
