#include "experiments/results/sqlite.hpp"

#include <cmath>
#include <stdexcept>

#include <sqlite3.h>

#include "core/error.hpp"

namespace foresight::experiments::sqlite {

Statement::Statement(sqlite3* db, const std::string& sql) : db_(db) {
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st_, nullptr) != SQLITE_OK) {
    sqlite3_finalize(st_);
    throw std::runtime_error("sqlite: " + std::string(sqlite3_errmsg(db)) + " in " + sql);
  }
}

Statement::~Statement() { sqlite3_finalize(st_); }

Statement& Statement::operator=(Statement&& o) noexcept {
  if (this != &o) {
    sqlite3_finalize(st_);
    st_ = o.st_;
    db_ = o.db_;
    o.st_ = nullptr;
  }
  return *this;
}

void Statement::bind(int k, int v) { sqlite3_bind_int(st_, k, v); }
void Statement::bind(int k, long long v) { sqlite3_bind_int64(st_, k, v); }
void Statement::bind(int k, std::uint64_t v) { sqlite3_bind_int64(st_, k, static_cast<sqlite3_int64>(v)); }
void Statement::bind_real(int k, double v) {
  if (std::isfinite(v)) sqlite3_bind_double(st_, k, v);
  else sqlite3_bind_null(st_, k);
}
void Statement::bind_text(int k, const std::string& v) { sqlite3_bind_text(st_, k, v.c_str(), -1, SQLITE_TRANSIENT); }
void Statement::bind_static_text(int k, const char* v) { sqlite3_bind_text(st_, k, v, -1, SQLITE_STATIC); }
void Statement::bind_blob(int k, const void* data, std::size_t bytes) {
  sqlite3_bind_blob(st_, k, data, static_cast<int>(bytes), SQLITE_TRANSIENT);
}
void Statement::bind_null(int k) { sqlite3_bind_null(st_, k); }

bool Statement::row() { return sqlite3_step(st_) == SQLITE_ROW; }

void Statement::run(const std::string& what) {
  const int rc = sqlite3_step(st_);
  sqlite3_reset(st_);
  sqlite3_clear_bindings(st_);
  if (rc != SQLITE_DONE) throw std::runtime_error(what + ": " + sqlite3_errmsg(db_));
}

bool Statement::is_null(int c) const { return sqlite3_column_type(st_, c) == SQLITE_NULL; }
int Statement::integer(int c) const { return sqlite3_column_int(st_, c); }
long long Statement::int64(int c) const { return sqlite3_column_int64(st_, c); }
double Statement::real(int c) const { return is_null(c) ? std::nan("") : sqlite3_column_double(st_, c); }
std::string Statement::text(int c) const {
  const unsigned char* t = sqlite3_column_text(st_, c);
  return t ? reinterpret_cast<const char*>(t) : "";
}
std::string Statement::blob(int c) const {
  const char* b = static_cast<const char*>(sqlite3_column_blob(st_, c));
  return std::string(b ? b : "", b ? static_cast<size_t>(sqlite3_column_bytes(st_, c)) : 0);
}
int Statement::columns() const { return sqlite3_column_count(st_); }
std::string Statement::column_name(int c) const { return sqlite3_column_name(st_, c); }
int Statement::column_type(int c) const { return sqlite3_column_type(st_, c); }

int open_connection(const std::string& path, int flags, sqlite3** db) {
  const int rc = sqlite3_open_v2(path.c_str(), db, flags, nullptr);
  if (rc == SQLITE_OK) sqlite3_busy_timeout(*db, kBusyTimeoutMs);
  return rc;
}

Database::Database(const std::string& path, Mode mode, const std::string& failure, bool with_reason)
    : path_(path) {
  int flags = mode == Mode::read_only    ? SQLITE_OPEN_READONLY
              : mode == Mode::read_write ? SQLITE_OPEN_READWRITE | SQLITE_OPEN_FULLMUTEX
                                         : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX;
  flags |= SQLITE_OPEN_URI;  // "file:" URIs here and in ATTACH (merge attaches its inputs read-only)
  if (open_connection(path, flags, &db_) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "cannot open";
    sqlite3_close(db_);
    db_ = nullptr;
    throw InputError(path, with_reason ? failure + ": " + msg : failure);
  }
}

Database::~Database() { sqlite3_close(db_); }

void Database::exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw std::runtime_error("sqlite: " + msg);
  }
}

void Database::exec(const std::string& sql, const std::string& blame, const std::string& what) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw InputError(blame, what + ": " + msg);
  }
}

Statement Database::prepare(const std::string& sql) { return Statement(db_, sql); }

std::optional<Statement> Database::try_prepare(const std::string& sql) {
  try {
    return Statement(db_, sql);
  } catch (const std::runtime_error&) {
    return std::nullopt;
  }
}

std::string Database::error() const { return sqlite3_errmsg(db_); }

const char* episodes_table_sql() {
  return "CREATE TABLE IF NOT EXISTS episodes (config INTEGER NOT NULL, trial INTEGER NOT NULL,"
         " method INTEGER NOT NULL, format TEXT, data BLOB, PRIMARY KEY (config, trial, method))";
}

void create_episodes_table(Database& db) { db.exec(episodes_table_sql()); }

}  // namespace foresight::experiments::sqlite
