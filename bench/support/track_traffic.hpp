// track_traffic.hpp: what the augurd benchmarks send and receive: synthetic track frames, the
// bench side's DDS endpoints on augurd's topics, and taking its estimates.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "augur/dds/participant.hpp"
#include "augur/dds/topics.hpp"

namespace augur::bench {

constexpr double kFrameStep = 0.1;  // s of sensor time between frames

/// Agent `agent`'s velocity in frame `frame`: straight legs of `period` frames, turning ±90°.
std::pair<double, double> velocity(std::uint64_t agent, std::uint64_t frame, std::uint64_t period);

/// A TrackArray over `storage` (not copied) stamped `stamp` seconds, frame id "map".
dds::TrackArray frame_of(std::vector<dds::Track>& storage, double stamp);

/// Which of augurd's estimate topics the bench reads.
enum class EstimateForm {
  single,  ///< rt/augur/likelihoods, one BehaviorEstimate_ per sample
  arrays,  ///< rt/augur/likelihood_arrays, one BehaviorEstimateArray_ per worker per input message
};

/// The bench's side of augurd's topics: a track writer with the input QoS and a lossless
/// estimate reader (of `form`), with a waitset on its data.
struct Endpoints {
  dds_entity_t tracks_writer;
  dds_entity_t estimates_reader;
  dds_entity_t waitset;
  EstimateForm form = EstimateForm::single;
};

/// Creates the endpoints and waits (up to 15 s) until both have matched augurd, then 500 ms
/// for augurd to load its models and publish its catalogue.
Endpoints connect(const dds::Participant& participant, EstimateForm form = EstimateForm::single);

/// What take_all found: how many estimates (and samples: arrays hold several), and for the last
/// one its writer's source timestamp, the time it was taken here (dds_time(), ns) and the latest
/// sensor stamp among them (s).
struct Taken {
  std::size_t count = 0;
  std::size_t samples = 0;
  std::int64_t source_ns = 0;
  std::int64_t received_ns = 0;
  double latest_stamp_s = 0;
};

/// Takes every estimate `reader` holds (a reader of rt/augur/likelihoods).
Taken take_all(dds_entity_t reader);
/// Takes every estimate the endpoints' reader holds, in either form.
Taken take_all(const Endpoints& endpoints);

}  // namespace augur::bench
