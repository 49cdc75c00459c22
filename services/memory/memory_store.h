#pragma once
// Memory on disk: one protobuf record per robot, written atomically.
#include <string>
#include <vector>

#include "core/quarantine.h"  // Quarantine: a file that fails to load is moved aside
#include "memory.h"

namespace mnemo::memory {

struct StoredMemory {
  std::string robot_id;
  std::string episode_id;
  uint64_t frame_seq = 0;
};

/// Writes `memory` to `path` via a temp file, fsync and rename: a crash leaves the old file or
/// the new one, never half of one. The file it replaces is kept as `path`.prev, the last good
/// copy. The file carries a magic header and a checksum. False with `error` naming the path.
bool SaveMemory(const std::string& path, const Memory& memory, const StoredMemory& meta, std::string* error);

/// Reads what SaveMemory wrote and checks it: header and checksum, format version, that it is
/// `robot_id`'s, finite and bounded boxes and centroids, unique ids and names. False with
/// `error` naming the path and the problem; `memory` is then unchanged.
bool LoadMemory(const std::string& path, const std::string& robot_id, Memory* memory, StoredMemory* meta,
                std::string* error);

/// One thing LoadOrRecover did, for the log and the counters.
struct RecoveryNote {
  bool quarantined = false;  ///< a file failed and was moved aside (or could not be)
  std::string text;
};

/// Loads `path`; when it fails to load or verify it is quarantined and the last good copy is
/// tried (and quarantined in turn if it fails too). False when neither gave a memory. `notes`
/// gets one entry per thing that happened.
bool LoadOrRecover(const std::string& path, const std::string& robot_id, Memory* memory, StoredMemory* meta,
                   std::vector<RecoveryNote>* notes);

}  // namespace mnemo::memory
