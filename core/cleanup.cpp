#include "core/cleanup.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstring>

namespace foresight {

namespace {

constexpr int kSlots = 64;
constexpr size_t kPathMax = 4096;
// 0 free, 1 being filled or emptied, 2 holds a path the handler removes.
std::atomic<int> g_state[kSlots];
char g_path[kSlots][kPathMax];

int claim(const std::string& path) {
  if (path.size() >= kPathMax) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (g_state[i].compare_exchange_strong(expected, 1)) {
      std::memcpy(g_path[i], path.c_str(), path.size() + 1);
      g_state[i].store(2);
      return i;
    }
  }
  return -1;  // more than kSlots temporary files at once: this one is removed by its destructor only
}

void release(int i) {
  if (i < 0) return;
  g_state[i].store(1);
  g_path[i][0] = '\0';
  g_state[i].store(0);
}

extern "C" void on_signal(int sig) {
  for (int i = 0; i < kSlots; ++i)
    if (g_state[i].load() == 2) ::unlink(g_path[i]);  // async-signal-safe
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

}  // namespace

void install_cleanup_handlers() {
  static bool done = false;
  if (done) return;
  done = true;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
    struct sigaction old {};
    // A signal ignored by the parent (nohup) stays ignored.
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    ::sigaction(sig, &sa, nullptr);
  }
}

TempPath::TempPath(std::string path, bool sqlite) : path_(std::move(path)), sqlite_(sqlite) {
  slots_[0] = claim(path_);
  if (sqlite_) {
    const char* suffix[] = {"-wal", "-shm", "-journal"};
    for (int k = 0; k < 3; ++k) slots_[k + 1] = claim(path_ + suffix[k]);
  }
}

TempPath::~TempPath() {
  if (slots_[0] == -2) return;  // kept
  ::unlink(path_.c_str());
  if (sqlite_)
    for (const char* s : {"-wal", "-shm", "-journal"}) ::unlink((path_ + s).c_str());
  for (int s : slots_) release(s);
}

void TempPath::keep() {
  for (int& s : slots_) {
    release(s);
    s = -1;
  }
  slots_[0] = -2;
}

}  // namespace foresight
