// counters.hpp: what augurd counts: input received, input rejected by reason, agents and estimates.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace augur::server {

/// Why an input was rejected (or, for sequence_gap, flagged). Each has a counter in
/// rt/augur/status under this name; docs/protocol.md lists them.
enum class Rejection : std::size_t {
  track_not_finite,     ///< NaN or Inf in x, y, vx or vy: the track sample is dropped
  symbol_out_of_range,  ///< an observation's symbol >= M of its encoder: dropped
  unknown_encoder,      ///< an observation for an encoder/channel no loaded model uses: dropped
  timestamp_backwards,  ///< a stamp earlier than the agent's previous one: dropped
  sequence_gap,         ///< sequence_number skipped ahead: counted, the observation is scored
  sequence_repeated,    ///< sequence_number not above the previous one: dropped as a duplicate
  bad_stamp,            ///< nanosec >= 1e9: dropped
  scoring_failed,       ///< a model (plugin) failed while scoring; that model is dropped for the agent
  count_,
};
inline constexpr std::size_t kRejectionCount = static_cast<std::size_t>(Rejection::count_);
const char* to_string(Rejection reason);

/// One shard's counters. Written only by the shard's own thread (relaxed atomics, no locks on
/// the hot path); read by the status publisher.
struct ShardCounters {
  std::array<std::atomic<std::uint64_t>, kRejectionCount> rejected{};
  std::atomic<std::uint64_t> tracks{0};
  std::atomic<std::uint64_t> observations{0};
  std::atomic<std::uint64_t> estimates{0};
  std::atomic<std::uint64_t> detections{0};
  std::atomic<std::uint64_t> agents_evicted{0};
  std::atomic<std::uint64_t> agents_expired{0};
  std::atomic<std::uint64_t> episodes_started{0};
  std::atomic<std::uint32_t> agents{0};
  /// Agents' model sessions ended because their model left the catalogue (file deleted).
  std::atomic<std::uint64_t> sessions_ended_model_removed{0};

  void add(Rejection reason) {
    auto& counter = rejected[static_cast<std::size_t>(reason)];
    counter.store(counter.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
  void add_sessions_ended(std::uint64_t count) {
    if (count == 0) return;
    auto& counter = sessions_ended_model_removed;
    counter.store(counter.load(std::memory_order_relaxed) + count, std::memory_order_relaxed);
  }
  static void bump(std::atomic<std::uint64_t>& counter) {
    counter.store(counter.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
};

}  // namespace augur::server
