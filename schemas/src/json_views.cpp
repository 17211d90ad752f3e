// json_views.cpp: JSON renderings of the DDS messages, and the reverse for replay.
#include "augur/dds/json_views.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "augur/core/json_numbers.hpp"

namespace augur::dds {
namespace {

using nlohmann::json;

std::string text(const char* value) {
  return value == nullptr ? std::string() : std::string(value);
}

char* dup(const json& object, const char* key) {
  const auto it = object.find(key);
  const std::string value = (it == object.end() || it->is_null()) ? "" : it->get<std::string>();
  return dds_string_dup(value.c_str());
}

double number(const json& object, const char* key) {
  const auto it = object.find(key);
  return it == object.end() ? 0.0 : number_or_neg_inf(*it);
}

template <class T>
T integer(const json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return T{0};
  if (it->is_number_float()) {
    // Converting a double that T cannot hold is undefined: refused like a value of the wrong type.
    const double value = it->get<double>();
    const double below = static_cast<double>(std::numeric_limits<T>::min()) - 1.0;
    const double above = static_cast<double>(std::numeric_limits<T>::max()) + 1.0;
    if (!(value > below && value < above)) {
      throw json::out_of_range::create(
          406, std::string("\"") + key + "\" = " + it->dump() + " does not fit its integer type",
          &*it);
    }
  }
  return it->get<T>();
}

bool flag(const json& object, const char* key) {
  const auto it = object.find(key);
  return it != object.end() && it->get<bool>();
}

const json& array_at(const json& object, const char* key) {
  static const json empty = json::array();
  const auto it = object.find(key);
  return it == object.end() || it->is_null() ? empty : *it;
}

/// Allocates a sequence buffer of `count` zeroed elements that dds_sample_free releases.
template <class Sequence, class Element>
void allocate(Sequence& sequence, std::size_t count) {
  sequence._length = static_cast<uint32_t>(count);
  sequence._maximum = static_cast<uint32_t>(count);
  sequence._release = true;
  sequence._buffer =
      count == 0 ? nullptr : static_cast<Element*>(dds_alloc(sizeof(Element) * count));
  if (count > 0) std::memset(static_cast<void*>(sequence._buffer), 0, sizeof(Element) * count);
}

void time_from_json(const json& object, Time& time) {
  time.sec = integer<int32_t>(object, "sec");
  time.nanosec = integer<uint32_t>(object, "nanosec");
}

void header_from_json(const json& object, Header& header) {
  const auto stamp = object.find("stamp");
  if (stamp != object.end()) time_from_json(*stamp, header.stamp);
  header.frame_id = dup(object, "frame_id");
}

const json& header_of(const json& object) {
  static const json empty = json::object();
  const auto it = object.find("header");
  return it == object.end() ? empty : *it;
}

/// Fills `estimate`, whose strings and sequences the caller's OwnedSample frees.
void estimate_from_json(const json& object, BehaviorEstimate& estimate) {
  header_from_json(header_of(object), estimate.header);
  estimate.agent_id = integer<uint64_t>(object, "agent_id");
  estimate.encoder = dup(object, "encoder");
  estimate.episode = integer<uint64_t>(object, "episode");
  estimate.t = integer<uint32_t>(object, "t");
  estimate.symbol = integer<uint32_t>(object, "symbol");
  const json& scores = array_at(object, "scores");
  allocate<decltype(estimate.scores), ModelScore>(estimate.scores, scores.size());
  for (std::size_t i = 0; i < scores.size(); ++i) {
    ModelScore& score = estimate.scores._buffer[i];
    const json& item = scores[i];
    score.model = dup(item, "model");
    score.log_p = number(item, "log_p");
    score.posterior = number(item, "posterior");
    score.likelihood = number(item, "likelihood");
    score.fraction = number(item, "fraction");
    score.occurring = flag(item, "occurring");
    score.normalizer_exact = flag(item, "normalizer_exact");
  }
  estimate.most_likely = dup(object, "most_likely");
  estimate.most_likely_fraction = number(object, "most_likely_fraction");
  const json& next = array_at(object, "next_symbol_probabilities");
  allocate<decltype(estimate.next_symbol_probabilities), double>(estimate.next_symbol_probabilities,
                                                                 next.size());
  for (std::size_t i = 0; i < next.size(); ++i) {
    estimate.next_symbol_probabilities._buffer[i] = number_or_neg_inf(next[i]);
  }
  if (object.contains("hypothesis")) estimate.hypothesis = integer<uint64_t>(object, "hypothesis");
}

}  // namespace

Time time_from_seconds(double seconds) {
  double whole = std::floor(seconds);
  auto nanosec = static_cast<long long>(std::llround((seconds - whole) * 1e9));
  if (nanosec >= 1000000000LL) {
    whole += 1;
    nanosec -= 1000000000LL;
  }
  return Time{static_cast<std::int32_t>(whole), static_cast<std::uint32_t>(nanosec)};
}

json to_json(const Time& time) {
  return {{"sec", time.sec}, {"nanosec", time.nanosec}};
}

json to_json(const Header& header) {
  return {{"stamp", to_json(header.stamp)}, {"frame_id", text(header.frame_id)}};
}

json to_json(const TrackArray& frame) {
  json tracks = json::array();
  for (uint32_t i = 0; i < frame.tracks._length; ++i) {
    const Track& track = frame.tracks._buffer[i];
    json covariance = json::array();
    for (double value : track.covariance) covariance.push_back(json_number(value));
    tracks.push_back({{"agent_id", track.agent_id},
                      {"x", json_number(track.x)},
                      {"y", json_number(track.y)},
                      {"vx", json_number(track.vx)},
                      {"vy", json_number(track.vy)},
                      {"covariance", covariance}});
  }
  return {{"header", to_json(frame.header)}, {"tracks", tracks}};
}

json to_json(const ObservationArray& batch) {
  json observations = json::array();
  for (uint32_t i = 0; i < batch.observations._length; ++i) {
    const Observation& observation = batch.observations._buffer[i];
    observations.push_back({{"agent_id", observation.agent_id},
                            {"encoder", text(observation.encoder)},
                            {"symbol", observation.symbol},
                            {"sequence_number", observation.sequence_number},
                            {"stamp", to_json(observation.stamp)}});
  }
  return {{"header", to_json(batch.header)}, {"observations", observations}};
}

json to_json(const BehaviorEstimate& estimate) {
  json scores = json::array();
  for (uint32_t i = 0; i < estimate.scores._length; ++i) {
    const ModelScore& score = estimate.scores._buffer[i];
    scores.push_back({{"model", text(score.model)},
                      {"log_p", json_number(score.log_p)},
                      {"posterior", json_number(score.posterior)},
                      {"likelihood", json_number(score.likelihood)},
                      {"fraction", json_number(score.fraction)},
                      {"occurring", score.occurring},
                      {"normalizer_exact", score.normalizer_exact}});
  }
  json next = json::array();
  for (uint32_t i = 0; i < estimate.next_symbol_probabilities._length; ++i) {
    next.push_back(json_number(estimate.next_symbol_probabilities._buffer[i]));
  }
  return {{"header", to_json(estimate.header)},
          {"agent_id", estimate.agent_id},
          {"encoder", text(estimate.encoder)},
          {"episode", estimate.episode},
          {"t", estimate.t},
          {"symbol", estimate.symbol},
          {"scores", scores},
          {"most_likely", text(estimate.most_likely)},
          {"most_likely_fraction", json_number(estimate.most_likely_fraction)},
          {"next_symbol_probabilities", next},
          {"hypothesis", estimate.hypothesis}};
}

json to_json(const BehaviorEstimateArray& estimates) {
  json elements = json::array();
  for (uint32_t i = 0; i < estimates.estimates._length; ++i) {
    elements.push_back(to_json(estimates.estimates._buffer[i]));
  }
  return {{"header", to_json(estimates.header)}, {"estimates", elements}};
}

json to_json(const BehaviorDetection& detection) {
  return {{"header", to_json(detection.header)},
          {"agent_id", detection.agent_id},
          {"encoder", text(detection.encoder)},
          {"behavior", text(detection.behavior)},
          {"hypothesis", detection.hypothesis},
          {"state", text(detection.state)},
          {"start", to_json(detection.start)},
          {"end", to_json(detection.end)},
          {"t", detection.t},
          {"likelihood", json_number(detection.likelihood)},
          {"posterior", json_number(detection.posterior)},
          {"confidence", json_number(detection.confidence)}};
}

json to_json(const TruthSegment& segment) {
  return {{"header", to_json(segment.header)}, {"agent", segment.agent},
          {"track_id", segment.track_id},      {"behavior", text(segment.behavior)},
          {"start", to_json(segment.start)},   {"end", to_json(segment.end)}};
}

json to_json(const ModelCatalog& catalog) {
  json models = json::array();
  for (uint32_t i = 0; i < catalog.models._length; ++i) {
    const ModelInfo& info = catalog.models._buffer[i];
    const std::string error = text(info.error);
    models.push_back({{"name", text(info.name)},
                      {"version", text(info.version)},
                      {"source", text(info.source)},
                      {"kind", text(info.kind)},
                      {"status", text(info.status)},
                      {"error", error.empty() ? json(nullptr) : json(error)},
                      {"description", text(info.description)},
                      {"n_states", info.n_states},
                      {"n_symbols", info.n_symbols},
                      {"expected_length", json_number(info.expected_length)},
                      {"threshold", json_number(info.threshold)},
                      {"encoder", text(info.encoder)},
                      {"load_time", to_json(info.load_time)}});
  }
  return {{"header", to_json(catalog.header)}, {"revision", catalog.revision}, {"models", models}};
}

json to_json(const DaemonStatus& status) {
  json rejected = json::object();
  for (uint32_t i = 0; i < status.rejected._length; ++i) {
    rejected[text(status.rejected._buffer[i].name)] = status.rejected._buffer[i].value;
  }
  json sessions_ended = json::object();
  for (uint32_t i = 0; i < status.sessions_ended._length; ++i) {
    sessions_ended[text(status.sessions_ended._buffer[i].name)] =
        status.sessions_ended._buffer[i].value;
  }
  return {{"header", to_json(status.header)},
          {"uptime_s", json_number(status.uptime_s)},
          {"models_loaded", status.models_loaded},
          {"model_errors", status.model_errors},
          {"agents", status.agents},
          {"max_agents", status.max_agents},
          {"agents_evicted", status.agents_evicted},
          {"agents_expired", status.agents_expired},
          {"tracks_received", status.tracks_received},
          {"observations_received", status.observations_received},
          {"estimates_published", status.estimates_published},
          {"track_rate_hz", json_number(status.track_rate_hz)},
          {"estimate_rate_hz", json_number(status.estimate_rate_hz)},
          {"rejected", rejected},
          {"sessions_ended", sessions_ended}};
}

void from_json(const json& object, OwnedSample<TrackArray>& owned) {
  TrackArray& frame = owned.get();
  header_from_json(header_of(object), frame.header);
  const json& tracks = array_at(object, "tracks");
  allocate<decltype(frame.tracks), Track>(frame.tracks, tracks.size());
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    Track& track = frame.tracks._buffer[i];
    const json& item = tracks[i];
    track.agent_id = integer<uint64_t>(item, "agent_id");
    track.x = number(item, "x");
    track.y = number(item, "y");
    track.vx = number(item, "vx");
    track.vy = number(item, "vy");
    const json& covariance = array_at(item, "covariance");
    for (std::size_t k = 0; k < 16 && k < covariance.size(); ++k) {
      track.covariance[k] = number_or_neg_inf(covariance[k]);
    }
  }
}

void from_json(const json& object, OwnedSample<ObservationArray>& owned) {
  ObservationArray& batch = owned.get();
  header_from_json(header_of(object), batch.header);
  const json& observations = array_at(object, "observations");
  allocate<decltype(batch.observations), Observation>(batch.observations, observations.size());
  for (std::size_t i = 0; i < observations.size(); ++i) {
    Observation& observation = batch.observations._buffer[i];
    const json& item = observations[i];
    observation.agent_id = integer<uint64_t>(item, "agent_id");
    observation.encoder = dup(item, "encoder");
    observation.symbol = integer<uint32_t>(item, "symbol");
    observation.sequence_number = integer<uint64_t>(item, "sequence_number");
    const auto stamp = item.find("stamp");
    if (stamp != item.end()) time_from_json(*stamp, observation.stamp);
  }
}

void from_json(const json& object, OwnedSample<BehaviorEstimate>& owned) {
  estimate_from_json(object, owned.get());
}

void from_json(const json& object, OwnedSample<BehaviorEstimateArray>& owned) {
  BehaviorEstimateArray& array = owned.get();
  header_from_json(header_of(object), array.header);
  const json& estimates = array_at(object, "estimates");
  allocate<decltype(array.estimates), BehaviorEstimate>(array.estimates, estimates.size());
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    estimate_from_json(estimates[i], array.estimates._buffer[i]);
  }
}

void from_json(const json& object, OwnedSample<BehaviorDetection>& owned) {
  BehaviorDetection& detection = owned.get();
  header_from_json(header_of(object), detection.header);
  detection.agent_id = integer<uint64_t>(object, "agent_id");
  detection.encoder = dup(object, "encoder");
  detection.behavior = dup(object, "behavior");
  detection.hypothesis = integer<uint64_t>(object, "hypothesis");
  detection.state = dup(object, "state");
  const auto start = object.find("start");
  if (start != object.end()) time_from_json(*start, detection.start);
  const auto end = object.find("end");
  if (end != object.end()) time_from_json(*end, detection.end);
  detection.t = integer<uint32_t>(object, "t");
  detection.likelihood = number(object, "likelihood");
  detection.posterior = number(object, "posterior");
  detection.confidence = number(object, "confidence");
}

void from_json(const json& object, OwnedSample<TruthSegment>& owned) {
  TruthSegment& segment = owned.get();
  header_from_json(header_of(object), segment.header);
  segment.agent = integer<uint32_t>(object, "agent");
  segment.track_id = integer<uint64_t>(object, "track_id");
  segment.behavior = dup(object, "behavior");
  const auto start = object.find("start");
  if (start != object.end()) time_from_json(*start, segment.start);
  const auto end = object.find("end");
  if (end != object.end()) time_from_json(*end, segment.end);
}

void from_json(const json& object, OwnedSample<ModelCatalog>& owned) {
  ModelCatalog& catalog = owned.get();
  header_from_json(header_of(object), catalog.header);
  catalog.revision = integer<uint64_t>(object, "revision");
  const json& models = array_at(object, "models");
  allocate<decltype(catalog.models), ModelInfo>(catalog.models, models.size());
  for (std::size_t i = 0; i < models.size(); ++i) {
    ModelInfo& info = catalog.models._buffer[i];
    const json& item = models[i];
    info.name = dup(item, "name");
    info.version = dup(item, "version");
    info.description = dup(item, "description");
    info.source = dup(item, "source");
    info.kind = dup(item, "kind");
    info.n_states = integer<uint32_t>(item, "n_states");
    info.n_symbols = integer<uint32_t>(item, "n_symbols");
    info.expected_length = number(item, "expected_length");
    info.threshold = number(item, "threshold");
    info.encoder = dup(item, "encoder");
    info.status = dup(item, "status");
    info.error = dup(item, "error");
    const auto load_time = item.find("load_time");
    if (load_time != item.end()) time_from_json(*load_time, info.load_time);
  }
}

}  // namespace augur::dds
