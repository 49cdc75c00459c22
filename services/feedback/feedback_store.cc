#include "feedback_store.h"

#include <sqlite3.h>

#include "core/quarantine.h"

namespace mnemo::feedback {
namespace {

constexpr int kSchemaVersion = 1;

// The schema, documented in docs/services/feedback.md. Columns beside `record` exist for queries;
// `record` is the truth (records::EpisodeRecord).
constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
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

// A prepared statement, finalised on scope exit.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) { ok_ = sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) == SQLITE_OK; }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  bool ok() const { return ok_; }
  Stmt& Text(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& Blob(int i, const std::string& v) {
    sqlite3_bind_blob(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& Int(int i, int64_t v) {
    sqlite3_bind_int64(s_, i, v);
    return *this;
  }
  Stmt& Real(int i, double v) {
    sqlite3_bind_double(s_, i, v);
    return *this;
  }
  Stmt& Null(int i) {
    sqlite3_bind_null(s_, i);
    return *this;
  }
  int Step() { return sqlite3_step(s_); }
  std::string ColumnText(int i) {
    const auto* p = sqlite3_column_text(s_, i);
    return p ? std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(s_, i)) : std::string();
  }
  std::string ColumnBlob(int i) {
    const auto* p = static_cast<const char*>(sqlite3_column_blob(s_, i));
    return p ? std::string(p, sqlite3_column_bytes(s_, i)) : std::string();
  }
  int64_t ColumnInt(int i) { return sqlite3_column_int64(s_, i); }

 private:
  sqlite3_stmt* s_ = nullptr;
  bool ok_ = false;
};

int FailedSteps(const records::EpisodeRecord& r) {
  int n = 0;
  for (const auto& s : r.steps()) n += s.has_step_feedback() && !s.step_value();
  return n;
}

// "" when the database at `db` passes PRAGMA quick_check, else what it said (its first line).
std::string QuickCheck(sqlite3* db) {
  Stmt q(db, "PRAGMA quick_check(1)");
  if (!q.ok() || q.Step() != SQLITE_ROW) return sqlite3_errmsg(db);
  const std::string verdict = q.ColumnText(0);
  return verdict == "ok" ? "" : verdict.empty() ? "no answer" : verdict;
}

}  // namespace

std::unique_ptr<FeedbackStore> FeedbackStore::Open(const std::string& path, std::string* error, std::string* quarantined) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    *error = path + ": cannot open the feedback database: " + (db ? sqlite3_errmsg(db) : "out of memory");
    sqlite3_close(db);
    return nullptr;
  }
  // Checked before anything is written: writing to a damaged file spreads the damage, and the
  // first to notice would be a later `mnemo export` ("database disk image is malformed").
  if (const std::string damage = QuickCheck(db); !damage.empty()) {
    sqlite3_close(db);
    if (!quarantined) {
      *error = path + ": the feedback database fails PRAGMA quick_check: " + damage;
      return nullptr;
    }
    const std::string aside = Quarantine(path, {"-wal", "-shm"});
    if (aside.empty()) {
      *error = path + ": the feedback database fails PRAGMA quick_check (" + damage + ") and cannot be moved aside";
      return nullptr;
    }
    *quarantined = aside + " (" + damage + ")";
    return Open(path, error, nullptr);
  }
  std::unique_ptr<FeedbackStore> s(new FeedbackStore(db, path));
  sqlite3_busy_timeout(db, 5000);  // a user's sqlite3 shell may hold a read lock for a moment
  // WAL: readers (the sqlite3 shell, exporters) never block the collector. synchronous=FULL: a
  // commit is on disk before Commit() returns, so a power cut loses no stored episode either.
  if (!s->Exec("PRAGMA journal_mode=WAL", error) || !s->Exec("PRAGMA synchronous=FULL", error) ||
      !s->Exec(kSchema, error)) {
    return nullptr;
  }
  Stmt get(db, "SELECT value FROM meta WHERE key = 'schema_version'");
  if (get.ok() && get.Step() == SQLITE_ROW) {
    const std::string v = get.ColumnText(0);
    if (v != std::to_string(kSchemaVersion)) {
      *error = path + ": feedback database schema version " + v + ", this build reads " + std::to_string(kSchemaVersion);
      return nullptr;
    }
  } else {
    Stmt put(db, "INSERT INTO meta (key, value) VALUES ('schema_version', ?)");
    if (!put.ok() || put.Text(1, std::to_string(kSchemaVersion)).Step() != SQLITE_DONE) {
      *error = s->Error("cannot write the schema version");
      return nullptr;
    }
  }
  return s;
}

FeedbackStore::~FeedbackStore() { sqlite3_close(db_); }

std::string FeedbackStore::Error(const std::string& what) const { return path_ + ": " + what + ": " + sqlite3_errmsg(db_); }

bool FeedbackStore::Exec(const char* sql, std::string* error) {
  char* msg = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &msg) != SQLITE_OK) {
    *error = path_ + ": " + (msg ? msg : "sqlite error");
    sqlite3_free(msg);
    return false;
  }
  return true;
}

bool FeedbackStore::Has(const std::string& episode_id) {
  Stmt q(db_, "SELECT 1 FROM episodes WHERE episode_id = ?");
  return q.ok() && q.Text(1, episode_id).Step() == SQLITE_ROW;
}

bool FeedbackStore::Commit(const records::EpisodeRecord& r, double now, bool* inserted, std::string* error) {
  *inserted = false;
  if (!Exec("BEGIN IMMEDIATE", error)) return false;
  auto fail = [&](const std::string& what) {
    *error = Error(what);
    std::string ignored;
    Exec("ROLLBACK", &ignored);
    return false;
  };
  std::string blob;
  if (!r.SerializeToString(&blob)) return fail("cannot serialise episode " + r.episode_id());
  Stmt ins(db_, R"sql(INSERT OR IGNORE INTO episodes (episode_id, robot_id, task_id, instruction, home_seed,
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
  *inserted = sqlite3_changes(db_) > 0;
  if (*inserted) {
    for (const auto& s : r.steps()) {
      Stmt st(db_, R"sql(INSERT OR REPLACE INTO steps (episode_id, action_id, node_id, parent_node_id, skill, program,
          executed, failure_reason, step_value, task_value, travel_m, policy_version) VALUES (?,?,?,?,?,?,?,?,?,?,?,?))sql");
      if (!st.ok()) return fail("cannot prepare the step insert");
      st.Text(1, r.episode_id()).Text(2, s.action_id()).Int(3, s.node_id()).Int(4, s.parent_node_id());
      st.Text(5, s.calls_size() ? s.calls(s.calls_size() - 1).skill() : "").Text(6, s.program());
      st.Int(7, s.executed()).Text(8, s.failure_reason()).Int(9, s.step_value()).Int(10, s.task_value());
      st.Real(11, s.travel_m()).Int(12, s.policy_version());
      if (st.Step() != SQLITE_DONE) return fail("cannot store a step of " + r.episode_id());
    }
  }
  Stmt del(db_, "DELETE FROM in_flight WHERE episode_id = ?");
  if (!del.ok() || del.Text(1, r.episode_id()).Step() != SQLITE_DONE) return fail("cannot clear the journal");
  return Exec("COMMIT", error);
}

bool FeedbackStore::Journal(const records::EpisodeRecord& r, double now, std::string* error) {
  std::string blob;
  if (!r.SerializeToString(&blob)) {
    *error = path_ + ": cannot serialise episode " + r.episode_id();
    return false;
  }
  Stmt up(db_, "INSERT OR REPLACE INTO in_flight (episode_id, robot_id, updated_unix_s, record) VALUES (?,?,?,?)");
  if (!up.ok() || up.Text(1, r.episode_id()).Text(2, r.robot_id()).Real(3, now).Blob(4, blob).Step() != SQLITE_DONE) {
    *error = Error("cannot journal episode " + r.episode_id());
    return false;
  }
  return true;
}

bool FeedbackStore::Discard(const std::string& episode_id, std::string* error) {
  Stmt del(db_, "DELETE FROM in_flight WHERE episode_id = ?");
  if (!del.ok() || del.Text(1, episode_id).Step() != SQLITE_DONE) {
    *error = Error("cannot discard the journal entry of " + episode_id);
    return false;
  }
  return true;
}

std::vector<records::EpisodeRecord> FeedbackStore::InFlight(std::vector<std::string>* bad) {
  std::vector<records::EpisodeRecord> out;
  Stmt q(db_, "SELECT episode_id, record FROM in_flight ORDER BY updated_unix_s");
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

bool FeedbackStore::ForEachEpisode(const std::function<bool(const records::EpisodeRecord&)>& visit, std::string* error) {
  Stmt q(db_, "SELECT episode_id, record FROM episodes ORDER BY stored_unix_s, episode_id");
  if (!q.ok()) {
    *error = Error("cannot read episodes");
    return false;
  }
  int rc;
  while ((rc = q.Step()) == SQLITE_ROW) {
    records::EpisodeRecord r;
    if (!r.ParseFromString(q.ColumnBlob(1))) {
      *error = path_ + ": stored episode " + q.ColumnText(0) + " does not parse";
      return false;
    }
    if (!visit(r)) return true;
  }
  if (rc != SQLITE_DONE) {
    *error = Error("cannot read episodes");
    return false;
  }
  return true;
}

int64_t FeedbackStore::episode_count() {
  Stmt q(db_, "SELECT COUNT(*) FROM episodes");
  return q.ok() && q.Step() == SQLITE_ROW ? q.ColumnInt(0) : -1;
}

}  // namespace mnemo::feedback
