#pragma once
// Point loops of the coordinate methods: fn(begin, end, thread_index) over [0, n) in chunks of `chunk`
// items on `threads` worker threads (thread_count.h rule; the caller's thread is index 0 and the only one
// that calls `progress`, with nondecreasing fractions ending with 1). progress returning false stops all
// threads and throws cw::Error("bind cancelled"); an exception in a worker stops all and is rethrown.
#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "core/base/error.h"
#include "core/base/thread_count.h"

namespace cw {

template <class Fn>
inline void parallel_chunks(Eigen::Index n, int threads, Eigen::Index chunk,
                            const std::function<bool(double)>& progress, Fn&& fn) {
  threads = worker_thread_count(threads, (n + chunk - 1) / chunk);
  std::atomic<Eigen::Index> next{0}, done{0};
  std::atomic<bool> stop{false};
  bool cancelled = false;
  std::exception_ptr failure;
  std::mutex failure_mutex;
  double last_reported = -1.0;
  auto worker = [&](int tid) {
    try {
      while (!stop.load(std::memory_order_relaxed)) {
        const Eigen::Index begin = next.fetch_add(chunk);
        if (begin >= n) break;
        const Eigen::Index end = std::min(n, begin + chunk);
        fn(begin, end, tid);
        const Eigen::Index finished = done.fetch_add(end - begin) + (end - begin);
        if (tid == 0 && progress) {
          const double fraction = static_cast<double>(finished) / static_cast<double>(n);
          if (fraction - last_reported >= 0.01 || last_reported < 0) {
            last_reported = fraction;
            if (!progress(std::min(1.0, fraction))) {
              cancelled = true;
              stop = true;
            }
          }
        }
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      stop = true;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& th : pool) th.join();
  if (failure) std::rethrow_exception(failure);
  if (cancelled) throw Error("bind cancelled");
  if (progress && last_reported < 1.0 && !progress(1.0)) throw Error("bind cancelled");
}

}  // namespace cw
