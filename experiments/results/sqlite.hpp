// The one SQLite wrapper of the results databases: a connection and a
// prepared statement that close themselves, with the errors of the project
// (an unopenable file is an InputError naming it; a failing statement a
// std::runtime_error "sqlite: ..."). Used by the recorder, the episode store
// and merge/export (experiments/results/).
//
// The `episodes` table is created here only (create_episodes_table): the
// recorder's schema, a resumed database from before episodes were recorded
// and `foresight record` all go through it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

struct sqlite3;
struct sqlite3_stmt;

namespace foresight::experiments::sqlite {

/// How long every connection to a results database waits for another's lock
/// before failing with SQLITE_BUSY. Readers rarely block a writer in WAL mode,
/// but they do while a new database turns to WAL and while SQLite recovers a
/// log; a reader looking at a run in progress (`foresight status`, sqlite3)
/// must then delay the run, never end it.
inline constexpr int kBusyTimeoutMs = 10000;

/// sqlite3_open_v2(path, db, flags) for a results database; an opened
/// connection waits kBusyTimeoutMs for a lock. Returns SQLite's code (*db is
/// set, as by sqlite3_open_v2, even on failure: close it). Every connection
/// the project opens goes through here.
int open_connection(const std::string& path, int flags, sqlite3** db);

/// `name` as an SQL identifier: in double quotes, inner quotes doubled.
inline std::string quote_id(const std::string& name) {
  std::string q = "\"";
  for (char c : name) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

/// A prepared statement; finalised on destruction. Columns and parameters
/// count as SQLite does (parameters from 1, columns from 0).
class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql);  // throws std::runtime_error
  ~Statement();
  Statement(Statement&& o) noexcept : st_(o.st_), db_(o.db_) { o.st_ = nullptr; }
  Statement& operator=(Statement&& o) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  void bind(int k, int v);
  void bind(int k, long long v);
  void bind(int k, std::uint64_t v);  // stored as the int64 of the same bits
  void bind_real(int k, double v);    // NULL when not finite
  void bind_text(int k, const std::string& v);
  void bind_static_text(int k, const char* v);  // `v` outlives the step
  void bind_blob(int k, const void* data, std::size_t bytes);
  void bind_null(int k);

  /// One step: true on a row, false when done (or on an error: see Database::error).
  bool row();
  /// Steps an INSERT/UPDATE, then resets the statement and clears its
  /// bindings; throws std::runtime_error("<what>: <sqlite message>") on failure.
  void run(const std::string& what = "sqlite insert");

  bool is_null(int c) const;
  int integer(int c) const;
  long long int64(int c) const;
  double real(int c) const;  // NaN for NULL
  std::string text(int c) const;  // "" for NULL
  std::string blob(int c) const;
  int columns() const;
  std::string column_name(int c) const;
  int column_type(int c) const;  // SQLITE_INTEGER, SQLITE_FLOAT, ...

  sqlite3_stmt* get() const { return st_; }

 private:
  sqlite3_stmt* st_ = nullptr;
  sqlite3* db_ = nullptr;
};

/// A connection; closed on destruction.
class Database {
 public:
  enum class Mode { read_only, read_write, create };
  /// Opens `path` (a file name, or a "file:" URI). On failure throws
  /// InputError(path, failure) — with ": <sqlite message>" appended when
  /// `with_reason`. The connection waits kBusyTimeoutMs for a lock.
  Database(const std::string& path, Mode mode, const std::string& failure, bool with_reason = true);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  /// Runs `sql` (several statements allowed); throws std::runtime_error("sqlite: ...").
  void exec(const std::string& sql);
  /// Runs `sql`; on failure throws InputError(blame, what + ": " + message).
  void exec(const std::string& sql, const std::string& blame, const std::string& what);
  /// A prepared statement; throws std::runtime_error("sqlite: <message> in <sql>").
  Statement prepare(const std::string& sql);
  /// A prepared statement, or nothing when `sql` does not compile (a missing table or column).
  std::optional<Statement> try_prepare(const std::string& sql);

  std::string error() const;  // the connection's last message
  sqlite3* get() const { return db_; }
  const std::string& path() const { return path_; }

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
};

/// The episodes table: CREATE TABLE IF NOT EXISTS episodes (config, trial,
/// method, format, data BLOB, PRIMARY KEY (config, trial, method)).
const char* episodes_table_sql();
void create_episodes_table(Database& db);

}  // namespace foresight::experiments::sqlite
