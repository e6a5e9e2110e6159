#pragma once
// Worker-thread count for the coordinate methods: `requested` (0 = all hardware threads) clamped to
// the hardware thread count and to the number of work items, at least 1. Negative requests throw.
#include <algorithm>
#include <string>
#include <thread>

#include "core/base/error.h"

namespace cw {

inline int worker_thread_count(int requested, long long work_items) {
  if (requested < 0)
    throw Error("threads must be 0 (all hardware threads) or a positive count, got " + std::to_string(requested));
  const int hardware = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int wanted = requested > 0 ? std::min(requested, hardware) : hardware;
  return static_cast<int>(std::max(1LL, std::min<long long>(wanted, work_items)));
}

}  // namespace cw
