#pragma once
// Worker threads for the parallel loops of every folder: `requested` (0 = all hardware threads)
// clamped to the hardware thread count and to the number of work items, at least 1; negative
// requests throw. parallel_ranges splits [0, count) evenly over that many threads, the caller's
// thread taking the first range; parallel_chunks hands out chunks on demand, with progress and cancel.
#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/base/error.h"

namespace cw {

inline int worker_thread_count(int requested, long long work_items) {
  if (requested < 0)
    throw Error("threads must be 0 (all hardware threads) or a positive count, got " + std::to_string(requested));
  const int hardware = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int wanted = requested > 0 ? std::min(requested, hardware) : hardware;
  return static_cast<int>(std::max(1LL, std::min<long long>(wanted, work_items)));
}

// fn(begin, end, thread_index) over [0, count), at most one thread per `min_per_thread` items.
template <class Fn>
void parallel_ranges(long long count, int requested, long long min_per_thread, Fn&& fn) {
  const int threads = worker_thread_count(requested, count / std::max(1LL, min_per_thread));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t)
    pool.emplace_back([&fn, count, threads, t] { fn(count * t / threads, count * (t + 1) / threads, t); });
  fn(0LL, count / threads, 0);
  for (auto& th : pool) th.join();
}

// fn(begin, end, thread_index) over [0, n) in chunks of `chunk` taken on demand by worker_thread_count(
// requested, chunks) threads (the caller's thread is index 0 and the only one that calls `progress`, with
// nondecreasing fractions done, at least 1% apart, then 1). When progress returns false the remaining
// chunks are skipped and cw::Error("bind cancelled") is thrown; an exception of fn stops all threads and
// is rethrown.
template <class Fn>
void parallel_chunks(long long n, int requested, long long chunk, const std::function<bool(double)>& progress,
                     Fn&& fn) {
  const int threads = worker_thread_count(requested, (n + chunk - 1) / chunk);
  std::atomic<long long> next{0}, done{0};
  std::atomic<bool> stop{false};
  bool cancelled = false;
  std::exception_ptr failure;
  std::mutex failure_mutex;
  double last_reported = -1.0;
  auto worker = [&](int tid) {
    try {
      while (!stop.load(std::memory_order_relaxed)) {
        const long long begin = next.fetch_add(chunk);
        if (begin >= n) break;
        const long long end = std::min(n, begin + chunk);
        fn(begin, end, tid);
        const long long finished = done.fetch_add(end - begin) + (end - begin);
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
