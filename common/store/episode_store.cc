#include "store/episode_store.h"

#include <sqlite3.h>

#include <algorithm>

namespace mnemo::store {
namespace {

constexpr int kSchemaVersion = 1;

// The schema, documented in docs/services/feedback.md. Columns beside `record` exist for queries;
// `record` is the truth (records::EpisodeRecord).
constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS episodes (
  episode_id TEXT PRIMARY KEY, robot_id TEXT NOT NULL, task_id TEXT, instruction TEXT,
  home_seed INTEGER, policy_version INTEGER NOT NULL, complete INTEGER NOT NULL, incomplete_reason TEXT,
  success INTEGER, percent_complete REAL, steps INTEGER NOT NULL, failed_steps INTEGER NOT NULL,
  sim_steps INTEGER, planning_cycles INTEGER, rearrangements INTEGER, extraneous_actions INTEGER,
  travel_m REAL, restarts INTEGER NOT NULL, started_unix_s REAL, stored_unix_s REAL NOT NULL,
  record BLOB NOT NULL);
CREATE INDEX IF NOT EXISTS episodes_by_robot ON episodes (robot_id, stored_unix_s);
CREATE INDEX IF NOT EXISTS episodes_by_policy ON episodes (policy_version, success);
CREATE INDEX IF NOT EXISTS episodes_by_home ON episodes (home_seed);
CREATE TABLE IF NOT EXISTS steps (
  episode_id TEXT NOT NULL REFERENCES episodes (episode_id), action_id TEXT NOT NULL, node_id INTEGER NOT NULL,
  parent_node_id INTEGER NOT NULL, skill TEXT, program TEXT, executed INTEGER, failure_reason TEXT,
  step_value INTEGER, task_value INTEGER, travel_m REAL, policy_version INTEGER,
  PRIMARY KEY (episode_id, action_id));
CREATE INDEX IF NOT EXISTS steps_by_skill ON steps (skill, step_value);
CREATE TABLE IF NOT EXISTS in_flight (
  episode_id TEXT PRIMARY KEY, robot_id TEXT NOT NULL, updated_unix_s REAL NOT NULL, record BLOB NOT NULL);
)sql";

int FailedSteps(const records::EpisodeRecord& r) {
  int n = 0;
  for (const auto& s : r.steps()) n += s.has_step_feedback() && !s.step_value();
  return n;
}

}  // namespace

std::unique_ptr<EpisodeStore> EpisodeStore::Open(const std::string& path, std::string* error, std::string* quarantined) {
  OpenOptions o;
  o.what = "the feedback database";
  o.schema = kSchema;
  o.schema_version = kSchemaVersion;
  o.quarantine_damaged = quarantined != nullptr;
  auto db = SqliteDb::Open(path, o, error, quarantined);
  if (!db) return nullptr;
  return std::unique_ptr<EpisodeStore>(new EpisodeStore(std::move(db)));
}

bool EpisodeStore::LimitSize(double mib, std::string* error) {
  int64_t page_size = 0;
  {
    Stmt q(db_->raw(), "PRAGMA page_size");
    if (!q.ok() || q.Step() != SQLITE_ROW) {
      *error = db_->Error("cannot read the page size");
      return false;
    }
    page_size = q.ColumnInt(0);
  }
  // SQLite's own largest page count stands for "no limit"; it keeps the file's present size as a floor.
  const int64_t pages = mib > 0 ? std::max<int64_t>(1, static_cast<int64_t>(mib * 1024 * 1024) / std::max<int64_t>(1, page_size))
                                : 4294967294LL;
  return db_->Exec(("PRAGMA max_page_count = " + std::to_string(pages)).c_str(), error);
}

bool EpisodeStore::Has(const std::string& episode_id) {
  Stmt q(db_->raw(), "SELECT 1 FROM episodes WHERE episode_id = ?");
  return q.ok() && q.Text(1, episode_id).Step() == SQLITE_ROW;
}

bool EpisodeStore::Get(const std::string& episode_id, records::EpisodeRecord* r, bool* found, std::string* error) {
  *found = false;
  Stmt q(db_->raw(), "SELECT record FROM episodes WHERE episode_id = ?");
  if (!q.ok()) {
    *error = db_->Error("cannot read episode " + episode_id);
    return false;
  }
  const int rc = q.Text(1, episode_id).Step();
  if (rc == SQLITE_DONE) return true;
  if (rc != SQLITE_ROW) {
    *error = db_->Error("cannot read episode " + episode_id);
    return false;
  }
  if (!r->ParseFromString(q.ColumnBlob(0)) || r->episode_id() != episode_id) {
    *error = db_->path() + ": stored episode " + episode_id + " does not parse";
    return false;
  }
  *found = true;
  return true;
}

bool EpisodeStore::Commit(const records::EpisodeRecord& r, double now, bool* inserted, std::string* error) {
  *inserted = false;
  Transaction tx(*db_, error);
  if (!tx.ok()) return false;
  // The error is read before the transaction rolls back (on return), which would replace it.
  auto fail = [&](const std::string& what) {
    *error = db_->Error(what);
    return false;
  };
  std::string blob;
  if (!r.SerializeToString(&blob)) return fail("cannot serialise episode " + r.episode_id());
  Stmt ins(db_->raw(), R"sql(INSERT OR IGNORE INTO episodes (episode_id, robot_id, task_id, instruction, home_seed,
      policy_version, complete, incomplete_reason, success, percent_complete, steps, failed_steps, sim_steps,
      planning_cycles, rearrangements, extraneous_actions, travel_m, restarts, started_unix_s, stored_unix_s, record)
      VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?))sql");
  if (!ins.ok()) return fail("cannot prepare the episode insert");
  ins.Text(1, r.episode_id()).Text(2, r.robot_id()).Text(3, r.task_id()).Text(4, r.instruction());
  if (r.has_home_seed()) ins.Int(5, static_cast<int64_t>(r.home_seed())); else ins.Null(5);
  ins.Int(6, r.policy_version()).Int(7, r.complete()).Text(8, r.incomplete_reason());
  if (r.has_outcome()) {
    const auto& o = r.outcome();
    ins.Int(9, o.success()).Real(10, o.percent_complete());
    ins.Int(13, o.sim_steps()).Int(14, o.planning_cycles()).Int(15, o.rearrangements()).Int(16, o.extraneous_actions());
    ins.Real(17, o.travel_m());
  } else {
    for (int i : {9, 10, 13, 14, 15, 16, 17}) ins.Null(i);
  }
  ins.Int(11, r.steps_size()).Int(12, FailedSteps(r)).Int(18, r.restarts()).Real(19, r.first_event_unix_s());
  ins.Real(20, now).Blob(21, blob);
  if (ins.Step() != SQLITE_DONE) return fail("cannot store episode " + r.episode_id());
  *inserted = db_->Changes() > 0;
  if (*inserted) {
    for (const auto& s : r.steps()) {
      Stmt st(db_->raw(), R"sql(INSERT OR REPLACE INTO steps (episode_id, action_id, node_id, parent_node_id, skill, program,
          executed, failure_reason, step_value, task_value, travel_m, policy_version) VALUES (?,?,?,?,?,?,?,?,?,?,?,?))sql");
      if (!st.ok()) return fail("cannot prepare the step insert");
      st.Text(1, r.episode_id()).Text(2, s.action_id()).Int(3, s.node_id()).Int(4, s.parent_node_id());
      st.Text(5, s.calls_size() ? s.calls(s.calls_size() - 1).skill() : "").Text(6, s.program());
      st.Int(7, s.executed()).Text(8, s.failure_reason()).Int(9, s.step_value()).Int(10, s.task_value());
      st.Real(11, s.travel_m()).Int(12, s.policy_version());
      if (st.Step() != SQLITE_DONE) return fail("cannot store a step of " + r.episode_id());
    }
  }
  Stmt del(db_->raw(), "DELETE FROM in_flight WHERE episode_id = ?");
  if (!del.ok() || del.Text(1, r.episode_id()).Step() != SQLITE_DONE) return fail("cannot clear the journal");
  return tx.Commit(error);
}

bool EpisodeStore::Journal(const records::EpisodeRecord& r, double now, std::string* error) {
  std::string blob;
  if (!r.SerializeToString(&blob)) {
    *error = db_->path() + ": cannot serialise episode " + r.episode_id();
    return false;
  }
  Stmt up(db_->raw(), "INSERT OR REPLACE INTO in_flight (episode_id, robot_id, updated_unix_s, record) VALUES (?,?,?,?)");
  if (!up.ok() || up.Text(1, r.episode_id()).Text(2, r.robot_id()).Real(3, now).Blob(4, blob).Step() != SQLITE_DONE) {
    *error = db_->Error("cannot journal episode " + r.episode_id());
    return false;
  }
  return true;
}

bool EpisodeStore::Discard(const std::string& episode_id, std::string* error) {
  Stmt del(db_->raw(), "DELETE FROM in_flight WHERE episode_id = ?");
  if (!del.ok() || del.Text(1, episode_id).Step() != SQLITE_DONE) {
    *error = db_->Error("cannot discard the journal entry of " + episode_id);
    return false;
  }
  return true;
}

std::vector<records::EpisodeRecord> EpisodeStore::InFlight(std::vector<std::string>* bad) {
  std::vector<records::EpisodeRecord> out;
  Stmt q(db_->raw(), "SELECT episode_id, record FROM in_flight ORDER BY updated_unix_s");
  while (q.ok() && q.Step() == SQLITE_ROW) {
    records::EpisodeRecord r;
    if (!r.ParseFromString(q.ColumnBlob(1)) || r.episode_id() != q.ColumnText(0)) {
      bad->push_back(q.ColumnText(0) + ": journal entry does not parse");
      continue;
    }
    out.push_back(std::move(r));
  }
  return out;
}

bool EpisodeStore::ForEachEpisode(const std::function<bool(const records::EpisodeRecord&)>& visit, std::string* error) {
  Stmt q(db_->raw(), "SELECT episode_id, record FROM episodes ORDER BY stored_unix_s, episode_id");
  if (!q.ok()) {
    *error = db_->Error("cannot read episodes");
    return false;
  }
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    records::EpisodeRecord r;
    if (!r.ParseFromString(q.ColumnBlob(1))) {
      *error = db_->path() + ": stored episode " + q.ColumnText(0) + " does not parse";
      return false;
    }
    if (!visit(r)) return true;
  }
  if (rc != SQLITE_DONE) {
    *error = db_->Error("cannot read episodes");
    return false;
  }
  return true;
}

int64_t EpisodeStore::episode_count() {
  Stmt q(db_->raw(), "SELECT COUNT(*) FROM episodes");
  return q.ok() && q.Step() == SQLITE_ROW ? q.ColumnInt(0) : -1;
}

}  // namespace mnemo::store
