#include "store/sqlite_db.h"

#include <sqlite3.h>

#include "core/quarantine.h"

namespace mnemo::store {

static_assert(kRow == SQLITE_ROW && kDone == SQLITE_DONE);

Stmt::Stmt(sqlite3* db, const char* sql) { ok_ = sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) == SQLITE_OK; }
Stmt::~Stmt() { sqlite3_finalize(s_); }

Stmt& Stmt::Text(int i, const std::string& v) {
  sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  return *this;
}
Stmt& Stmt::Blob(int i, const std::string& v) {
  sqlite3_bind_blob(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  return *this;
}
Stmt& Stmt::Int(int i, int64_t v) {
  sqlite3_bind_int64(s_, i, v);
  return *this;
}
Stmt& Stmt::Real(int i, double v) {
  sqlite3_bind_double(s_, i, v);
  return *this;
}
Stmt& Stmt::Null(int i) {
  sqlite3_bind_null(s_, i);
  return *this;
}
int Stmt::Step() { return ok_ ? sqlite3_step(s_) : SQLITE_MISUSE; }
std::string Stmt::ColumnText(int i) {
  const auto* p = sqlite3_column_text(s_, i);
  return p ? std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(s_, i)) : std::string();
}
std::string Stmt::ColumnBlob(int i) {
  const auto* p = static_cast<const char*>(sqlite3_column_blob(s_, i));
  return p ? std::string(p, sqlite3_column_bytes(s_, i)) : std::string();
}
int64_t Stmt::ColumnInt(int i) { return sqlite3_column_int64(s_, i); }
double Stmt::ColumnReal(int i) { return sqlite3_column_double(s_, i); }

namespace {

// What PRAGMA quick_check found: nothing (""), damage (`*damaged` true: its first line, or
// SQLite's "not a database" / "malformed"), or that it could not look (a lock another process
// held past the busy timeout, an I/O error: `*damaged` false), which is no reason to move a file.
std::string QuickCheck(sqlite3* db, bool* damaged) {
  *damaged = false;
  Stmt q(db, "PRAGMA quick_check(1)");
  const int rc = q.ok() ? q.Step() : sqlite3_errcode(db);
  if (rc != SQLITE_ROW) {
    const int primary = sqlite3_errcode(db) & 0xff;
    *damaged = primary == SQLITE_CORRUPT || primary == SQLITE_NOTADB;
    return sqlite3_errmsg(db);
  }
  const std::string verdict = q.ColumnText(0);
  if (verdict == "ok") return "";
  *damaged = true;
  return verdict.empty() ? "no answer" : verdict;
}

}  // namespace

std::unique_ptr<SqliteDb> SqliteDb::Open(const std::string& path, const OpenOptions& o, std::string* error,
                                         std::string* quarantined) {
  if (quarantined) quarantined->clear();
  sqlite3* raw = nullptr;
  if (sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX, nullptr) !=
      SQLITE_OK) {
    *error = path + ": cannot open " + o.what + ": " + (raw ? sqlite3_errmsg(raw) : "out of memory");
    sqlite3_close(raw);
    return nullptr;
  }
  // A user's sqlite3 shell, or another process sharing the file, may hold a lock for a moment:
  // wait for it, here already, so that the check below does not take a lock for damage.
  sqlite3_busy_timeout(raw, 5000);
  // Checked before anything is written: writing to a damaged file spreads the damage, and the
  // first to notice would be a later reader ("database disk image is malformed").
  bool damaged = false;
  if (const std::string damage = QuickCheck(raw, &damaged); !damage.empty()) {
    sqlite3_close(raw);
    if (!damaged) {
      *error = path + ": cannot check " + o.what + ": " + damage;
      return nullptr;
    }
    if (!o.quarantine_damaged) {
      *error = path + ": " + o.what + " fails PRAGMA quick_check: " + damage;
      return nullptr;
    }
    const std::string aside = Quarantine(path, {"-wal", "-shm"});
    if (aside.empty()) {
      *error = path + ": " + o.what + " fails PRAGMA quick_check (" + damage + ") and cannot be moved aside";
      return nullptr;
    }
    OpenOptions again = o;
    again.quarantine_damaged = false;  // a new file that fails too is not moved again
    auto db = Open(path, again, error);
    if (db && quarantined) *quarantined = aside + " (" + damage + ")";
    return db;
  }
  std::unique_ptr<SqliteDb> db(new SqliteDb(raw, path));
  // WAL: readers (the sqlite3 shell, exporters) never block the owner. synchronous=FULL: a commit
  // is on disk before it returns, so a power cut loses nothing committed either.
  if (!db->Exec("PRAGMA journal_mode=WAL", error) || !db->Exec("PRAGMA synchronous=FULL", error) ||
      !db->Exec("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)", error) ||
      !db->Exec(o.schema.c_str(), error)) {
    return nullptr;
  }
  Stmt get(raw, "SELECT value FROM meta WHERE key = 'schema_version'");
  if (get.ok() && get.Step() == SQLITE_ROW) {
    const std::string v = get.ColumnText(0);
    if (v != std::to_string(o.schema_version)) {
      *error = path + ": " + o.what + " has schema version " + v + ", this build reads " + std::to_string(o.schema_version);
      return nullptr;
    }
  } else {
    Stmt put(raw, "INSERT INTO meta (key, value) VALUES ('schema_version', ?)");
    if (!put.ok() || put.Text(1, std::to_string(o.schema_version)).Step() != SQLITE_DONE) {
      *error = db->Error("cannot write the schema version");
      return nullptr;
    }
  }
  return db;
}

SqliteDb::~SqliteDb() { sqlite3_close(db_); }

std::string SqliteDb::Error(const std::string& what) {
  last_full_ = sqlite3_errcode(db_) == SQLITE_FULL;
  return path_ + ": " + what + ": " + sqlite3_errmsg(db_);
}

int SqliteDb::Changes() const { return sqlite3_changes(db_); }

bool SqliteDb::LastErrorWasFull() const { return last_full_; }

bool SqliteDb::Exec(const char* sql, std::string* error) {
  char* msg = nullptr;
  if (const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &msg); rc != SQLITE_OK) {
    last_full_ = rc == SQLITE_FULL;
    *error = path_ + ": " + (msg ? msg : "sqlite error");
    sqlite3_free(msg);
    return false;
  }
  return true;
}

Transaction::Transaction(SqliteDb& db, std::string* error) : db_(db) { ok_ = db_.Exec("BEGIN IMMEDIATE", error); }

Transaction::~Transaction() {
  // SQLite has rolled back by itself after some errors (SQLITE_FULL among them): a ROLLBACK then
  // fails, and its error would replace the one that mattered.
  if (ok_ && !done_ && !sqlite3_get_autocommit(db_.raw())) {
    std::string ignored;
    db_.Exec("ROLLBACK", &ignored);
  }
}

bool Transaction::Commit(std::string* error) {
  if (!ok_ || done_) return false;
  done_ = db_.Exec("COMMIT", error);
  return done_;
}

}  // namespace mnemo::store
