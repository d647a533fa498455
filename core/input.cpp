#include "core/input.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <unordered_map>
#include <vector>

#include "core/cleanup.hpp"
#include "core/error.hpp"

namespace foresight {

namespace {

std::string kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISSOCK(m)) return "a socket";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISLNK(m)) return "a symbolic link";
  if (S_ISREG(m)) return "";
  return "not a regular file";
}

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

std::string position(const std::string& file, long line, long col) {
  return file + ":" + std::to_string(line) + ":" + std::to_string(col);
}

// Line and column (1-based) of byte `at` of `text`.
std::pair<long, long> line_col(const std::string& text, size_t at) {
  long line = 1, col = 1;
  for (size_t i = 0; i < at && i < text.size(); ++i) {
    if (text[i] == '\n') ++line, col = 1;
    else ++col;
  }
  return {line, col};
}

std::string pointer_token(const std::string& t) {
  std::string o;
  for (char c : t) {
    if (c == '~') o += "~0";
    else if (c == '/') o += "~1";
    else o += c;
  }
  return o;
}

// One pass over the text (no recursion): the nesting depth, refused beyond
// `max_depth` at once, and the first key given twice in one object.
struct Scan {
  struct Frame {
    bool object = false;
    bool expect_key = false;
    long index = 0;
    std::string token;                                // the current key, or index as text
    std::unordered_map<std::string, size_t> keys;     // key -> byte offset of its first occurrence
  };
  std::string duplicate_where, duplicate_what;

  void run(const std::string& text, const std::string& file, int max_depth) {
    std::vector<Frame> stack;
    for (size_t i = 0; i < text.size(); ++i) {
      const char c = text[i];
      if (c == '"') {
        const size_t start = i;
        for (++i; i < text.size() && text[i] != '"'; ++i)
          if (text[i] == '\\') ++i;
        if (i >= text.size()) return;  // unterminated: the parser says so
        if (stack.empty() || !stack.back().object || !stack.back().expect_key) continue;
        Frame& f = stack.back();
        f.expect_key = false;
        const std::string raw = text.substr(start, i - start + 1);
        std::string key;
        try {
          key = nlohmann::json::parse(raw).get<std::string>();
        } catch (const nlohmann::json::exception&) {
          key = raw.substr(1, raw.size() - 2);
        }
        f.token = key;
        const auto [it, fresh] = f.keys.emplace(key, start);
        if (!fresh && duplicate_where.empty()) {
          std::string ptr;
          for (const auto& g : stack) ptr += "/" + pointer_token(g.token);
          const auto [l1, c1] = line_col(text, it->second);
          const auto [l2, c2] = line_col(text, start);
          duplicate_where = position(file, l2, c2);
          duplicate_what = "duplicate key " + nlohmann::json(key).dump(-1, ' ', true,
                                                                        nlohmann::json::error_handler_t::replace) +
                           " at " + ptr + " (first given at line " + std::to_string(l1) + ", column " +
                           std::to_string(c1) + ")";
        }
      } else if (c == '{' || c == '[') {
        if (static_cast<int>(stack.size()) >= max_depth) {
          const auto [l, col] = line_col(text, i);
          throw InputError(position(file, l, col),
                           "JSON nested deeper than " + std::to_string(max_depth) + " levels");
        }
        Frame f;
        f.object = c == '{';
        f.expect_key = f.object;
        f.token = f.object ? "" : "0";
        stack.push_back(std::move(f));
      } else if (c == '}' || c == ']') {
        if (!stack.empty()) stack.pop_back();
      } else if (c == ',' && !stack.empty()) {
        Frame& f = stack.back();
        if (f.object) f.expect_key = true;
        else f.token = std::to_string(++f.index);
      }
    }
  }
};

}  // namespace

std::size_t check_regular_file(int fd, const std::string& path) {
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw InputError(path, std::string("cannot read: ") + std::strerror(errno));
  const std::string kind = kind_of(st.st_mode);
  if (!kind.empty()) throw InputError(path, "is " + kind + ", not a regular file");
  return static_cast<std::size_t>(st.st_size);
}

std::string special_file_kind(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return "";
  return kind_of(st.st_mode);
}

std::string read_input_file(const std::string& path, std::size_t max_bytes, const char* what) {
  if (path.empty()) throw InputError("''", std::string("an empty path given for the ") + what);
  Fd f;
  // O_NONBLOCK: opening a FIFO without a writer returns at once (then fstat refuses it).
  f.fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  const std::string role = std::string(what) == "file" ? std::string() : std::string(" the ") + what;
  if (f.fd < 0) {
    const int err = errno;
    throw InputError(path, "cannot read" + role + ": " + std::strerror(err));
  }
  const std::size_t size = check_regular_file(f.fd, path);
  if (size > max_bytes)
    throw InputError(path, std::string("the ") + what + " has " + std::to_string(size) +
                               " bytes, more than the limit of " + std::to_string(max_bytes));
  const int flags = ::fcntl(f.fd, F_GETFL);
  if (flags >= 0) ::fcntl(f.fd, F_SETFL, flags & ~O_NONBLOCK);
  std::string text;
  text.reserve(size);
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(f.fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      throw InputError(path, "cannot read" + role + ": " + std::strerror(err));
    }
    if (n == 0) break;
    text.append(buf, static_cast<size_t>(n));
    if (text.size() > max_bytes)  // grew while read
      throw InputError(path, std::string("the ") + what + " is larger than the limit of " +
                                 std::to_string(max_bytes) + " bytes");
  }
  return text;
}

std::string write_error_text(int err) {
  if (err == ENOSPC || err == EFBIG || err == EDQUOT)
    return std::string("disk full or file too large (") + std::strerror(err) + ")";
  return std::strerror(err);
}

namespace {
void write_all(int fd, const std::string& text, const std::string& path) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : ENOSPC;
      throw InputError(path, "cannot write: " + write_error_text(err));
    }
    done += static_cast<size_t>(n);
  }
}
}  // namespace

void check_output_target(const std::string& path, bool force) {
  if (path.empty()) throw InputError("''", "an empty path given for the output");
  const std::string kind = special_file_kind(path);
  if (kind == "a directory") throw InputError(path, "is a directory; expected a file to write");
  if (!kind.empty() && !force) throw InputError(path, "is " + kind + "; pass --force to write to it");
}

void write_output_file(const std::string& path, const std::string& text, bool force) {
  check_output_target(path, force);
  if (!special_file_kind(path).empty()) {
    Fd f;
    f.fd = ::open(path.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
    if (f.fd < 0) {
      const int err = errno;
      throw InputError(path, std::string("cannot write: ") + std::strerror(err));
    }
    write_all(f.fd, text, path);
    return;
  }
  TempPath tmp(path + ".tmp-" + std::to_string(static_cast<long>(::getpid())));
  {
    Fd f;
    f.fd = ::open(tmp.path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (f.fd < 0) {
      const int err = errno;
      throw InputError(path, std::string("cannot write: ") + write_error_text(err));
    }
    write_all(f.fd, text, path);
    if (::close(f.fd) != 0) {
      const int err = errno;
      f.fd = -1;
      throw InputError(path, "cannot write: " + write_error_text(err));
    }
    f.fd = -1;
  }
  if (::rename(tmp.path().c_str(), path.c_str()) != 0) {
    const int err = errno;
    throw InputError(path, std::string("cannot write: ") + std::strerror(err));
  }
  tmp.keep();
}

nlohmann::json parse_json_strict(const std::string& text, const std::string& file, int max_depth) {
  using nlohmann::json;
  Scan scan;
  scan.run(text, file, max_depth);  // the depth before the parser builds anything
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    // e.byte is the 1-based offset of the offending character.
    size_t byte = e.byte == 0 ? 0 : e.byte - 1;
    if (byte > text.size()) byte = text.size();
    const auto [line, col] = line_col(text, byte);
    std::string what = e.what();
    // nlohmann: "[json.exception.parse_error.101] parse error at line 1, column 2: syntax error ..."
    if (auto p = what.find("syntax error"); p != std::string::npos) what = what.substr(p);
    else if (auto q = what.find(": "); q != std::string::npos) what = what.substr(q + 2);
    throw InputError(position(file, line, col), "malformed JSON: " + excerpt(what, 200));
  } catch (const json::exception& e) {
    // A number too large for a double: "number overflow parsing '1e400'".
    std::string what = e.what();
    if (auto q = what.find("] "); q != std::string::npos) what = what.substr(q + 2);
    std::string where = file;
    if (auto a = what.find('\''), b = what.rfind('\''); a != std::string::npos && b > a) {
      const auto at = text.find(what.substr(a + 1, b - a - 1));
      if (at != std::string::npos) {
        const auto [line, col] = line_col(text, at);
        where = position(file, line, col);
      }
    }
    throw InputError(where, "malformed JSON: " + excerpt(what, 200));
  }
  if (!scan.duplicate_where.empty()) throw InputError(scan.duplicate_where, scan.duplicate_what);
  return doc;
}

std::string excerpt(std::string_view text, std::size_t max_chars) {
  std::string out;
  size_t i = 0;
  for (; i < text.size() && out.size() < max_chars; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c == '\t') out += "\\t";
    else if (c < 0x20 || c >= 0x7f) {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", static_cast<unsigned>(c));
      out += b;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (i < text.size()) out += "...";
  return out;
}

}  // namespace foresight
