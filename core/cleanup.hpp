// Temporary files that must not outlive their writer (docs/reliability.md,
// "No leftovers"): a TempPath registers a path for removal when the process
// is ended by SIGTERM, SIGINT or SIGHUP (the handler, installed by
// install_cleanup_handlers(), unlinks every registered path, then ends the
// process by the same signal), and removes it in its destructor unless
// keep() was called: every error path (an exception unwinding past it)
// removes the file too. A kill -9 cannot be caught; what it leaves is named
// "*.tmp-PID" and refused by nothing.
#pragma once

#include <string>

namespace foresight {

/// Installs the handlers (idempotent); main() calls it first.
void install_cleanup_handlers();

class TempPath {
 public:
  /// Registers `path`; with `sqlite`, its -wal, -shm and -journal files too.
  explicit TempPath(std::string path, bool sqlite = false);
  ~TempPath();  // removes the file(s) unless keep() was called
  TempPath(const TempPath&) = delete;
  TempPath& operator=(const TempPath&) = delete;
  const std::string& path() const { return path_; }
  /// The file became permanent (renamed into place): no longer removed.
  void keep();

 private:
  std::string path_;
  bool sqlite_;
  int slots_[4] = {-1, -1, -1, -1};
};

}  // namespace foresight
