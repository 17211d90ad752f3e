// batch_work.hpp (private): what core's batch functions share: the order they take sequences in
// (longest first).
#pragma once

#include <algorithm>
#include <cstddef>
#include <numeric>
#include <vector>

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

}  // namespace augur::detail
