// Results nobody can corrupt (docs/reliability.md): one writer per results
// database, integrity checks before every read, no SQL from input files,
// bounded input, outputs that do not surprise. Each test starts the real
// program, several at once where the case is about concurrency.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include <boost/random/mersenne_twister.hpp>
#include <boost/random/uniform_int_distribution.hpp>
#include <sqlite3.h>
#include <zlib.h>

#include "cli.hpp"
#include "core/lock.hpp"
#include "experiments/results/recorder.hpp"

using namespace foresight::testing;
using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

namespace {

const std::string kTiny = source("tests/experiments/data/tiny.json");

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

// `foresight ARGS` started in the background (through sh, which execs it:
// the pid is foresight's); stdout and stderr to scratch/TAG.out, TAG.err.
pid_t spawn(const std::string& args, const fs::path& scratch, const std::string& tag,
            const std::string& prefix = "") {
  const std::string cmd = prefix + "exec '" + std::string(FORESIGHT_BINARY) + "' " + args + " </dev/null >" +
                          q(scratch / (tag + ".out")) + " 2>" + q(scratch / (tag + ".err"));
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

// The exit status of `pid`, or -signal.
int wait_for(pid_t pid) {
  int st = 0;
  if (::waitpid(pid, &st, 0) != pid) return -1000;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
}

// Waits (at most 60 s) until `pred` holds; false on time-out.
bool wait_until(const std::function<bool()>& pred) {
  for (int i = 0; i < 6000; ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// Runs SQL on a database (the test's own hand, as an attacker's would be).
void sql(const fs::path& db, const std::string& text) {
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(h, text.c_str(), nullptr, nullptr, &err);
  const std::string msg = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(h);
  ASSERT_EQ(rc, SQLITE_OK) << msg << " in " << text;
}

long long count(const fs::path& db, const std::string& query) {
  sqlite3* h = nullptr;
  sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* st = nullptr;
  long long n = -1;
  if (sqlite3_prepare_v2(h, query.c_str(), -1, &st, nullptr) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW)
    n = sqlite3_column_int64(st, 0);
  sqlite3_finalize(st);
  sqlite3_close(h);
  return n;
}

// A finished run of tiny.json (24 rows; `extra` more options) in dir/NAME.
fs::path finished_run(const fs::path& dir, const std::string& name, const std::string& extra = "") {
  const fs::path out = dir / name;
  const auto r = run_cli("run " + q(kTiny) + " --out " + q(out) + " -q " + extra, dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return out;
}

// A long run (tiny.json with many trials, one job) started in the background.
pid_t slow_run(const fs::path& out, const fs::path& scratch, const std::string& tag, const std::string& extra = "") {
  return spawn("run " + q(kTiny) + " --trials 4000 --jobs 1 -q --out " + q(out) + " " + extra, scratch, tag);
}

void expect_one_line(const std::string& err) {
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_EQ(err.rfind("foresight: ", 0), 0u) << err;
}

std::vector<std::string> leftovers(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.find(".tmp") != std::string::npos) out.push_back(e.path().string());
  }
  return out;
}

// ---- One writer per results database -------------------------------------

TEST(OneWriter, SecondRunForceOrResumeExitsTwoNamingTheHolder) {
  const auto dir = fresh_dir("one-writer");
  const fs::path out = dir / "out", db = out / "results.db";
  const pid_t first = slow_run(out, dir, "first");
  ASSERT_TRUE(wait_until([&] { return foresight::WriterLock::holder(db.string()).has_value(); }))
      << "the first run never took its lock";
  for (const char* how : {"--force", "--resume"}) {
    const auto r = run_cli("run " + q(kTiny) + " --trials 4000 -q --out " + q(out) + " " + how, dir);
    EXPECT_EQ(r.status, 2) << how << ": " << r.err;
    expect_one_line(r.err);
    EXPECT_THAT(r.err, HasSubstr("results.db: is being written by another foresight process (pid " +
                                 std::to_string(first) + ","));
  }
  ::kill(first, SIGKILL);
  EXPECT_EQ(wait_for(first), -SIGKILL);
  // The lock went with the process: the next writer takes it.
  const auto r = run_cli("run " + q(kTiny) + " -q --out " + q(out) + " --force", dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM trials"), 24);
}

TEST(OneWriter, MergeRefusesAShardStillBeingWritten) {
  const auto dir = fresh_dir("merge-writing");
  const fs::path b = dir / "b", db = b / "results.db";
  const pid_t writer = slow_run(b, dir, "writer", "--shard 2/2");
  ASSERT_TRUE(wait_until([&] { return foresight::WriterLock::holder(db.string()).has_value(); }));
  // The writer takes its lock before it writes the schema; a shard killed in
  // between is no results database at all, which the merge below would
  // rightly refuse. Wait for the schema (a loaded machine can take a while).
  ASSERT_TRUE(wait_until(
      [&] { return count(db, "SELECT COUNT(*) FROM sqlite_master WHERE name = 'experiment'") == 1; }));
  const auto r = run_cli("merge " + q(dir / "m.db") + " " + q(db) + " --partial", dir);
  EXPECT_EQ(r.status, 2) << r.err;
  expect_one_line(r.err);
  EXPECT_THAT(r.err, HasSubstr("b/results.db: is being written by another foresight process (pid " +
                               std::to_string(writer) + ","));
  EXPECT_FALSE(fs::exists(dir / "m.db"));
  ::kill(writer, SIGKILL);
  wait_for(writer);
  // Once the writer is gone the same (partial) shard merges with --partial.
  const auto after = run_cli("merge " + q(dir / "m.db") + " " + q(db) + " --partial", dir);
  EXPECT_EQ(after.status, 0) << after.err;
}

TEST(OneWriter, MergeRefusesAnIncompleteShardUnlessPartial) {
  const auto dir = fresh_dir("merge-partial");
  const fs::path a = finished_run(dir, "a", "--shard 1/2"), b = finished_run(dir, "b", "--shard 2/2");
  sql(b / "results.db", "DELETE FROM trials WHERE config = 1 AND trial = 3");
  const std::string files = q(dir / "m.db") + " " + q(a / "results.db") + " " + q(b / "results.db");
  auto r = run_cli("merge " + files, dir);
  EXPECT_EQ(r.status, 2) << r.err;
  expect_one_line(r.err);
  EXPECT_THAT(r.err, HasSubstr("b/results.db: incomplete: 9 of 12 rows of shard 2/2"));
  EXPECT_THAT(r.err, HasSubstr("--partial"));
  EXPECT_FALSE(fs::exists(dir / "m.db"));
  r = run_cli("merge " + files + " --partial", dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(count(dir / "m.db", "SELECT COUNT(*) FROM trials"), 21);
}

// ---- Integrity before trust ----------------------------------------------

// Overwrites page `page` (1-based, 4096 bytes) of `db` with seeded random bytes.
void scribble(const fs::path& db, long page) {
  boost::random::mt19937 rng(42);
  boost::random::uniform_int_distribution<int> byte(0, 255);
  std::string junk(4096, '\0');
  for (char& c : junk) c = static_cast<char>(byte(rng));
  std::fstream f(db, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp((page - 1) * 4096);
  f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
}

TEST(Integrity, ADamagedPageIsRefusedBySummaryExportResumeAndMerge) {
  const auto dir = fresh_dir("damaged-page");
  const fs::path out = finished_run(dir, "out", "--trials 60"), db = out / "results.db";
  ASSERT_EQ(count(db, "PRAGMA page_size"), 4096);
  const long pages = count(db, "PRAGMA page_count");
  ASSERT_GE(pages, 6);
  scribble(db, pages - 1);  // a leaf page of the trials table
  for (const std::string& cmd :
       {"summary " + q(out), "export " + q(out) + " --csv " + q(dir / "x.csv"),
        "run " + q(kTiny) + " --trials 60 -q --resume --out " + q(out), "merge " + q(dir / "m.db") + " " + q(db),
        "report " + q(out)}) {
    const auto r = run_cli(cmd, dir);
    EXPECT_EQ(r.status, 2) << cmd << "\n" << r.err;
    expect_one_line(r.err);
    EXPECT_THAT(r.err, HasSubstr("results.db: damaged:")) << cmd;
  }
  EXPECT_FALSE(fs::exists(dir / "x.csv"));
  EXPECT_FALSE(fs::exists(dir / "m.db"));
}

TEST(Integrity, DuplicatedRowsAndRowsOutsideThePlanAreRefused) {
  const auto dir = fresh_dir("duplicated-rows");
  const fs::path out = finished_run(dir, "out"), db = out / "results.db";
  // The primary key dropped, one row twice.
  sql(db, "CREATE TABLE t2 AS SELECT * FROM trials; INSERT INTO t2 SELECT * FROM trials WHERE config = 0 AND "
          "trial = 0 AND method = 0; DROP TABLE trials; ALTER TABLE t2 RENAME TO trials;");
  auto r = run_cli("summary " + q(out), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  expect_one_line(r.err);
  EXPECT_THAT(r.err, HasSubstr("results.db: damaged: the trials table holds (config 0, trial 0, method 0) twice"));
  r = run_cli("export " + q(out) + " --csv " + q(dir / "x.csv"), dir);
  EXPECT_EQ(r.status, 2) << r.err;

  const fs::path out2 = finished_run(dir, "out2"), db2 = out2 / "results.db";
  sql(db2, "UPDATE trials SET trial = 99 WHERE config = 1 AND trial = 3 AND method = 2");
  r = run_cli("summary " + q(out2), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("results.db: damaged: a row outside the experiment's plan (config 1, trial 99, method 2)"));
}

TEST(Integrity, AValueChangedAfterItWasWrittenIsFound) {
  const auto dir = fresh_dir("row-hash");
  const fs::path out = finished_run(dir, "out"), db = out / "results.db";
  // Every row carries its hash; a summary of the untouched run passes.
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM trials WHERE row_hash IS NULL"), 0);
  ASSERT_EQ(run_cli("summary " + q(out), dir).status, 0);
  // One value changed as a tool or a hand would (the page stays valid: quick_check passes).
  sql(db, "UPDATE trials SET path_length = path_length + 1 WHERE config = 1 AND trial = 2 AND method = 0");
  for (const std::string& cmd : {"summary " + q(out), "export " + q(out) + " --csv " + q(dir / "x.csv"),
                                 "merge " + q(dir / "m.db") + " " + q(db), "report " + q(out)}) {
    const auto r = run_cli(cmd, dir);
    EXPECT_EQ(r.status, 2) << cmd << "\n" << r.err;
    expect_one_line(r.err);
    EXPECT_THAT(r.err, HasSubstr("results.db: damaged: a row of trials changed since it was written (config 1, trial 2, "
                                 "method 0): its values do not match its row_hash"))
        << cmd;
  }
  // A NULL hash (a row inserted by hand) is found too.
  const fs::path out2 = finished_run(dir, "out2"), db2 = out2 / "results.db";
  sql(db2, "UPDATE trials SET row_hash = NULL WHERE config = 0 AND trial = 1 AND method = 1");
  const auto r = run_cli("summary " + q(out2), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("changed since it was written (config 0, trial 1, method 1)"));
}

TEST(Integrity, ResumeAndMergeRefuseAnotherSchemaOrSeedingScheme) {
  const auto dir = fresh_dir("versions");
  const fs::path out = finished_run(dir, "out", "--shard 1/2"), db = out / "results.db";
  EXPECT_EQ(count(db, "SELECT schema_version FROM experiment"), 3);
  EXPECT_EQ(count(db, "SELECT seeding_version FROM experiment"), 2);
  sql(db, "UPDATE experiment SET seeding_version = 1");
  auto r = run_cli("run " + q(kTiny) + " -q --shard 1/2 --resume --out " + q(out), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  expect_one_line(r.err);
  EXPECT_THAT(r.err, HasSubstr("results.db: made under seeding scheme 1, this foresight uses 2"));
  r = run_cli("merge " + q(dir / "m.db") + " " + q(db), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("made under seeding scheme 1"));
  // A database from before the versions were recorded.
  sql(db, "ALTER TABLE experiment DROP COLUMN seeding_version; ALTER TABLE experiment DROP COLUMN schema_version");
  r = run_cli("run " + q(kTiny) + " -q --shard 1/2 --resume --out " + q(out), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("results.db: made under schema version 1, this foresight uses 3"));
}

// ---- No SQL from input files ----------------------------------------------

TEST(NoSqlFromInput, MergeDoesNotRunAnInputsSchemaText) {
  const auto dir = fresh_dir("merge-injection");
  const fs::path out = finished_run(dir, "out"), db = out / "results.db";
  const fs::path owned = dir / "owned.db";
  sql(db, "CREATE TABLE extra (x); PRAGMA writable_schema = ON; UPDATE sqlite_master SET sql = "
          "'CREATE TABLE extra (x); ATTACH ''" + owned.string() + "'' AS p; CREATE TABLE p.owned (x)' "
          "WHERE name = 'extra'; PRAGMA writable_schema = OFF;");
  const auto r = run_cli("merge " + q(dir / "m.db") + " " + q(db), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(fs::exists(owned)) << "merge ran SQL from the input";
  // The unknown table is copied by name: its own definition, none of the input's text.
  EXPECT_EQ(count(dir / "m.db", "SELECT COUNT(*) FROM sqlite_master WHERE name = 'extra'"), 1);
  EXPECT_EQ(count(dir / "m.db", "SELECT COUNT(*) FROM sqlite_master WHERE sql LIKE '%ATTACH%'"), 0);
}

TEST(NoSqlFromInput, MergeMakesItsTablesFromItsOwnSchema) {
  const auto dir = fresh_dir("merge-schema");
  const fs::path out = finished_run(dir, "out"), db = out / "results.db";
  // A column default smuggled into the input's trials table does not reach the output.
  sql(db, "PRAGMA writable_schema = ON; UPDATE sqlite_master SET sql = replace(sql, 'failure TEXT', "
          "'failure TEXT DEFAULT ''x''') WHERE name = 'trials'; PRAGMA writable_schema = OFF;");
  const auto r = run_cli("merge " + q(dir / "m.db") + " " + q(db) + " --partial", dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(count(dir / "m.db", "SELECT COUNT(*) FROM sqlite_master WHERE sql LIKE '%DEFAULT%'"), 0);
  EXPECT_EQ(count(dir / "m.db", "SELECT COUNT(*) FROM trials"), 24);
}

// ---- Outputs that do not surprise -----------------------------------------

TEST(Outputs, ExportRefusesFifoAndSymlinkTargetsUnlessForced) {
  const auto dir = fresh_dir("export-targets");
  const fs::path out = finished_run(dir, "out");
  const fs::path fifo = dir / "fifo", link = dir / "link", target = dir / "target.csv";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  { std::ofstream(target) << "keep"; }
  fs::create_symlink(target, link);
  auto r = run_cli("export " + q(out) + " --csv " + q(fifo), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  expect_one_line(r.err);
  EXPECT_THAT(r.err, HasSubstr("fifo: is a FIFO; pass --force to write to it"));
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
  r = run_cli("export " + q(out) + " --csv " + q(link), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("link: is a symbolic link; pass --force to write to it"));
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(slurp(target), "keep");
  r = run_cli("export " + q(out) + " --csv " + q(link) + " --force", dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(link));  // written through, not replaced
  EXPECT_THAT(slurp(target), HasSubstr("config,config_label,"));
  r = run_cli("export " + q(out) + " --csv /dev/stdout --force", dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("config,config_label,"));
}

TEST(Outputs, RunKilledEarlyLeavesADatabaseThatResumeAccepts) {
  const auto dir = fresh_dir("killed-early");
  for (int delay_ms : {0, 5, 10, 20, 40, 80, 120}) {
    const fs::path out = dir / ("out" + std::to_string(delay_ms));
    const pid_t p = spawn("run " + q(kTiny) + " -q --jobs 1 --out " + q(out), dir, "early");
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    ::kill(p, SIGKILL);
    wait_for(p);
    const auto r = run_cli("run " + q(kTiny) + " -q --resume --out " + q(out), dir);
    EXPECT_EQ(r.status, 0) << "killed after " << delay_ms << " ms: " << r.err;
    EXPECT_EQ(count(out / "results.db", "SELECT COUNT(*) FROM trials"), 24) << delay_ms;
  }
  // An empty file, as a kill between open and the first write leaves.
  const fs::path out = dir / "empty";
  fs::create_directories(out);
  { std::ofstream(out / "results.db"); }
  const auto r = run_cli("run " + q(kTiny) + " -q --resume --out " + q(out), dir);
  EXPECT_EQ(r.status, 0) << r.err;
}

// A reader looking at a run's database (sqlite3, `foresight status`) can hold
// a lock the writer needs: here a read transaction on the new file before it
// is in WAL mode, as a reader polling a run that just started does. The
// recorder waits for it (sqlite::kBusyTimeoutMs) instead of ending the run
// with "locked by another process".
TEST(Outputs, AReaderHoldingALockDelaysTheRecorderButDoesNotStopIt) {
  const auto dir = fresh_dir("reader-lock");
  const fs::path db = dir / "results.db";
  { std::ofstream made(db); }  // the file the recorder's open has just made
  sqlite3* reader = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &reader, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(reader, "BEGIN; SELECT COUNT(*) FROM sqlite_master;", nullptr, nullptr, nullptr), SQLITE_OK);
  std::chrono::steady_clock::time_point released;
  std::thread release([reader, &released] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    released = std::chrono::steady_clock::now();  // before the lock goes: nothing can be written earlier
    sqlite3_exec(reader, "COMMIT", nullptr, nullptr, nullptr);
  });
  foresight::experiments::RecordHeader header;
  header.name = "reader-lock";
  header.configs.push_back({0, "default", foresight::json::object(), foresight::json::object()});
  header.methods = {"astar"};
  header.set_digest();
  std::string error;
  try {
    foresight::experiments::Recorder rec(db.string(), header, "test");
    foresight::experiments::TrialResult row;
    row.success = true;
    rec.add(row);
  } catch (const std::exception& e) {
    error = e.what();
  }
  const auto stored = std::chrono::steady_clock::now();
  release.join();
  sqlite3_close(reader);
  EXPECT_EQ(error, "");
  EXPECT_GT(stored, released);  // it waited for the reader
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM trials"), 1);
}

TEST(Outputs, SigtermDuringMergeLeavesNoTemporaryFile) {
  const auto dir = fresh_dir("merge-sigterm");
  const fs::path out = finished_run(dir, "out", "--trials 100 --record 100");
  for (int delay_ms : {20, 60, 120, 250}) {
    const fs::path m = dir / ("m" + std::to_string(delay_ms) + ".db");
    const pid_t p = spawn("merge " + q(m) + " " + q(out / "results.db"), dir, "merge");
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    ::kill(p, SIGTERM);
    const int status = wait_for(p);
    EXPECT_TRUE(status == 0 || status == -SIGTERM || status == 128 + SIGTERM) << status;
    EXPECT_THAT(leftovers(dir), ::testing::IsEmpty()) << "after " << delay_ms << " ms";
  }
}

TEST(Outputs, FullDiskIsOneLineAndLeavesNothing) {
  // RLIMIT_FSIZE stands in for a full disk: writes beyond it fail with EFBIG
  // (SIGXFSZ ignored), as they fail with ENOSPC on a full file system.
  const auto dir = fresh_dir("full-disk");
  const fs::path out = dir / "out";
  const pid_t p = spawn("run " + q(kTiny) + " -q --out " + q(out), dir, "run", "trap '' XFSZ; ulimit -f 16; ");
  EXPECT_EQ(wait_for(p), 2);
  const std::string err = slurp(dir / "run.err");
  expect_one_line(err);
  EXPECT_THAT(err, HasSubstr("disk full or file too large"));
  EXPECT_FALSE(fs::exists(out / "results.db"));
  EXPECT_THAT(leftovers(dir), ::testing::IsEmpty());

  const fs::path good = finished_run(dir, "good", "--trials 40");
  const pid_t e = spawn("export " + q(good) + " --csv " + q(dir / "x.csv"), dir, "export", "trap '' XFSZ; ulimit -f 8; ");
  EXPECT_EQ(wait_for(e), 2);
  EXPECT_THAT(slurp(dir / "export.err"), HasSubstr("disk full or file too large"));
  EXPECT_FALSE(fs::exists(dir / "x.csv"));
  EXPECT_THAT(leftovers(dir), ::testing::IsEmpty());
}

TEST(Outputs, ThreadsTheSystemRefusesFallBackWithOneWarning) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "an address-space limit and AddressSanitizer's shadow memory exclude each other";
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  GTEST_SKIP() << "an address-space limit and AddressSanitizer's shadow memory exclude each other";
#endif
#endif
  // 1000 threads of 8 MiB stacks do not fit in 3 GiB of address space.
  const auto dir = fresh_dir("threads");
  const fs::path out = dir / "out";
  const pid_t p = spawn("run " + q(kTiny) + " -q --jobs 1000 --out " + q(out), dir, "run", "ulimit -v 3000000; ");
  EXPECT_EQ(wait_for(p), 0) << slurp(dir / "run.err");
  const std::string err = slurp(dir / "run.err");
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_THAT(err, HasSubstr("warning: --jobs 1000: the system gave"));
  EXPECT_EQ(count(out / "results.db", "SELECT COUNT(*) FROM trials"), 24);
}

// ---- Bounded input ---------------------------------------------------------

TEST(BoundedInput, DeepJsonInExperimentsAndSummariesExitsTwo) {
  const auto dir = fresh_dir("deep-json");
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  for (const char* where : {"description", "name", "frobnicate"}) {
    std::string text = slurp(kTiny);
    text.replace(text.find('{'), 1, "{\"" + std::string(where) + "\": " + deep + ",");
    { std::ofstream(dir / "deep.json") << text; }
    const auto r = run_cli("validate " + q(dir / "deep.json"), dir);
    EXPECT_EQ(r.status, 2) << where << ": " << r.err;
    expect_one_line(r.err);
    EXPECT_THAT(r.err, HasSubstr("deep.json:1:"));
    EXPECT_THAT(r.err, HasSubstr("JSON nested deeper than 64 levels"));
  }
  const fs::path out = finished_run(dir, "out");
  { std::ofstream(out / "summary.json") << "{\"groups\": [], \"x\": " + deep + "}"; }
  const auto r = run_cli("report " + q(out), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("summary.json:1:"));
  fs::remove(out / "summary.json");
  fs::create_directory(out / "summary.json");
  const auto d = run_cli("report " + q(out), dir);
  EXPECT_EQ(d.status, 2) << d.err;
  EXPECT_THAT(d.err, HasSubstr("summary.json: is a directory, not a regular file"));
}

TEST(BoundedInput, FifoInputsDoNotHang) {
  const auto dir = fresh_dir("fifo-inputs");
  ASSERT_EQ(::mkfifo((dir / "exp.json").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo((dir / "m.map").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo((dir / "m.csv").c_str(), 0600), 0);
  for (const std::string& cmd : {"validate " + q(dir / "exp.json"), "plan --map " + q(dir / "m.map") + " --start 0,0 --goal 1,1",
                                 "track --estimator ukf --measurements " + q(dir / "m.csv")}) {
    const pid_t p = spawn(cmd, dir, "fifo");
    int status = -1;
    for (int i = 0; i < 1000 && status == -1; ++i) {  // 10 s
      int st = 0;
      if (::waitpid(p, &st, WNOHANG) == p) status = WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
      else std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (status == -1) {
      ::kill(p, SIGKILL);
      wait_for(p);
    }
    EXPECT_EQ(status, 2) << cmd;
    EXPECT_THAT(slurp(dir / "fifo.err"), HasSubstr("is a FIFO, not a regular file")) << cmd;
  }
}

TEST(BoundedInput, EpisodeBombIsRefusedByReport) {
  const auto dir = fresh_dir("episode-bomb");
  const fs::path out = finished_run(dir, "out", "--record 1"), db = out / "results.db";
  // 128 MiB of spaces deflate to about 0.5 MB.
  const std::string zeros(std::size_t{128} << 20, ' ');
  uLongf n = compressBound(static_cast<uLong>(zeros.size()));
  std::string blob(n, '\0');
  ASSERT_EQ(compress2(reinterpret_cast<Bytef*>(blob.data()), &n, reinterpret_cast<const Bytef*>(zeros.data()),
                      static_cast<uLong>(zeros.size()), 1), Z_OK);
  blob.resize(n);
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(h, "UPDATE episodes SET data = ? WHERE config = 0 AND trial = 0 AND method = 0", -1, &st, nullptr);
  sqlite3_bind_blob(st, 1, blob.data(), static_cast<int>(blob.size()), SQLITE_STATIC);
  ASSERT_EQ(sqlite3_step(st), SQLITE_DONE);
  sqlite3_finalize(st);
  sqlite3_close(h);
  const auto r = run_cli("report " + q(out), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  expect_one_line(r.err);
  EXPECT_THAT(r.err, HasSubstr("episode (config 0, trial 0, method 0): decompresses to more than 67108864 bytes"));
}

TEST(BoundedInput, ScenarioMapOutsideItsFolderIsNotEchoed) {
  const auto dir = fresh_dir("scen-escape");
  { std::ofstream(dir / "x.scen") << "version 1\n0\t../../../../../../../../etc/passwd\t4\t4\t0\t0\t1\t1\t1\n"; }
  const auto r = run_cli("scen " + q(dir / "x.scen"), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  expect_one_line(r.err);
  EXPECT_THAT(r.err, Not(HasSubstr("root:")));
}

TEST(BoundedInput, OutEmptyNamesTheOption) {
  const auto dir = fresh_dir("out-empty");
  const auto r = run_cli("run " + q(kTiny) + " --out ''", dir);
  EXPECT_EQ(r.status, 2) << r.err;
  expect_one_line(r.err);
  EXPECT_THAT(r.err, HasSubstr("--out: an empty path"));
}

TEST(BoundedInput, CsvWithAByteOrderMarkIsRead) {
  const auto dir = fresh_dir("csv-bom");
  { std::ofstream(dir / "m.csv") << "\xef\xbb\xbft,id,x,y\n0,a,1,2\n1,a,2,3\n2,a,3,4\n"; }
  const auto r = run_cli("track --estimator kf --measurements " + q(dir / "m.csv"), dir);
  EXPECT_EQ(r.status, 0) << r.err;
}

TEST(BoundedInput, ManyIdsWithThePfAreRefusedAgainstTheMemoryBudget) {
  const auto dir = fresh_dir("many-ids");
  {
    std::ofstream f(dir / "m.csv");
    f << "t,id,x,y\n";
    for (int i = 0; i < 200000; ++i) f << "0," << i << ",1,2\n";
  }
  const auto r = run_cli("track --estimator pf --measurements " + q(dir / "m.csv"), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  expect_one_line(r.err);
  EXPECT_THAT(r.err, HasSubstr("memory budget"));
}

TEST(BoundedInput, SparseHugeMapIsRefusedBeforeReading) {
  const auto dir = fresh_dir("sparse-map");
  {
    std::ofstream f(dir / "huge.map");
    f << "type octile\nheight 4\nwidth 4\nmap\n";
  }
  fs::resize_file(dir / "huge.map", std::uintmax_t{4} << 30);  // 4 GiB, sparse
  const auto r = run_cli("plan --map " + q(dir / "huge.map") + " --start 0,0 --goal 1,1", dir);
  EXPECT_EQ(r.status, 2) << r.err;
  expect_one_line(r.err);
  EXPECT_THAT(r.err, HasSubstr("huge.map: the file has 4294967296 bytes, more than the limit of 67108864"));
}

TEST(Integrity, ADroppedTableIsNamed) {
  const auto dir = fresh_dir("dropped-table");
  const fs::path out = finished_run(dir, "out");
  sql(out / "results.db", "DROP TABLE configs");
  const auto r = run_cli("export " + q(out) + " --csv " + q(dir / "x.csv"), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  expect_one_line(r.err);
  EXPECT_THAT(r.err, HasSubstr("results.db: damaged: the configs table is missing"));
}

TEST(BoundedInput, MalformedRecordedEpisodeIsBadInputForRender) {
  const auto dir = fresh_dir("bad-episode");
  const fs::path out = finished_run(dir, "out", "--record 1"), db = out / "results.db";
  const std::string text = "{\"width\": \"wide\", \"ticks\": []}";
  uLongf n = compressBound(static_cast<uLong>(text.size()));
  std::string blob(n, '\0');
  ASSERT_EQ(compress2(reinterpret_cast<Bytef*>(blob.data()), &n, reinterpret_cast<const Bytef*>(text.data()),
                      static_cast<uLong>(text.size()), 1), Z_OK);
  blob.resize(n);
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(h, "UPDATE episodes SET data = ? WHERE config = 0 AND trial = 0", -1, &st, nullptr);
  sqlite3_bind_blob(st, 1, blob.data(), static_cast<int>(blob.size()), SQLITE_STATIC);
  ASSERT_EQ(sqlite3_step(st), SQLITE_DONE);
  sqlite3_finalize(st);
  sqlite3_close(h);
  const auto r = run_cli("render " + q(out) + " --trial 0 --out " + q(dir / "f.svg"), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  expect_one_line(r.err);
  EXPECT_THAT(r.err, HasSubstr("episode (config 0, trial 0, method 0): the episode's 'width' is not a grid side"));
  EXPECT_FALSE(fs::exists(dir / "f.svg"));
}

TEST(Escaping, ACommentOpenerInALabelCannotBreakTheReportsScript) {
  const auto dir = fresh_dir("script-label");
  const fs::path out = finished_run(dir, "out", "--record 1 --set '/methods/2/label=<!--<script>|x'");
  const auto r = run_cli("report " + q(out), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string html = slurp(out / "report.html");
  const std::string open = "<script type=\"application/json\" id=\"episodes\">";
  const size_t a = html.find(open);
  ASSERT_NE(a, std::string::npos);
  const size_t b = html.find("</script>", a);
  ASSERT_NE(b, std::string::npos);
  const std::string data = html.substr(a + open.size(), b - a - open.size());
  EXPECT_EQ(data.find('<'), std::string::npos) << "a '<' inside the inline JSON";
  EXPECT_THAT(data, HasSubstr("\\u003c!--\\u003cscript\\u003e|x"));
  // The summary's Markdown table keeps its columns: the '|' is escaped.
  EXPECT_THAT(slurp(out / "summary.md"), HasSubstr("<!--<script>\\|x"));
}

}  // namespace

