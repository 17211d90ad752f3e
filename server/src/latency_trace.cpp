// latency_trace.cpp: a fixed table of stage timestamps filled by the ingest and worker threads.
#include "latency_trace.hpp"

#include <dds/dds.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <fstream>
#include <vector>

namespace augur::server::trace {
namespace {

struct Record {
  std::uint64_t agent_id = 0;
  std::array<std::int64_t, kStageCount> ns{};
};

bool g_enabled = false;
std::vector<Record> g_records;  // slot 0 is never used
std::atomic<std::uint32_t> g_next_slot{1};
std::vector<std::int64_t> g_deliveries;  // listener calls, in order
std::atomic<std::size_t> g_next_delivery{0};
thread_local std::uint32_t t_current = 0;

}  // namespace

void enable(std::size_t capacity) {
  g_records.assign(capacity + 1, Record{});
  g_deliveries.assign(capacity, 0);
  g_enabled = true;
}

bool enabled() {
  return g_enabled;
}

std::uint32_t begin(std::uint64_t agent_id) {
  if (!g_enabled) return 0;
  const std::uint32_t slot = g_next_slot.fetch_add(1, std::memory_order_relaxed);
  if (slot >= g_records.size()) return 0;
  g_records[slot].agent_id = agent_id;
  return slot;
}

std::uint32_t begin_taken(std::uint64_t agent_id, std::int64_t source_ns, std::int64_t woke_ns,
                          std::int64_t taken_ns) {
  const std::uint32_t slot = begin(agent_id);
  set(slot, kSource, source_ns);
  set(slot, kWoke, woke_ns);
  set(slot, kTaken, taken_ns);
  return slot;
}

void set(std::uint32_t slot, Stage stage, std::int64_t ns) {
  if (slot != 0) g_records[slot].ns[stage] = ns;
}

void set_current(std::uint32_t slot) {
  t_current = slot;
}

void mark(Stage stage) {
  if (t_current != 0) g_records[t_current].ns[stage] = dds_time();
}

void note_delivery(std::int64_t ns) {
  const std::size_t index = g_next_delivery.fetch_add(1, std::memory_order_relaxed);
  if (index < g_deliveries.size()) g_deliveries[index] = ns;
}

void write_csv(const std::string& path) {
  std::ofstream out(path);
  out << "agent,source,delivered,woke,taken,dequeued,encoded,scored,built,written\n";
  const std::size_t used = std::min<std::size_t>(g_next_slot.load(), g_records.size());
  const std::size_t deliveries = std::min(g_next_delivery.load(), g_deliveries.size());
  std::vector<std::int64_t> delivered(g_deliveries.begin(),
                                      g_deliveries.begin() + static_cast<long>(deliveries));
  std::sort(delivered.begin(), delivered.end());  // listener threads may interleave
  for (std::size_t slot = 1; slot < used; ++slot) {
    Record record = g_records[slot];
    if (record.ns[kWritten] == 0) continue;
    const auto first = std::lower_bound(delivered.begin(), delivered.end(), record.ns[kSource]);
    record.ns[kDelivered] =
        first == delivered.end() ? record.ns[kWoke] : std::min(*first, record.ns[kWoke]);
    out << record.agent_id;
    for (const std::int64_t ns : record.ns) out << ',' << ns;
    out << '\n';
  }
}

}  // namespace augur::server::trace
