// null_echo.cpp: the latency floor for augurd_bench: a process that does what augurd does on DDS
// and nothing else. It reads TrackArray_ on rt/augur/tracks with augurd's input QoS and, for every
// frame, writes one BehaviorEstimate_ (the frame's first agent, no scores) on rt/augur/likelihoods
// with augurd's estimate QoS, from a waitset on one thread, as augurd's ingest thread does with
// --workers 0. Everything augurd_bench measures above this is augurd's own work.
//
// Usage: augur_null_echo DOMAIN   (stops on SIGTERM or SIGINT; DDS on the loopback config)
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"

namespace {

std::atomic<bool> stopping{false};

void request_stop(int) {
  stopping = true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: augur_null_echo DOMAIN\n");
    return 2;
  }
  namespace dds = augur::dds;
  signal(SIGTERM, request_stop);
  signal(SIGINT, request_stop);
  const dds::Participant participant(static_cast<std::uint32_t>(std::atoi(argv[1])), "");
  const dds::Qos input = dds::input_stream_qos();
  const dds::Qos estimates = dds::estimate_writer_qos();
  const dds_entity_t reader = dds::check(
      dds_create_reader(participant.handle(),
                        participant.topic(&augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic),
                        input.get(), nullptr),
      "dds_create_reader(tracks)");
  const dds_entity_t writer = dds::check(
      dds_create_writer(
          participant.handle(),
          participant.topic(&augur_msgs_msg_dds__BehaviorEstimate__desc, dds::kLikelihoodsTopic),
          estimates.get(), nullptr),
      "dds_create_writer(likelihoods)");
  const dds_entity_t waitset = dds_create_waitset(participant.handle());
  dds_waitset_attach(waitset, dds_create_readcondition(reader, DDS_ANY_STATE), 0);
  std::string most_likely;
  std::string encoder = "null_echo";
  while (!stopping) {
    dds_waitset_wait(waitset, nullptr, 0, DDS_MSECS(100));
    constexpr int kBatch = 64;
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int count = dds_take(reader, samples, infos, kBatch, kBatch);
    for (int i = 0; i < count; ++i) {
      if (!infos[i].valid_data) continue;
      const auto& frame = *static_cast<const dds::TrackArray*>(samples[i]);
      dds::BehaviorEstimate estimate{};
      estimate.header = frame.header;
      estimate.agent_id = frame.tracks._length > 0 ? frame.tracks._buffer[0].agent_id : 0;
      estimate.encoder = encoder.data();
      estimate.most_likely = most_likely.data();
      dds_write(writer, &estimate);
    }
    if (count > 0) dds_return_loan(reader, samples, count);
  }
  return 0;
}
