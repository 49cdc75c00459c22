#include "trainer_store.h"

namespace mnemo::trainer {
namespace {

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS state (id INTEGER PRIMARY KEY CHECK (id = 1), state BLOB NOT NULL, saved_unix_s REAL);
CREATE TABLE IF NOT EXISTS learned (seq INTEGER PRIMARY KEY AUTOINCREMENT, episode_id TEXT NOT NULL UNIQUE, record BLOB NOT NULL);
)sql";

}  // namespace

std::unique_ptr<TrainerStore> TrainerStore::Open(const std::string& path, std::string* error, std::string* quarantined) {
  store::OpenOptions o;
  o.what = "the trainer's state database";
  o.schema = kSchema;
  o.schema_version = 1;
  o.quarantine_damaged = true;
  auto db = store::SqliteDb::Open(path, o, error, quarantined);
  if (!db) return nullptr;
  return std::unique_ptr<TrainerStore>(new TrainerStore(std::move(db)));
}

bool TrainerStore::Load(records::TrainerState* state, bool* found, std::string* error) {
  *found = false;
  store::Stmt q(db_->raw(), "SELECT state FROM state WHERE id = 1");
  if (!q.ok()) {
    *error = db_->Error("cannot read the state");
    return false;
  }
  const int rc = q.Step();
  if (rc == store::kDone) return true;
  if (rc != store::kRow) {
    *error = db_->Error("cannot read the state");
    return false;
  }
  if (!state->ParseFromString(q.ColumnBlob(0))) {
    *error = db_->path() + ": the saved trainer state does not parse as mnemo.records.TrainerState";
    return false;
  }
  *found = true;
  return true;
}

bool TrainerStore::Save(const records::TrainerState& state, const records::EpisodeRecord* learned, std::string* error) {
  std::string blob, record;
  if (!state.SerializeToString(&blob) || (learned && !learned->SerializeToString(&record))) {
    *error = db_->path() + ": cannot serialise the trainer's state";
    return false;
  }
  store::Transaction tx(*db_, error);
  if (!tx.ok()) return false;
  if (learned) {
    store::Stmt ins(db_->raw(), "INSERT OR IGNORE INTO learned (episode_id, record) VALUES (?, ?)");
    if (ins.Text(1, learned->episode_id()).Blob(2, record).Step() != store::kDone) {
      *error = db_->Error("cannot store the learned record " + learned->episode_id());
      return false;
    }
  }
  store::Stmt put(db_->raw(), "INSERT OR REPLACE INTO state (id, state, saved_unix_s) VALUES (1, ?, (julianday('now') - 2440587.5) * 86400.0)");
  if (put.Blob(1, blob).Step() != store::kDone) {
    *error = db_->Error("cannot save the trainer's state");
    return false;
  }
  return tx.Commit(error);
}

bool TrainerStore::ForEachLearned(const std::function<bool(const records::EpisodeRecord&)>& visit, std::string* error) {
  store::Stmt q(db_->raw(), "SELECT episode_id, record FROM learned ORDER BY seq");
  if (!q.ok()) {
    *error = db_->Error("cannot read the learned records");
    return false;
  }
  int rc;
  while ((rc = q.Step()) == store::kRow) {
    records::EpisodeRecord r;
    if (!r.ParseFromString(q.ColumnBlob(1)) || r.episode_id() != q.ColumnText(0)) {
      *error = db_->path() + ": learned record " + q.ColumnText(0) + " does not parse";
      return false;
    }
    if (!visit(r)) return true;
  }
  if (rc != store::kDone) {
    *error = db_->Error("cannot read the learned records");
    return false;
  }
  return true;
}

}  // namespace mnemo::trainer
