#pragma once
// mnemo's one SQLite wrapper: a database opened for a single owner in WAL mode with full syncs,
// checked before anything is written, with a versioned schema; and prepared statements that are
// finalised on scope exit. The feedback collector's episode store, the trainer's state and the
// model backends' response cache use it.
// Not thread-safe: one thread owns a database (the connection itself is serialised).
#include <cstdint>
#include <memory>
#include <string>

struct sqlite3;
struct sqlite3_stmt;

namespace mnemo::store {

/// Step() results, so that users need not include sqlite3.h (SQLITE_ROW, SQLITE_DONE).
inline constexpr int kRow = 100;
inline constexpr int kDone = 101;

/// A prepared statement; binds return *this, so a row is `Stmt(db, sql).Text(1, a).Int(2, b).Step()`.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql);
  ~Stmt();
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  bool ok() const { return ok_; }
  Stmt& Text(int i, const std::string& v);
  Stmt& Blob(int i, const std::string& v);
  Stmt& Int(int i, int64_t v);
  Stmt& Real(int i, double v);
  Stmt& Null(int i);
  /// sqlite3_step: kRow, kDone or another SQLite result code.
  int Step();
  std::string ColumnText(int i);
  std::string ColumnBlob(int i);
  int64_t ColumnInt(int i);
  double ColumnReal(int i);

 private:
  sqlite3_stmt* s_ = nullptr;
  bool ok_ = false;
};

struct OpenOptions {
  /// What the file is, for errors: "the feedback database".
  std::string what = "the database";
  /// Statements run at every open (CREATE ... IF NOT EXISTS); a `meta (key, value)` table is
  /// made beside them for the schema version.
  std::string schema;
  int schema_version = 1;
  /// A file that fails `PRAGMA quick_check` is moved aside (with its -wal and -shm) and a new one
  /// made when true, the owner's choice; readers that must never move a live file leave it false
  /// and get an error.
  bool quarantine_damaged = false;
};

class SqliteDb {
 public:
  /// Opens (creating when missing) the database at `path`. Null with `error` naming the path and
  /// SQLite's reason, also for another schema version (refused, not migrated). `quarantined`,
  /// when given, is set to where a damaged file went and why ("" when none was).
  static std::unique_ptr<SqliteDb> Open(const std::string& path, const OpenOptions& options, std::string* error,
                                        std::string* quarantined = nullptr);
  ~SqliteDb();
  SqliteDb(const SqliteDb&) = delete;
  SqliteDb& operator=(const SqliteDb&) = delete;

  sqlite3* raw() const { return db_; }
  const std::string& path() const { return path_; }
  /// Runs `sql` (one or more statements); false with `error` naming the file.
  bool Exec(const char* sql, std::string* error);
  /// "<path>: <what>: <SQLite's last error>", read when the error happened (a rollback after it
  /// would replace it); it also sets what LastErrorWasFull says.
  std::string Error(const std::string& what);
  /// Rows the last statement changed.
  int Changes() const;
  /// Whether the last error reported (Error, Exec) was SQLITE_FULL: the disk, or the file's size
  /// limit (PRAGMA max_page_count).
  bool LastErrorWasFull() const;

 private:
  SqliteDb(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  sqlite3* db_;
  std::string path_;
  bool last_full_ = false;
};

/// BEGIN IMMEDIATE ... COMMIT, rolled back unless Commit() ran.
class Transaction {
 public:
  Transaction(SqliteDb& db, std::string* error);
  ~Transaction();
  bool ok() const { return ok_; }
  bool Commit(std::string* error);

 private:
  SqliteDb& db_;
  bool ok_ = false;
  bool done_ = false;
};

}  // namespace mnemo::store
