#include "calib/engine/concurrent.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>
#include <vector>

#include "models/base/interrupt.h"

namespace calib {

void ForEachIndex(int count, int threads, const std::function<void(int)>& work) {
  std::vector<std::exception_ptr> failed(std::max(count, 0));
  std::atomic<int> next{0};
  auto take = [&] {
    for (int k; (k = next.fetch_add(1)) < count;) {
      if (PendingSignal() != 0) return;
      try {
        work(k);
      } catch (...) {
        failed[k] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < std::max(1, std::min(threads, count)); ++i) pool.emplace_back(take);
  take();
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : failed) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace calib
