#pragma once
// Memory on disk: one protobuf record per robot, written atomically.
#include <string>

#include "memory.h"

namespace mnemo::memory {

struct StoredMemory {
  std::string robot_id;
  std::string episode_id;
  uint64_t frame_seq = 0;
};

/// Writes `memory` to `path` via a temp file, fsync and rename: a crash leaves the old file or
/// the new one, never half of one. False with `error` naming the path.
bool SaveMemory(const std::string& path, const Memory& memory, const StoredMemory& meta, std::string* error);

/// Reads what SaveMemory wrote. False with `error` naming the path on a missing or corrupt file
/// or an unknown format version; `memory` is then unchanged.
bool LoadMemory(const std::string& path, Memory* memory, StoredMemory* meta, std::string* error);

}  // namespace mnemo::memory
