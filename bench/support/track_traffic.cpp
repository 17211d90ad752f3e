// track_traffic.cpp: synthetic track frames and the bench side of augurd's topics.
#include "track_traffic.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "augur/dds/qos.hpp"

namespace augur::bench {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

std::pair<double, double> velocity(std::uint64_t agent, std::uint64_t frame, std::uint64_t period) {
  const std::uint64_t leg = frame / period;
  const double heading =
      static_cast<double>(agent % 36) * 10.0 * kPi / 180.0 + (leg % 2 == 0 ? 0.0 : kPi / 2);
  return {0.5 * std::cos(heading), 0.5 * std::sin(heading)};
}

dds::TrackArray frame_of(std::vector<dds::Track>& storage, double stamp) {
  dds::TrackArray frame{};
  frame.header.stamp.sec = static_cast<int32_t>(std::floor(stamp));
  frame.header.stamp.nanosec =
      static_cast<uint32_t>(std::lround((stamp - std::floor(stamp)) * 1e9)) % 1000000000u;
  frame.header.frame_id = const_cast<char*>("map");
  frame.tracks._buffer = storage.data();
  frame.tracks._length = static_cast<uint32_t>(storage.size());
  frame.tracks._maximum = frame.tracks._length;
  return frame;
}

Endpoints connect(const dds::Participant& participant, EstimateForm form) {
  using namespace std::chrono_literals;
  const dds::Qos input = dds::input_stream_qos();
  const dds::Qos lossless = dds::lossless_reader_qos();
  Endpoints endpoints{};
  endpoints.tracks_writer = dds::check(
      dds_create_writer(participant.handle(),
                        participant.topic(&augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic),
                        input.get(), nullptr),
      "writer");
  endpoints.form = form;
  endpoints.estimates_reader = dds::check(
      dds_create_reader(participant.handle(),
                        form == EstimateForm::arrays
                            ? participant.topic(&augur_msgs_msg_dds__BehaviorEstimateArray__desc,
                                                dds::kLikelihoodArraysTopic)
                            : participant.topic(&augur_msgs_msg_dds__BehaviorEstimate__desc,
                                                dds::kLikelihoodsTopic),
                        lossless.get(), nullptr),
      "reader");
  endpoints.waitset = dds_create_waitset(participant.handle());
  dds_waitset_attach(endpoints.waitset,
                     dds_create_readcondition(endpoints.estimates_reader, DDS_ANY_STATE), 0);
  const auto deadline = std::chrono::steady_clock::now() + 15s;
  while (std::chrono::steady_clock::now() < deadline) {
    dds_publication_matched_status_t pub{};
    dds_subscription_matched_status_t sub{};
    dds_get_publication_matched_status(endpoints.tracks_writer, &pub);
    dds_get_subscription_matched_status(endpoints.estimates_reader, &sub);
    if (pub.current_count > 0 && sub.current_count > 0) break;
    std::this_thread::sleep_for(10ms);
  }
  std::this_thread::sleep_for(500ms);
  return endpoints;
}

namespace {
double seconds_of(const dds::Time& stamp) {
  return stamp.sec + 1e-9 * stamp.nanosec;
}

/// Takes every sample of `Sample` that `reader` holds; `estimates_in(sample)` says how many
/// estimates one holds.
template <class Sample, class Count>
Taken take_every(dds_entity_t reader, const Count& estimates_in) {
  constexpr int kBatch = 256;
  Taken taken_all;
  while (true) {
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int taken = dds_take(reader, samples, infos, kBatch, kBatch);
    if (taken <= 0) break;
    const std::int64_t now = dds_time();
    for (int i = 0; i < taken; ++i) {
      if (!infos[i].valid_data) continue;
      const auto& sample = *static_cast<const Sample*>(samples[i]);
      taken_all.count += estimates_in(sample);
      ++taken_all.samples;
      taken_all.source_ns = infos[i].source_timestamp;
      taken_all.received_ns = now;
      // An array's header stamp is the latest of its estimates' stamps.
      taken_all.latest_stamp_s =
          std::max(taken_all.latest_stamp_s, seconds_of(sample.header.stamp));
    }
    dds_return_loan(reader, samples, taken);
    if (taken < kBatch) break;
  }
  return taken_all;
}
}  // namespace

Taken take_all(dds_entity_t reader) {
  return take_every<dds::BehaviorEstimate>(reader, [](const dds::BehaviorEstimate&) { return 1u; });
}

Taken take_all(const Endpoints& endpoints) {
  if (endpoints.form == EstimateForm::single) return take_all(endpoints.estimates_reader);
  return take_every<dds::BehaviorEstimateArray>(
      endpoints.estimates_reader,
      [](const dds::BehaviorEstimateArray& array) { return array.estimates._length; });
}

}  // namespace augur::bench
