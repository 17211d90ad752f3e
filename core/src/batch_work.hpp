// batch_work.hpp (private): what core's batch functions share: the order they take sequences in
// (longest first) and running their worker loop on the caller's pool or on threads of its own.
#pragma once

#include <algorithm>
#include <cstddef>
#include <functional>
#include <numeric>
#include <vector>

#include "augur/core/thread_pool.hpp"

namespace augur::detail {

/// The indices 0..count-1 ordered by length(index), longest first, ties in index order: the
/// order std::stable_sort gives, without its O(n log n) comparisons where it can be avoided.
/// Equal lengths (a batch of one shape) give 0..count-1 at once; lengths within a range of about
/// the count are counting-sorted; only wider spreads are sorted by comparison.
template <class Length>
std::vector<std::size_t> longest_first(std::size_t count, const Length& length) {
  std::vector<std::size_t> order(count);
  if (count == 0) return order;
  std::size_t shortest = length(0), longest = length(0);
  for (std::size_t s = 1; s < count; ++s) {
    shortest = std::min<std::size_t>(shortest, length(s));
    longest = std::max<std::size_t>(longest, length(s));
  }
  if (shortest == longest) {
    std::iota(order.begin(), order.end(), std::size_t{0});
    return order;
  }
  const std::size_t span = longest - shortest + 1;
  if (span <= 2 * count + 1024) {
    // starts[k]: where the sequences of length longest - k begin in the order.
    std::vector<std::size_t> starts(span + 1, 0);
    for (std::size_t s = 0; s < count; ++s) ++starts[longest - length(s) + 1];
    for (std::size_t k = 1; k <= span; ++k) starts[k] += starts[k - 1];
    for (std::size_t s = 0; s < count; ++s) order[starts[longest - length(s)]++] = s;
    return order;
  }
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t x, std::size_t y) { return length(x) > length(y); });
  return order;
}

/// Runs work() on the threads that serve a batch: the caller's pool when it gives one (on up to
/// its size), or else on `threads` threads made for this call and joined before it returns (the
/// calling thread is one of them; 1 runs on it alone). Never more threads than `useful`.
template <class Work>
void run_workers(ThreadPool* pool, int threads, std::size_t useful, const Work& work) {
  const std::size_t most = std::max<std::size_t>(useful, 1);
  const std::function<void()> task = [&work] { work(); };
  if (pool != nullptr) {
    pool->run(static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(pool->size()), most)),
              task);
    return;
  }
  const int count =
      static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)), most));
  if (count == 1) {
    work();
    return;
  }
  ThreadPool call_pool(count);
  call_pool.run(count, task);
}

}  // namespace augur::detail
