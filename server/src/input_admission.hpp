// input_admission.hpp: the size limits every input sample meets before anything is copied out of
// it, and the counters of what they rejected.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "augur/dds/input_limits.hpp"

namespace augur::server {

/// The most tracks in one TrackArray, or observations in one ObservationArray, augurd accepts:
/// a sensor frame holds tens or hundreds. A larger sample is dropped whole before anything is
/// copied out of it (counted as sample_too_large), so that a hostile or broken writer cannot
/// make augurd copy and queue millions of entries. 4,096 tracks (688 KB) fit in Cyclone's
/// sample limit (dds::kMaxSampleBytes, 1 MiB), so this check is what a frame of 4,097 to about
/// 6,000 tracks meets; a larger one never reaches augurd (Cyclone drops it on receipt).
inline constexpr std::uint32_t kMaxEntriesPerSample = 4096;
static_assert(std::uint64_t{kMaxEntriesPerSample} * 168 + 512 < dds::kMaxSampleBytes,
              "a TrackArray of kMaxEntriesPerSample tracks (168 bytes each, a 256-byte frame id) "
              "must fit in Cyclone's sample limit, or sample_too_large could never be counted");
/// The longest frame_id or observation channel augurd accepts (bytes); longer: string_too_long.
inline constexpr std::size_t kMaxInputStringBytes = 256;

/// True when `value` (NUL-terminated, may be null) is longer than kMaxInputStringBytes; reads at
/// most one byte past the limit.
inline bool too_long(const char* value) {
  return value != nullptr && ::strnlen(value, kMaxInputStringBytes + 1) > kMaxInputStringBytes;
}

/// What augurd's input readers (on the ingest thread, or on Cyclone's receive thread with
/// listener intake) received and rejected; atomic, since the main thread reads them for the
/// status.
struct InputCounters {
  std::atomic<std::uint64_t> tracks_received{0};
  std::atomic<std::uint64_t> observations_received{0};
  /// Tracks and observations of agents another augurd instance owns (config "shard"): dropped
  /// where they are read, neither received nor rejected here.
  std::atomic<std::uint64_t> tracks_other_shards{0};
  std::atomic<std::uint64_t> observations_other_shards{0};
  std::atomic<std::uint64_t> samples_too_large{0};   // more than kMaxEntriesPerSample entries
  std::atomic<std::uint64_t> strings_too_long{0};    // frame_id or channel too long
  std::atomic<std::uint64_t> samples_unreadable{0};  // serialized tracks TrackFrameCdr rejected
  /// Input samples taken by the readers' listener on Cyclone's receive thread (config
  /// "listener_intake") rather than by the ingest thread.
  std::atomic<std::uint64_t> samples_taken_on_listener{0};

  static void bump(std::atomic<std::uint64_t>& counter, std::uint64_t by = 1) {
    counter.fetch_add(by, std::memory_order_relaxed);
  }
};

/// False (and counted in `counters`) for a sample with more than kMaxEntriesPerSample entries or
/// an over-long frame_id: it is dropped whole.
inline bool admit_sample(std::uint32_t entries, const char* frame_id, InputCounters& counters) {
  if (entries > kMaxEntriesPerSample) {
    InputCounters::bump(counters.samples_too_large);
    return false;
  }
  if (too_long(frame_id)) {
    InputCounters::bump(counters.strings_too_long);
    return false;
  }
  return true;
}

}  // namespace augur::server
