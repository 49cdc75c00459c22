#pragma once
// Moving a damaged file aside instead of deleting or overwriting it: the memory's state files and
// the feedback database, so that a user can still recover what was in it.
#include <string>
#include <vector>

namespace mnemo {

/// Renames `path` to `path`.quarantined.<unix time>, and each `path`+suffix that exists (a
/// database's "-wal", "-shm") beside it under the same new name; the new name of `path`, or ""
/// when it could not be moved.
std::string Quarantine(const std::string& path, const std::vector<std::string>& companion_suffixes = {});

}  // namespace mnemo
