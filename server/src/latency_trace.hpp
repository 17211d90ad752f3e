// latency_trace.hpp: optional per-event stage timestamps (augurd --latency-trace FILE) for the
// per-stage latency table.
#pragma once

#include <cstdint>
#include <string>

namespace augur::server::trace {

/// The stages of one input sample on its way to an estimate, in order. Times are DDS's
/// (dds_time(): CLOCK_REALTIME ns), the clock of the sample's source timestamp.
enum Stage : int {
  kSource,     ///< the writer's dds_write (the sample's source timestamp)
  kDelivered,  ///< stored in augurd's reader (data-available listener on the receive thread)
  kWoke,       ///< the ingest thread's waitset returned
  kTaken,      ///< dds_take returned the sample
  kDequeued,   ///< the shard starts on it (a worker's queue hop; = taken + ε with --workers 0)
  kEncoded,    ///< the encoder emitted the symbol (observations: = dequeued)
  kScored,     ///< every model has scored it
  kBuilt,      ///< the BehaviorEstimate is built (record and wire form)
  kWritten,    ///< dds_write of the estimate returned
  kStageCount
};

/// Turns tracing on with room for `capacity` input samples. Call before any thread starts;
/// without it every call below is a test of one global flag.
void enable(std::size_t capacity);
bool enabled();
/// A new record for one input sample of `agent_id`, or 0 (tracing off, or all slots used).
/// Only samples that carry one track or one observation are traced, so each record is
/// written by one worker.
std::uint32_t begin(std::uint64_t agent_id);
/// begin() with the times of a sample just taken: its source time, the taking thread's wake-up
/// and the take.
std::uint32_t begin_taken(std::uint64_t agent_id, std::int64_t source_ns, std::int64_t woke_ns,
                          std::int64_t taken_ns);
void set(std::uint32_t slot, Stage stage, std::int64_t ns);
/// The record the calling thread is working on (a shard sets it before it handles a sample).
void set_current(std::uint32_t slot);
/// Stamps `stage` of the calling thread's current record with dds_time().
void mark(Stage stage);
/// Called by the data-available listener with the time a sample was stored. The listener runs
/// after Cyclone has signalled the waitset, so the ingest thread may take the sample first; the
/// delivery time of a record is therefore resolved when the CSV is written: the first
/// listener call at or after the sample's source time, or the wake-up when that is earlier.
/// (Exact while one sample is in flight, as in the benchmark's latency runs.)
void note_delivery(std::int64_t ns);
/// Writes one CSV line per record that reached kWritten: agent, then every stage's time.
void write_csv(const std::string& path);

}  // namespace augur::server::trace
