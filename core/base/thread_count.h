#pragma once
// Worker threads for the parallel loops of every folder: `requested` (0 = all hardware threads)
// clamped to the hardware thread count and to the number of work items, at least 1; negative
// requests throw. parallel_ranges splits [0, count) evenly over that many threads, the caller's
// thread taking the first range.
#include <algorithm>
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

}  // namespace cw
