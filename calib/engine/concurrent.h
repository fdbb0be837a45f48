// Independent work items on a few threads: the studies' draws (Monte Carlo,
// simulator draws, the bias correction's bootstrap), each of which writes only
// its own slot, so that results do not depend on the thread count.
#pragma once

#include <functional>

namespace calib {

// Calls work(k) once for every k in [0, count), on up to `threads` threads
// (the caller's among them); stops taking new items once a signal is pending
// (the caller then calls ThrowIfInterrupted). An exception from an item is
// rethrown on the caller's thread once every thread has ended (the first by
// index).
void ForEachIndex(int count, int threads, const std::function<void(int)>& work);

}  // namespace calib
