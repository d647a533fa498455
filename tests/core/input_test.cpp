// Reading untrusted input: regular files only, size limits, strict JSON
// (depth, duplicate keys), excerpts; the writer lock; the escape helpers.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/cleanup.hpp"
#include "core/error.hpp"
#include "core/escape.hpp"
#include "core/input.hpp"
#include "core/lock.hpp"

using namespace foresight;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("foresight_input_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

TEST(StrictJson, DeepNestingIsRefusedWithItsPlace) {
  const std::string deep = "{\"a\": " + std::string(100000, '[') + std::string(100000, ']') + "}";
  const std::string m = message_of([&] { parse_json_strict(deep, "x.json"); });
  EXPECT_THAT(m, HasSubstr("x.json:1:70: JSON nested deeper than 64 levels"));
  // 64 levels pass.
  const std::string ok = std::string(63, '[') + "{}" + std::string(63, ']');
  EXPECT_NO_THROW(parse_json_strict(ok, "x.json"));
  EXPECT_THAT(message_of([&] { parse_json_strict("[" + ok + "]", "x.json"); }), HasSubstr("deeper than 64"));
}

TEST(StrictJson, BracketsInsideStringsDoNotCount) {
  const std::string s = "{\"a\": \"" + std::string(1000, '[') + "\\\"{{\"}";
  EXPECT_NO_THROW(parse_json_strict(s, "x.json"));
}

TEST(StrictJson, DuplicateKeyNamesBothPlaces) {
  const std::string text = "{\n  \"world\": {\"width\": 10,\n    \"width\": 12}\n}";
  EXPECT_EQ(message_of([&] { parse_json_strict(text, "e.json"); }),
            "e.json:3:5: duplicate key \"width\" at /world/width (first given at line 2, column 13)");
  // Escapes are decoded before comparing: "\u0061" is "a".
  EXPECT_THAT(message_of([&] { parse_json_strict("[1, {\"a\": 1, \"\\u0061\": 2}]", "e.json"); }),
              HasSubstr("duplicate key \"a\" at /1/a"));
  // The same key in two objects is fine.
  EXPECT_NO_THROW(parse_json_strict("[{\"a\": 1}, {\"a\": 2, \"b\": {\"a\": 3}}]", "e.json"));
}

TEST(StrictJson, SyntaxErrorsKeepLineAndColumn) {
  EXPECT_THAT(message_of([] { parse_json_strict("{\n  \"a\": ,\n}", "e.json"); }),
              HasSubstr("e.json:2:8: malformed JSON: syntax error"));
  EXPECT_THAT(message_of([] { parse_json_strict("{\"a\": 1e400}", "e.json"); }),
              HasSubstr("e.json:1:7: malformed JSON"));
}

TEST(InputFile, RefusesDirectoriesFifosAndDevices) {
  const fs::path dir = scratch("dir");
  fs::create_directories(dir);
  EXPECT_THAT(message_of([&] { read_input_file(dir.string(), 100); }), HasSubstr("is a directory, not a regular file"));
  const fs::path fifo = scratch("fifo");
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // Would block forever in open() or read() without O_NONBLOCK and fstat.
  EXPECT_THAT(message_of([&] { read_input_file(fifo.string(), 100); }), HasSubstr("is a FIFO"));
  EXPECT_THAT(message_of([&] { read_input_file("/dev/zero", 100); }), HasSubstr("is a character device"));
  EXPECT_THAT(message_of([&] { read_input_file("", 100, "map"); }), HasSubstr("an empty path given for the map"));
  EXPECT_EQ(special_file_kind(fifo.string()), "a FIFO");
  EXPECT_EQ(special_file_kind(scratch("none").string()), "");
  fs::remove_all(dir.parent_path());
}

TEST(InputFile, SizeLimitBeforeReading) {
  const fs::path f = scratch("big.json");
  { std::ofstream(f) << std::string(101, ' '); }
  EXPECT_EQ(read_input_file(f.string(), 101).size(), 101u);
  EXPECT_THAT(message_of([&] { read_input_file(f.string(), 100, "experiment file"); }),
              HasSubstr("the experiment file has 101 bytes, more than the limit of 100"));
  fs::remove_all(f.parent_path());
}

TEST(Excerpt, BoundedAndEscaped) {
  EXPECT_EQ(excerpt("root:x:0:0\nsecret", 8), "root:x:0...");
  EXPECT_EQ(excerpt("a\nb\x01\xff", 60), "a\\nb\\x01\\xff");
}

TEST(WriterLock, SecondWriterIsRefusedNamingThePid) {
  const fs::path db = scratch("results.db");
  {
    WriterLock first(db.string());
    EXPECT_EQ(WriterLock::holder(db.string()), std::optional<long>(::getpid()));
    // Another process (a fork) cannot take it and reads the holder's pid.
    const pid_t child = ::fork();
    if (child == 0) {
      try {
        WriterLock second(db.string());
        ::_exit(1);
      } catch (const InputError& e) {
        const std::string m = e.what();
        ::_exit(m.find("pid " + std::to_string(::getppid())) != std::string::npos ? 0 : 2);
      }
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    EXPECT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0);
  }
  EXPECT_EQ(WriterLock::holder(db.string()), std::nullopt);  // released with the object
  EXPECT_NO_THROW(WriterLock again(db.string()));
  fs::remove_all(db.parent_path());
}

TEST(Escape, Html) {
  EXPECT_EQ(html_escape("<b a=\"x\">'&'</b>"), "&lt;b a=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/b&gt;");
  EXPECT_EQ(html_escape(std::string("a\0b\x01", 4)), "a\xef\xbf\xbd" "b\xef\xbf\xbd");
  EXPECT_EQ(html_escape("caf\xc3\xa9 \xff"), "caf\xc3\xa9 \xef\xbf\xbd");
}

TEST(Escape, ScriptJsonCannotCloseOrCommentTheScript) {
  const nlohmann::json j = {{"label", "<!--<script></script>--> & \xe2\x80\xa8\xe2\x80\xa9"}};
  const std::string s = script_json(j);
  for (const char* bad : {"<", ">", "&", "\xe2\x80\xa8", "\xe2\x80\xa9"}) EXPECT_EQ(s.find(bad), std::string::npos) << bad;
  EXPECT_EQ(nlohmann::json::parse(s), j);  // the same value once parsed
  EXPECT_EQ(script_json(nlohmann::json("\xff")), "\"\xef\xbf\xbd\"");
}

TEST(Escape, MarkdownCellAndCsv) {
  EXPECT_EQ(markdown_cell("a|b\nc\r\x01"), "a\\|b c ");
  EXPECT_EQ(csv_field("plain"), "plain");
  EXPECT_EQ(csv_field("a,\"b\"\n"), "\"a,\"\"b\"\"\n\"");
}

TEST(Escape, Labels) {
  EXPECT_EQ(label_problem("UKF-A*"), "");
  EXPECT_EQ(label_problem(std::string("A\0x", 3)), "holds a control character");
  EXPECT_EQ(label_problem("A\nB"), "holds a control character");
  EXPECT_EQ(label_problem("\xff"), "is not valid UTF-8");
  EXPECT_EQ(label_problem(" A"), "begins or ends with white space");
  EXPECT_EQ(label_problem(""), "is empty");
  EXPECT_EQ(normalised_label("A  x\t y"), "A x y");
}

TEST(OutputFile, RefusesSpecialTargetsUnlessForcedAndLeavesNoTemporary) {
  const fs::path d = scratch("out");
  fs::create_directories(d);
  const fs::path target = d / "t.csv", link = d / "link", fifo = d / "fifo";
  write_output_file(target.string(), "one");
  {
    std::ifstream in(target);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "one");
  }
  fs::create_symlink(target, link);
  EXPECT_THAT(message_of([&] { write_output_file(link.string(), "two"); }),
              HasSubstr("link: is a symbolic link; pass --force to write to it"));
  write_output_file(link.string(), "two", true);
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(link)));
  std::ifstream in(target);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "two");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THAT(message_of([&] { write_output_file(fifo.string(), "x"); }), HasSubstr("fifo: is a FIFO; pass --force"));
  EXPECT_THAT(message_of([&] { write_output_file(d.string(), "x"); }), HasSubstr("is a directory"));
  for (const auto& e : fs::directory_iterator(d)) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  fs::remove_all(d.parent_path());
}

TEST(OutputFile, FullDiskIsOneReasonAndNoTemporaryIsLeft) {
  const fs::path d = scratch("full");
  fs::create_directories(d);
  const pid_t child = ::fork();
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    struct rlimit lim {4096, 4096};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    try {
      write_output_file((d / "big.csv").string(), std::string(100000, 'x'));
      ::_exit(1);
    } catch (const InputError& e) {
      ::_exit(std::string(e.what()).find("cannot write: disk full or file too large") != std::string::npos ? 0 : 2);
    }
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  EXPECT_TRUE(fs::is_empty(d)) << "a temporary file was left";
  fs::remove_all(d.parent_path());
}

TEST(TempPath, RemovedOnSigterm) {
  const fs::path d = scratch("sigterm");
  fs::create_directories(d);
  const fs::path f = d / "x.tmp-1";
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  if (child == 0) {
    install_cleanup_handlers();
    TempPath t(f.string(), true);
    { std::ofstream(f) << "partial"; }
    { std::ofstream(f.string() + "-wal") << "partial"; }
    (void)!::write(ready[1], "r", 1);
    for (;;) ::pause();
  }
  char c;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  ::kill(child, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM);  // ended by the same signal
  EXPECT_FALSE(fs::exists(f));
  EXPECT_FALSE(fs::exists(f.string() + "-wal"));
  ::close(ready[0]);
  ::close(ready[1]);
  fs::remove_all(d.parent_path());
}

}  // namespace
