#pragma once
// The trainer's state database (config `state_db`): one row of TrainerState (the run, the
// hand-outs, the pool's results, the policy version) and every episode record the trainer learned,
// in the order it learned them, so that a restarted trainer fits the same models from them. SQLite
// through mnemo::store; written in one transaction per change, so a KILL at any point leaves the
// state of the last whole change. Not thread-safe: the trainer's lock guards it.
#include <functional>
#include <memory>
#include <string>

#include "mnemo/records/episode.pb.h"
#include "mnemo/records/trainer_state.pb.h"
#include "store/sqlite_db.h"

namespace mnemo::trainer {

class TrainerStore {
 public:
  /// Opens (creating when missing) the database at `path`; a damaged one is moved aside (its new
  /// name in `quarantined`) and a new one made: the trainer owns the file.
  static std::unique_ptr<TrainerStore> Open(const std::string& path, std::string* error, std::string* quarantined);

  /// The saved state; false when there is none yet (a new file). A row that does not parse is an
  /// error.
  bool Load(records::TrainerState* state, bool* found, std::string* error);
  /// Replaces the saved state, and appends `learned` (when given) to the learned records, in one
  /// transaction.
  bool Save(const records::TrainerState& state, const records::EpisodeRecord* learned, std::string* error);
  /// Every learned record, in the order learned; `visit` returns false to stop.
  bool ForEachLearned(const std::function<bool(const records::EpisodeRecord&)>& visit, std::string* error);

 private:
  explicit TrainerStore(std::unique_ptr<store::SqliteDb> db) : db_(std::move(db)) {}
  std::unique_ptr<store::SqliteDb> db_;
};

}  // namespace mnemo::trainer
