// Integrity before trust (docs/reliability.md): what a results database must
// pass before summary, report, export, merge or run --resume read it.
//
//   check_integrity: PRAGMA quick_check (a damaged page, a broken b-tree);
//     the tables foresight wrote are there; no (config, trial, method) key of
//     the trials table twice (a copied table loses its primary key); no row
//     outside the experiment's plan (the configs and methods tables, the
//     experiment's trials). A failure is InputError(path, "damaged: ...").
//     Every row of the result tables (trials, tracking_runs,
//     pedestrian_scores) carries row_hash, a 64-bit FNV-1a hash of its
//     values (row_hash_sql), so a value changed after it was written (by
//     hand, by a tool, by a bit flip that quick_check cannot see) is found:
//     "damaged: the row (config 3, trial 7, method 1) changed since it was
//     written (its row_hash)".
//   check_versions: the experiment row records the schema version and the
//     seeding scheme the database was made under; --resume and merge refuse
//     a database made under others (its rows would not be comparable: a
//     trial's seed, and so its world, depends on the seeding scheme).
//   sqlite_failure: the one-line error of a failed SQLite call, an
//     InputError for what is the input's or the environment's fault (a full
//     disk, a damaged or locked file), else std::runtime_error.
#pragma once

#include <string>

struct sqlite3;

namespace foresight::experiments {

/// Version of the results schema (the tables of recorder.hpp). 1: before
/// the versions were recorded; 2: experiment.schema_version and
/// experiment.seeding_version; 3: row_hash in every result row, the
/// plugins table.
inline constexpr int kSchemaVersion = 3;
/// Version of the seeding scheme (trial.cpp's derive_seed keys). 1: seeds
/// keyed by a configuration's place; 2: by its content (world_key).
inline constexpr int kSeedingVersion = 2;

/// Throws InputError(path, "damaged: ...") unless the database passes.
void check_integrity(const std::string& path);

/// Throws InputError(path, "made under schema version V, this foresight
/// uses W ...") (or seeding scheme) unless both match the program's.
void check_versions(const std::string& path);

/// True when `path` is a file that SQLite opens and that holds no table at
/// all (a run killed between creating the file and its first transaction).
bool is_empty_database(const std::string& path);

/// Rows of the trials, tracking_runs and pedestrian_scores tables together;
/// 0 when the database cannot be read.
long long count_result_rows(const std::string& path);

/// Registers foresight_row_hash(v1, v2, ...) on a connection: FNV-1a (64
/// bits) over each value's type and bytes (integers as 8 little-endian
/// bytes, reals as their IEEE-754 bits, text and blobs with their length),
/// as a signed integer. Deterministic, so SQLite may use it anywhere.
void register_row_hash(sqlite3* db);

/// "foresight_row_hash(c1, c2, ...)" over the columns of `table` that come
/// before its row_hash column (in schema order: a column added by a later
/// version, after row_hash, is not covered); "" when it has none.
std::string row_hash_sql(sqlite3* db, const std::string& table);

/// Throws the error of SQLite call result `rc` on `db` (file `path`), `what`
/// saying what was being done.
[[noreturn]] void sqlite_failure(sqlite3* db, int rc, const std::string& path, const std::string& what);

}  // namespace foresight::experiments
