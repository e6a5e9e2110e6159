#pragma once
// Worker threads for the parallel loops of every folder: `requested` (0 = all hardware threads)
// clamped to the hardware thread count and to the number of work items, at least 1; negative
// requests throw. parallel_ranges splits [0, count) evenly over that many threads, the caller's
// thread taking the first range.
#include <algorithm>
#include <atomic>
#include <functional>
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

// Runs fn(begin, end) over [0, n) in chunks on `threads` threads (0 = all). The calling thread works too
// and is the only one that calls `progress`; when it returns false the remaining chunks are skipped and
// cw::Error("cancelled") is thrown.
template <class Fn>
void parallel_chunks(long long n, int threads, long long chunk, const std::function<bool(double)>& progress,
                     Fn&& fn) {
  const int count = worker_thread_count(threads, (n + chunk - 1) / chunk);
  std::atomic<long long> next{0}, done{0};
  std::atomic<bool> cancelled{false};
  auto worker = [&](bool report) {
    for (;;) {
      if (cancelled.load(std::memory_order_relaxed)) return;
      const long long begin = next.fetch_add(chunk);
      if (begin >= n) return;
      const long long end = std::min(n, begin + chunk);
      fn(begin, end);
      const long long finished = done.fetch_add(end - begin) + (end - begin);
      if (report && progress && !progress(static_cast<double>(finished) / static_cast<double>(n)))
        cancelled.store(true);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < count; ++t) pool.emplace_back(worker, false);
  worker(true);
  for (auto& t : pool) t.join();
  if (cancelled.load()) throw Error("cancelled");
  if (progress && !progress(1.0)) throw Error("cancelled");
}

}  // namespace cw
