#include "models/base/interrupt.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <thread>

namespace calib {
namespace {

// Lock-free atomics are async-signal-safe.
std::atomic<int> g_pending_signal{0};
std::atomic<bool> g_commit_in_progress{false};
static_assert(std::atomic<int>::is_always_lock_free);

}  // namespace

Interrupted::Interrupted(int signal, const std::string& what)
    : std::runtime_error("interrupted by " + SignalName(signal) + " while " + what), signal_(signal) {}

void RequestStop(int signal) {
  int expected = 0;
  g_pending_signal.compare_exchange_strong(expected, signal);
}

int PendingSignal() { return g_pending_signal.load(); }

void ThrowIfInterrupted(const std::string& what) {
  const int s = PendingSignal();
  if (s != 0) throw Interrupted(s, what);
}

std::string SignalName(int signal) {
  switch (signal) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    default:
      return "signal " + std::to_string(signal);
  }
}

void SetCommitInProgress(bool in_progress) { g_commit_in_progress.store(in_progress); }
bool CommitInProgress() { return g_commit_in_progress.load(); }

void TestHoldPoint(const char* stage) {
  const char* at = std::getenv("CALIB_TEST_HOLD_AT");
  if (at == nullptr || std::strcmp(at, stage) != 0) return;
  const char* file = std::getenv("CALIB_TEST_HOLD_FILE");
  if (file) std::ofstream(file) << getpid() << "\n";
  // Until a signal, the test removing the file, or a minute.
  for (int i = 0; i < 6000 && PendingSignal() == 0; ++i) {
    if (file && i % 5 == 0 && !std::ifstream(file)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace calib
