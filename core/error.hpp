// Errors for bad user input (files, JSON, command line).
//
// Bad input raises InputError, which names the file and where
// in it (line and column, or a JSON pointer); the command line turns it into
// one line on stderr and exit status 2 before anything is written.
// Algorithm outcomes (no path, filter faults) are never exceptions.
#pragma once

#include <stdexcept>
#include <string>

namespace foresight {

class InputError : public std::runtime_error {
 public:
  /// `where` is "FILE", "FILE:LINE:COL", or "FILE: /json/pointer"; may be empty.
  InputError(std::string where, const std::string& what, std::string pointer = {})
      : std::runtime_error(where.empty() ? what : where + ": " + what), where_(std::move(where)),
        pointer_(std::move(pointer)) {}
  const std::string& where() const { return where_; }
  /// The JSON pointer of the offending value, when the error is inside a JSON document.
  const std::string& pointer() const { return pointer_; }

 private:
  std::string where_;
  std::string pointer_;
};

/// Formats the location of a JSON pointer inside a file: "FILE: /a/b".
inline std::string at_pointer(const std::string& file, const std::string& pointer) {
  std::string p = pointer.empty() ? std::string("/") : pointer;
  return file.empty() ? p : file + ": " + p;
}

}  // namespace foresight
