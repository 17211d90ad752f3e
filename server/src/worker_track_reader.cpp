// worker_track_reader.cpp: creating a worker's track reader and waitset, and waiting on them.
#include "worker_track_reader.hpp"

#include "augur/dds/topics.hpp"
#include "latency_trace.hpp"

namespace augur::server {
namespace {

dds_entity_t create_tracks_reader(const dds::Participant& participant, std::int32_t max_samples) {
  const dds::Qos qos = dds::input_reader_qos(max_samples);
  return dds::check(
      dds_create_reader(participant.handle(),
                        participant.topic(&augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic),
                        qos.get(), nullptr),
      "dds_create_reader(tracks)");
}

}  // namespace

WorkerTrackReader::WorkerTrackReader(const dds::Participant& participant, std::size_t shard,
                                     std::size_t shards, std::int32_t max_samples, bool secured,
                                     InputCounters& counters, InstanceShard instance)
    : reader_(create_tracks_reader(participant, max_samples)),
      intake_(reader_, secured, counters, shards, shard, /*counts_samples=*/shard == 0, instance) {
  const dds_entity_t p = participant.handle();
  waitset_ = dds::check(dds_create_waitset(p), "dds_create_waitset(worker)");
  wakeup_ = dds::check(dds_create_guardcondition(p), "dds_create_guardcondition(worker)");
  dds::check_status(dds_waitset_attach(waitset_, wakeup_, 0), "dds_waitset_attach(worker guard)");
  const dds_entity_t condition =
      dds::check(dds_create_readcondition(reader_, DDS_ANY_STATE), "dds_create_readcondition");
  dds::check_status(dds_waitset_attach(waitset_, condition, reader_),
                    "dds_waitset_attach(worker tracks)");
}

WorkerTrackReader::~WorkerTrackReader() {
  // The participant deletes them too; deleting them here lets a pool end before augurd does.
  dds_delete(waitset_);
  dds_delete(wakeup_);
  dds_delete(reader_);
}

bool WorkerTrackReader::take(TrackBatch& batch) {
  return intake_.take_own(woke_ns_, batch) == TrackIntake::kBatch;
}

void WorkerTrackReader::wait(std::chrono::nanoseconds timeout) {
  dds_attach_t triggered[2];
  dds_waitset_wait(waitset_, triggered, 2, timeout.count());
  bool unused = false;
  dds_take_guardcondition(wakeup_, &unused);
  if (trace::enabled()) woke_ns_ = dds_time();
}

void WorkerTrackReader::wake() {
  dds_set_guardcondition(wakeup_, true);
}

}  // namespace augur::server
