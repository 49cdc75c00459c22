#pragma once
// The episode store, the feedback database: SQLite in WAL mode, one row per stored episode (indexed columns for the
// sqlite3 shell, plus the whole record as a protobuf blob), one row per step, and a journal of
// episodes still in flight so a restarted collector picks them up. Schema:
// docs/services/feedback.md, "Schema". The collector owns and writes it; the trainer (initial
// records), `mnemo export` and `mnemo eval` read it. Not thread-safe: one thread owns a store.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mnemo/records/episode.pb.h"
#include "store/sqlite_db.h"

namespace mnemo::store {

class EpisodeStore {
 public:
  /// Opens (creating when missing) the database at `path`. Null with `error` naming the path and
  /// SQLite's reason; a database of another schema version is refused, not migrated. A database
  /// that fails `PRAGMA quick_check` (or is not one) is refused too, unless `quarantined` is given:
  /// then it is moved aside (with its -wal and -shm) to `*quarantined`, the owner's choice (the
  /// collector's; readers such as the trainer or `mnemo export` must never move a live file), and a
  /// new one is created in its place.
  static std::unique_ptr<EpisodeStore> Open(const std::string& path, std::string* error,
                                            std::string* quarantined = nullptr);

  /// Whether `episode_id` is stored already (replays and duplicates are not stored twice).
  bool Has(const std::string& episode_id);
  /// The stored record of `episode_id`: `found` false when there is none; false with `error` when
  /// it cannot be read or does not parse.
  bool Get(const std::string& episode_id, records::EpisodeRecord* record, bool* found, std::string* error);

  /// Stores a finished episode in one transaction (episode row, its steps, its journal entry
  /// removed). `inserted` false when it was stored already: nothing changes then.
  bool Commit(const records::EpisodeRecord& record, double now_unix_s, bool* inserted, std::string* error);

  /// Writes the in-flight record of an episode to the journal (replacing its previous one).
  bool Journal(const records::EpisodeRecord& record, double now_unix_s, std::string* error);
  /// Removes an episode's journal entry without storing it (an episode that never was one).
  bool Discard(const std::string& episode_id, std::string* error);

  /// The journal: episodes in flight when the last collector stopped. A row that does not parse
  /// is reported in `bad` (episode id and reason) and left in place.
  std::vector<records::EpisodeRecord> InFlight(std::vector<std::string>* bad);

  /// Every stored episode, oldest first; `visit` returns false to stop. False with `error` when a
  /// stored record does not parse (naming the episode).
  bool ForEachEpisode(const std::function<bool(const records::EpisodeRecord&)>& visit, std::string* error);

  int64_t episode_count();
  /// Bounds the file to `mib` MiB (never below what it holds now); 0 lifts the bound. False with
  /// `error` when SQLite refuses.
  bool LimitSize(double mib, std::string* error);
  const std::string& path() const { return db_->path(); }
  /// Whether the last failed write failed for want of space (the disk, or the file's limit).
  bool last_error_was_full() const { return db_->LastErrorWasFull(); }

 private:
  explicit EpisodeStore(std::unique_ptr<SqliteDb> db) : db_(std::move(db)) {}

  std::unique_ptr<SqliteDb> db_;
};

}  // namespace mnemo::store
