// One writer per results database: an advisory lock (flock(2)) on a lock
// file next to it, "<database>.lock", held for as long as the writer runs
// (docs/reliability.md, "One writer").
//
// The lock file holds the writer's pid as text, for the message a second
// writer gets. The kernel drops the lock when the holder exits, however it
// exits (kill -9 included), so a stale lock file is harmless: the next writer
// takes it over. The file is left in place on purpose: removing it while
// another process waits on it would let two writers hold two different
// files.
#pragma once

#include <optional>
#include <string>

namespace foresight {

class WriterLock {
 public:
  /// Takes the lock of `target` (a database path) at once, or throws
  /// InputError(target, "is being written by another foresight process
  /// (pid N)").
  explicit WriterLock(const std::string& target);
  ~WriterLock();
  WriterLock(const WriterLock&) = delete;
  WriterLock& operator=(const WriterLock&) = delete;

  static std::string lock_path(const std::string& target) { return target + ".lock"; }

  /// The pid of the process holding `target`'s lock, or nullopt when none
  /// does (no lock file, or nobody holds it). Takes no lock itself.
  static std::optional<long> holder(const std::string& target);

 private:
  int fd_ = -1;
};

}  // namespace foresight
