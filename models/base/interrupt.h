// Cooperative stopping. The CLI's signal handlers record a pending SIGINT,
// SIGTERM or SIGHUP here (async-signal-safe); long loops, the solver's
// iteration callback and the output writers poll it and unwind by throwing
// Interrupted, so that no temporaries are left and older outputs stay intact.
#pragma once

#include <string>

#include "models/base/errors.h"

namespace calib {

// Records `signal` as pending (only the first one counts). Safe in a handler.
void RequestStop(int signal);
// The pending signal number, or 0.
int PendingSignal();
// Throws Interrupted when a signal is pending; `what` names the interrupted work
// ("solving", "drawing the plots").
void ThrowIfInterrupted(const std::string& what);
// "SIGINT", "SIGTERM", "SIGHUP", or "signal N".
std::string SignalName(int signal);

// While a commit is in progress (an output being swapped into place), a second
// signal does not end the process at once; see the CLI's handler.
void SetCommitInProgress(bool in_progress);
bool CommitInProgress();

// Test hook: when the environment variable CALIB_TEST_HOLD_AT names `stage`,
// creates the file named by CALIB_TEST_HOLD_FILE and waits there (up to 60 s)
// until a signal is pending, so that a test can send a real signal at a known
// point of the run. Does nothing otherwise.
void TestHoldPoint(const char* stage);

}  // namespace calib
