// track_intake.cpp: dds_takecdr, the admission checks and the routing of tracks to shards.
#include "track_intake.hpp"

#include <dds/ddsi/ddsi_serdata.h>

#include <algorithm>
#include <memory>
#include <string>

#include "agent_hash.hpp"
#include "latency_trace.hpp"
#include "track_frame_cdr.hpp"

namespace augur::server {

TrackIntake::TrackIntake(dds_entity_t reader, bool secured, InputCounters& counters,
                         std::size_t shards, InstanceShard instance)
    : reader_(reader),
      counters_(counters),
      shards_(std::max<std::size_t>(1, shards)),
      instance_(instance),
      sources_(secured) {}

int TrackIntake::take(std::int64_t woke_ns, std::vector<TrackBatch>& per_shard, int max_samples) {
  ddsi_serdata* samples[kBatch] = {};
  dds_sample_info_t infos[kBatch];
  const int count =
      dds_takecdr(reader_, samples, static_cast<std::uint32_t>(std::clamp(max_samples, 1, kBatch)),
                  infos, DDS_ANY_STATE);
  if (count <= 0) return 0;
  const std::int64_t taken_ns = trace::enabled() ? dds_time() : 0;
  for (int i = 0; i < count; ++i) {
    if (!infos[i].valid_data) {
      ddsi_serdata_unref(samples[i]);
      continue;
    }
    // The serialized bytes, encapsulation header included, in place when they are in one piece.
    const std::size_t size = ddsi_serdata_size(samples[i]);
    ddsrt_iovec_t ref{};
    ddsi_serdata* referenced = ddsi_serdata_to_ser_ref(samples[i], 0, size, &ref);
    const unsigned char* bytes = nullptr;
    if (referenced != nullptr && ref.iov_len == size) {
      bytes = static_cast<const unsigned char*>(ref.iov_base);
    } else {
      scratch_.resize(size);
      ddsi_serdata_to_ser(samples[i], 0, size, scratch_.data());
      bytes = scratch_.data();
    }
    const std::optional<TrackFrameCdr> frame = TrackFrameCdr::parse(bytes, size);
    if (!frame.has_value()) {
      // Cyclone checks a sample's CDR on receipt: this is not expected to happen.
      InputCounters::bump(counters_.samples_unreadable);
    } else if (admit_sample(frame->size(), frame->frame_id(), counters_)) {
      const auto frame_id = std::make_shared<const std::string>(frame->frame_id());
      const Stamp stamp{frame->stamp_sec(), frame->stamp_nanosec()};
      const std::uint64_t source = sources_.of(reader_, infos[i].publication_handle);
      std::uint64_t other_shards = 0;
      for (std::uint32_t k = 0; k < frame->size(); ++k) {
        const std::uint64_t agent_id = frame->agent_id(k);
        if (!instance_.owns(agent_id)) {
          ++other_shards;
          continue;
        }
        const std::uint32_t slot =
            frame->size() == 1
                ? trace::begin_taken(agent_id, infos[i].source_timestamp, woke_ns, taken_ns)
                : 0;
        per_shard[spread_agent_id(agent_id) % shards_].add(
            TrackInput{agent_id, frame->x(k), frame->y(k), frame->vx(k), frame->vy(k), stamp,
                       nullptr, slot, source},
            frame_id);
      }
      InputCounters::bump(counters_.tracks_received, frame->size() - other_shards);
      if (other_shards > 0) InputCounters::bump(counters_.tracks_other_shards, other_shards);
    }
    if (referenced != nullptr) ddsi_serdata_to_ser_unref(referenced, &ref);
    ddsi_serdata_unref(samples[i]);
  }
  return count;
}

}  // namespace augur::server
