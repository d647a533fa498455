#include "experiments/results/integrity.hpp"

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <sqlite3.h>

#include "core/error.hpp"
#include "core/input.hpp"
#include "experiments/results/sqlite.hpp"

namespace foresight::experiments {

namespace {

struct Conn {
  sqlite3* db = nullptr;
  ~Conn() { sqlite3_close(db); }
};
struct Query {
  sqlite3_stmt* st = nullptr;
  ~Query() { sqlite3_finalize(st); }
};

// A failed call while reading a database made elsewhere: a generic error
// there ("unsupported file format", "malformed database schema", a type
// mismatch) is the file's, so it is an input error. So is running out of
// memory: SQLite refuses an allocation above its limit (2^31 bytes) when a
// damaged record claims that size, and reports it as SQLITE_NOMEM.
[[noreturn]] void read_failure(sqlite3* db, int rc, const std::string& path, const std::string& what) {
  const int primary = rc & 0xff;
  if (primary == SQLITE_NOMEM)
    throw InputError(path, "damaged or too large: SQLite ran out of memory reading it (" + what + ")");
  if (primary == SQLITE_ERROR || primary == SQLITE_SCHEMA || primary == SQLITE_FORMAT || primary == SQLITE_MISMATCH ||
      primary == SQLITE_RANGE || primary == SQLITE_CONSTRAINT || primary == SQLITE_TOOBIG)
    throw InputError(path, "damaged or unsupported: " + std::string(db ? sqlite3_errmsg(db) : sqlite3_errstr(rc)) +
                               " (" + what + ")");
  sqlite_failure(db, rc, path, what);
}

void open_read_only(Conn& c, const std::string& path) {
  const int rc = sqlite::open_connection(path, SQLITE_OPEN_READONLY, &c.db);
  if (rc != SQLITE_OK) read_failure(c.db, rc, path, "cannot open the results database");
}

// An integer that SQLite printed as text; anything else means a damaged table.
long long integer(const std::string& v, const std::string& path, const char* what) {
  try {
    size_t used = 0;
    const long long n = std::stoll(v, &used);
    if (used == v.size()) return n;
  } catch (const std::logic_error&) {
  }
  throw InputError(path, std::string("damaged: ") + what + " is not an integer ('" + v.substr(0, 40) + "')");
}

std::string text(sqlite3_stmt* st, int c) {
  const unsigned char* t = sqlite3_column_text(st, c);
  return t ? reinterpret_cast<const char*>(t) : "";
}

std::string key_text(sqlite3_stmt* st) {
  return "(config " + text(st, 0) + ", trial " + text(st, 1) + ", method " + text(st, 2) + ")";
}

bool has_table(sqlite3* db, const char* name) {
  Query q;
  if (sqlite3_prepare_v2(db, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?", -1, &q.st, nullptr) !=
      SQLITE_OK)
    return false;
  sqlite3_bind_text(q.st, 1, name, -1, SQLITE_STATIC);
  return sqlite3_step(q.st) == SQLITE_ROW;
}

}  // namespace

namespace {
void row_hash_function(sqlite3_context* ctx, int argc, sqlite3_value** argv) {
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a 64 offset basis
  auto byte = [&](unsigned char b) {
    h ^= b;
    h *= 1099511628211ULL;  // FNV prime
  };
  auto word = [&](std::uint64_t w) {
    for (int i = 0; i < 8; ++i) byte(static_cast<unsigned char>(w >> (8 * i)));
  };
  for (int i = 0; i < argc; ++i) {
    const int type = sqlite3_value_type(argv[i]);
    byte(static_cast<unsigned char>(type));
    if (type == SQLITE_INTEGER) {
      word(static_cast<std::uint64_t>(sqlite3_value_int64(argv[i])));
    } else if (type == SQLITE_FLOAT) {
      const double d = sqlite3_value_double(argv[i]);
      std::uint64_t bits = 0;
      std::memcpy(&bits, &d, sizeof bits);
      word(bits);
    } else if (type == SQLITE_TEXT || type == SQLITE_BLOB) {
      const auto* p = static_cast<const unsigned char*>(type == SQLITE_TEXT ? sqlite3_value_text(argv[i])
                                                                              : sqlite3_value_blob(argv[i]));
      const int n = sqlite3_value_bytes(argv[i]);
      word(static_cast<std::uint64_t>(n));
      for (int k = 0; k < n && p; ++k) byte(p[k]);
    }
  }
  sqlite3_result_int64(ctx, static_cast<sqlite3_int64>(h));
}
}  // namespace

void register_row_hash(sqlite3* db) {
  sqlite3_create_function(db, "foresight_row_hash", -1, SQLITE_UTF8 | SQLITE_DETERMINISTIC, nullptr,
                          row_hash_function, nullptr, nullptr);
}

std::string row_hash_sql(sqlite3* db, const std::string& table) {
  Query q;
  if (sqlite3_prepare_v2(db, ("PRAGMA table_info(" + table + ")").c_str(), -1, &q.st, nullptr) != SQLITE_OK)
    return "";
  std::string cols;
  bool found = false;
  while (sqlite3_step(q.st) == SQLITE_ROW) {
    const std::string name = text(q.st, 1);
    if (name == "row_hash") {
      found = true;
      break;
    }
    cols += (cols.empty() ? "" : ", ") + sqlite::quote_id(name);
  }
  return found && !cols.empty() ? "foresight_row_hash(" + cols + ")" : "";
}

void sqlite_failure(sqlite3* db, int rc, const std::string& path, const std::string& what) {
  const int primary = rc & 0xff;
  const std::string msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  const int err = db ? sqlite3_system_errno(db) : 0;
  if (primary == SQLITE_FULL || err == ENOSPC || err == EFBIG || err == EDQUOT)
    throw InputError(path, what + ": " + write_error_text(err == 0 ? ENOSPC : err));
  if (primary == SQLITE_CORRUPT || primary == SQLITE_NOTADB)
    throw InputError(path, "damaged: " + msg + " (" + what + ")");
  if (primary == SQLITE_BUSY || primary == SQLITE_LOCKED)
    throw InputError(path, "locked by another process (" + what + ")");
  if (primary == SQLITE_CANTOPEN || primary == SQLITE_PERM || primary == SQLITE_READONLY || primary == SQLITE_IOERR)
    throw InputError(path, what + ": " + msg);
  throw std::runtime_error(path + ": " + what + ": sqlite: " + msg);
}

bool is_empty_database(const std::string& path) {
  Conn c;
  if (sqlite::open_connection(path, SQLITE_OPEN_READONLY, &c.db) != SQLITE_OK) return false;
  Query q;
  if (sqlite3_prepare_v2(c.db, "SELECT COUNT(*) FROM sqlite_master", -1, &q.st, nullptr) != SQLITE_OK) return false;
  return sqlite3_step(q.st) == SQLITE_ROW && sqlite3_column_int64(q.st, 0) == 0;
}

long long count_result_rows(const std::string& path) {
  Conn c;
  if (sqlite::open_connection(path, SQLITE_OPEN_READONLY, &c.db) != SQLITE_OK) return 0;
  long long n = 0;
  for (const char* t : {"trials", "tracking_runs", "pedestrian_scores"}) {
    if (!has_table(c.db, t)) continue;
    Query q;
    if (sqlite3_prepare_v2(c.db, (std::string("SELECT COUNT(*) FROM ") + t).c_str(), -1, &q.st, nullptr) == SQLITE_OK &&
        sqlite3_step(q.st) == SQLITE_ROW)
      n += sqlite3_column_int64(q.st, 0);
  }
  return n;
}

// A database whose writer was killed can hold a write-ahead log whose index
// must be rebuilt before anyone reads it, which a read-only connection cannot
// do (SQLITE_READONLY_RECOVERY, "attempt to write a readonly database").
// Then one read-write open (never creating the file) runs SQLite's recovery:
// the content stays the committed transactions. A file we may not write is
// left alone, and the read that follows says what is wrong.
void recover_if_needed(const std::string& path) {
  {
    Conn probe;
    if (sqlite::open_connection(path, SQLITE_OPEN_READONLY, &probe.db) != SQLITE_OK) return;
    const int rc = sqlite3_exec(probe.db, "SELECT COUNT(*) FROM sqlite_master", nullptr, nullptr, nullptr);
    if ((rc & 0xff) != SQLITE_READONLY) return;
  }
  Conn writer;
  if (sqlite::open_connection(path, SQLITE_OPEN_READWRITE, &writer.db) != SQLITE_OK) return;
  (void)sqlite3_exec(writer.db, "SELECT COUNT(*) FROM sqlite_master", nullptr, nullptr, nullptr);
}

void check_integrity(const std::string& path) {
  recover_if_needed(path);
  Conn c;
  open_read_only(c, path);
  {
    Query q;
    int rc = sqlite3_prepare_v2(c.db, "PRAGMA quick_check(5)", -1, &q.st, nullptr);
    if ((rc & 0xff) == SQLITE_NOTADB)
      throw InputError(path, std::string("not a foresight results database (") + sqlite3_errmsg(c.db) + ")");
    if (rc != SQLITE_OK) read_failure(c.db, rc, path, "quick_check");
    std::string problems;
    while ((rc = sqlite3_step(q.st)) == SQLITE_ROW) {
      const std::string line = text(q.st, 0);
      if (line != "ok") problems += (problems.empty() ? "" : "; ") + line;
    }
    if (rc != SQLITE_DONE) read_failure(c.db, rc, path, "quick_check");
    if (!problems.empty()) throw InputError(path, "damaged: " + excerpt(problems, 200));
  }
  for (const char* t : {"experiment", "configs", "methods", "trials"})
    if (!has_table(c.db, t)) {
      if (std::string(t) == "experiment") return;  // not a results database: read_recorded_run says so
      throw InputError(path, std::string("damaged: the ") + t + " table is missing");
    }
  auto one = [&](const char* sql) {
    Query q;
    const int rc = sqlite3_prepare_v2(c.db, sql, -1, &q.st, nullptr);
    if (rc != SQLITE_OK) read_failure(c.db, rc, path, "reading the tables");
    const int s = sqlite3_step(q.st);
    if (s != SQLITE_ROW && s != SQLITE_DONE) read_failure(c.db, s, path, "reading the tables");
    std::vector<std::string> row;
    if (s == SQLITE_ROW)
      for (int k = 0; k < sqlite3_column_count(q.st); ++k) row.push_back(text(q.st, k));
    return row;
  };
  const auto dup = one("SELECT config, trial, method FROM trials GROUP BY config, trial, method HAVING COUNT(*) > 1 LIMIT 1");
  if (!dup.empty())
    throw InputError(path, "damaged: the trials table holds (config " + dup[0] + ", trial " + dup[1] + ", method " +
                               dup[2] + ") twice");
  const auto cfg = one("SELECT COUNT(*), COUNT(DISTINCT config), IFNULL(MIN(config), 0), IFNULL(MAX(config), -1) FROM configs");
  const auto met = one("SELECT COUNT(*), COUNT(DISTINCT method), IFNULL(MIN(method), 0), IFNULL(MAX(method), -1) FROM methods");
  if (cfg[0] != cfg[1] || cfg[2] != "0" || integer(cfg[3], path, "MAX(config)") + 1 != integer(cfg[0], path, "the configs count"))
    throw InputError(path, "damaged: the configs table is not numbered 0 .. n-1 (" + cfg[0] + " rows)");
  if (met[0] != met[1] || met[2] != "0" || integer(met[3], path, "MAX(method)") + 1 != integer(met[0], path, "the methods count"))
    throw InputError(path, "damaged: the methods table is not numbered 0 .. n-1 (" + met[0] + " rows)");
  const auto exp = one("SELECT COUNT(*), IFNULL(MAX(trials), 0) FROM experiment");
  if (exp[0] != "1") throw InputError(path, "damaged: the experiment table holds " + exp[0] + " rows, not 1");
  Query q;
  int rc = sqlite3_prepare_v2(c.db,
                              "SELECT config, trial, method FROM trials WHERE typeof(config) != 'integer' OR "
                              "typeof(trial) != 'integer' OR typeof(method) != 'integer' OR config < 0 OR config >= ? "
                              "OR trial < 0 OR trial >= ? OR method < 0 OR method >= ? LIMIT 1",
                              -1, &q.st, nullptr);
  if (rc != SQLITE_OK) read_failure(c.db, rc, path, "reading the trials");
  sqlite3_bind_int64(q.st, 1, integer(cfg[0], path, "the configs count"));
  sqlite3_bind_int64(q.st, 2, integer(exp[1], path, "the experiment's trials"));
  sqlite3_bind_int64(q.st, 3, integer(met[0], path, "the methods count"));
  rc = sqlite3_step(q.st);
  if (rc == SQLITE_ROW) throw InputError(path, "damaged: a row outside the experiment's plan " + key_text(q.st));
  if (rc != SQLITE_DONE) read_failure(c.db, rc, path, "reading the trials");
  // Every value as written: each result row's row_hash (schema 3 on; older databases have none).
  register_row_hash(c.db);
  for (const auto& [table, key] : {std::pair<const char*, const char*>{"trials", "config, trial, method"},
                                   {"tracking_runs", "scenario, filter, run"},
                                   {"pedestrian_scores", "scene, filter"}}) {
    if (!has_table(c.db, table)) continue;
    const std::string hash = row_hash_sql(c.db, table);
    if (hash.empty()) continue;
    Query h;
    rc = sqlite3_prepare_v2(c.db,
                            (std::string("SELECT ") + key + " FROM " + table + " WHERE row_hash IS NOT " + hash +
                             " LIMIT 1")
                                .c_str(),
                            -1, &h.st, nullptr);
    if (rc != SQLITE_OK) read_failure(c.db, rc, path, std::string("checking the ") + table);
    rc = sqlite3_step(h.st);
    if (rc == SQLITE_ROW) {
      std::string where;
      for (int k = 0; k < sqlite3_column_count(h.st); ++k)
        where += (k ? ", " : "(") + std::string(sqlite3_column_name(h.st, k)) + " " + excerpt(text(h.st, k), 20);
      throw InputError(path, std::string("damaged: a row of ") + table + " changed since it was written " + where +
                                 "): its values do not match its row_hash");
    }
    if (rc != SQLITE_DONE) read_failure(c.db, rc, path, std::string("checking the ") + table);
  }
}

void check_versions(const std::string& path) {
  Conn c;
  open_read_only(c, path);
  int schema = 1, seeding = 1;
  Query q;
  if (sqlite3_prepare_v2(c.db, "SELECT schema_version, seeding_version FROM experiment WHERE id = 1", -1, &q.st,
                         nullptr) == SQLITE_OK &&
      sqlite3_step(q.st) == SQLITE_ROW) {
    schema = sqlite3_column_int(q.st, 0);
    seeding = sqlite3_column_int(q.st, 1);
  }
  if (schema != kSchemaVersion)
    throw InputError(path, "made under schema version " + std::to_string(schema) + ", this foresight uses " +
                               std::to_string(kSchemaVersion) + ": run the experiment again (--force)");
  if (seeding != kSeedingVersion)
    throw InputError(path, "made under seeding scheme " + std::to_string(seeding) + ", this foresight uses " +
                               std::to_string(kSeedingVersion) + ": its trials are other worlds; run again (--force)");
}

}  // namespace foresight::experiments
