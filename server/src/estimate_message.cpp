// estimate_message.cpp: zero-copy C views of estimates and detections, and their JSON.
#include "estimate_message.hpp"

#include <cmath>

#include "augur/dds/json_views.hpp"

namespace augur::server {
namespace {
dds::Time to_time(const Stamp& stamp) {
  return dds::Time{stamp.sec, stamp.nanosec};
}
}  // namespace

Stamp Stamp::from_seconds(double seconds) {
  if (!(seconds > 0.0)) return {};
  const double whole = std::floor(seconds);
  auto nanosec = static_cast<std::uint32_t>(std::llround((seconds - whole) * 1e9));
  auto sec = static_cast<std::int32_t>(whole);
  if (nanosec >= 1000000000u) {
    nanosec -= 1000000000u;
    ++sec;
  }
  return {sec, nanosec};
}

void EstimateMessage::assign(const EstimateRecord& record) {
  message_.header.stamp.sec = record.stamp.sec;
  message_.header.stamp.nanosec = record.stamp.nanosec;
  message_.header.frame_id = c_text(record.frame_id);
  message_.agent_id = record.agent_id;
  message_.encoder = c_text(record.encoder);
  message_.episode = record.episode;
  message_.t = record.t;
  message_.symbol = record.symbol;
  scores_.resize(record.scores.size());
  for (std::size_t i = 0; i < record.scores.size(); ++i) {
    const ModelScoreRecord& score = record.scores[i];
    scores_[i] = dds::ModelScore{c_text(score.model),   score.log_p,    score.posterior,
                                 score.likelihood,      score.fraction, score.occurring,
                                 score.normalizer_exact};
  }
  message_.scores._buffer = scores_.data();
  message_.scores._length = static_cast<uint32_t>(scores_.size());
  message_.scores._maximum = message_.scores._length;
  message_.scores._release = false;
  message_.most_likely = c_text(record.most_likely);
  message_.most_likely_fraction = record.most_likely_fraction;
  message_.next_symbol_probabilities._buffer =
      const_cast<double*>(record.next_symbol_probabilities.data());
  message_.next_symbol_probabilities._length =
      static_cast<uint32_t>(record.next_symbol_probabilities.size());
  message_.next_symbol_probabilities._maximum = message_.next_symbol_probabilities._length;
  message_.next_symbol_probabilities._release = false;
  message_.hypothesis = record.hypothesis;
}

DetectionMessage::DetectionMessage(const DetectionRecord& record) {
  message_.header.stamp = to_time(record.stamp);
  message_.header.frame_id = c_text(record.frame_id);
  message_.agent_id = record.agent_id;
  message_.encoder = c_text(record.encoder);
  message_.behavior = c_text(record.behavior);
  message_.hypothesis = record.hypothesis;
  message_.state = c_text(record.state);
  message_.start = to_time(record.start);
  message_.end = to_time(record.end);
  message_.t = record.t;
  message_.likelihood = record.likelihood;
  message_.posterior = record.posterior;
  message_.confidence = record.confidence;
}

nlohmann::json to_json(const EstimateRecord& record) {
  return dds::to_json(EstimateMessage(record).get());
}

}  // namespace augur::server
