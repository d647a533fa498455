// Reading untrusted input files: regular files only, bounded sizes, strict
// JSON (docs/reliability.md, "Bounded input" and "Strict JSON").
//
// Every file the program reads on a user's behalf goes through
// read_input_file(): it opens without blocking (a FIFO without a writer
// would otherwise hang the open), checks with fstat that the file is a
// regular file (not a directory, FIFO, socket or device: /dev/zero would be
// read until memory ran out), and refuses a file larger than the caller's
// limit before reading it. A JSON document then goes through
// parse_json_strict(): nesting deeper than kMaxJsonDepth is refused while
// scanning, before any recursive walk or dump of the value (a 100 000-deep
// array once overflowed the stack in json::dump), and a key given twice in
// one object is an error naming both places (nlohmann keeps the last
// silently). Errors are InputError with "FILE:LINE:COL" and, in messages,
// at most a bounded, escaped excerpt of the file (excerpt()).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace foresight {

/// Deepest nesting of arrays and objects accepted in any JSON input. The
/// deepest document foresight writes (a resolved experiment) nests 7 deep.
inline constexpr int kMaxJsonDepth = 64;
/// Size limits of input files, bytes.
inline constexpr std::size_t kMaxJsonFileBytes = std::size_t{16} << 20;      // experiment, summary.json: 16 MiB
inline constexpr std::size_t kMaxMapFileBytes = std::size_t{64} << 20;       // .map, .scen, PGM/PNG, YAML: 64 MiB
inline constexpr std::size_t kMaxCsvFileBytes = std::size_t{256} << 20;      // measurement CSV: 256 MiB
inline constexpr std::size_t kMaxCsvLineBytes = std::size_t{4} << 10;        // one CSV row: 4 KiB

/// Throws InputError(path, ...) unless `fd` (open on `path`) is a regular
/// file; returns its size. The message names what the path is instead
/// ("is a directory", "is a FIFO", "is a character device", ...).
std::size_t check_regular_file(int fd, const std::string& path);

/// What `path` is when it is not a regular file ("a directory", "a FIFO",
/// "a symbolic link" (not followed), ...), or "" for a regular file or a
/// path that does not exist.
std::string special_file_kind(const std::string& path);

/// The whole content of regular file `path`, at most `max_bytes` (else an
/// InputError with the size and the limit). `what` names the file's role in
/// messages ("experiment file", "map").
std::string read_input_file(const std::string& path, std::size_t max_bytes, const char* what = "file");

/// Writes `text` to `path` as an output of the program. A path that is a
/// regular file or does not exist is written through "PATH.tmp-PID", renamed
/// at the end (removed on any error and on SIGTERM/SIGINT, core/cleanup.hpp).
/// A symbolic link, FIFO, device or socket is refused ("is a FIFO; pass
/// --force to write to it") unless `force`, which writes into it directly
/// (through the link; /dev/stdout). A write that fails names the reason in
/// one line ("disk full or file too large" for ENOSPC, EFBIG, EDQUOT).
void write_output_file(const std::string& path, const std::string& text, bool force = false);

/// Throws what write_output_file(path, ..., force) would refuse, before the
/// work that makes the text is done.
void check_output_target(const std::string& path, bool force = false);

/// The text of a failed write's errno: "disk full or file too large (...)" for
/// ENOSPC, EFBIG and EDQUOT, else strerror.
std::string write_error_text(int err);

/// Parses `text` (from `file`) as JSON: syntax errors, nesting deeper than
/// `max_depth` and duplicate keys are InputError at "FILE:LINE:COL".
nlohmann::json parse_json_strict(const std::string& text, const std::string& file,
                                 int max_depth = kMaxJsonDepth);

/// At most `max_chars` bytes of `text`, control characters and bytes >= 0x7f
/// escaped (\n, \xNN), "..." appended when cut: a file excerpt fit for a
/// one-line error message.
std::string excerpt(std::string_view text, std::size_t max_chars = 60);

}  // namespace foresight
