// recognition_group.cpp: scoring one agent's events (symbols or feature vectors) under one
// encoder's models, in episodes or spotted in a continuous stream.
#include "recognition_group.hpp"

#include <algorithm>
#include <cmath>
#include <exception>

#include "augur/core/recognizer.hpp"
#include "latency_trace.hpp"

namespace augur::server {

RecognitionGroup::RecognitionGroup(std::string encoder_key, std::optional<EncoderSpec> encoder,
                                   const registry::Catalog& catalog,
                                   const RecognitionPolicy& recognition, double max_length_factor)
    : encoder_key_(std::move(encoder_key)),
      recognition_(recognition),
      max_length_factor_(max_length_factor) {
  raw_ = encoder_key_ == registry::kRawEncoderKey;
  if (encoder.has_value()) {
    channel_ = encoder->observation_channel();
    num_symbols_ = encoder->alphabet_size();
    if (encoder->tracks_based()) heading_encoder_.emplace(encoder->track);
    if (encoder->feature_based()) feature_encoder_.emplace(*encoder);
    encoder_spec_ = encoder;
  }
  restart(catalog, true);
}

void RecognitionGroup::open_spotter(const registry::Catalog& catalog) {
  auto models = catalog.with_encoder(encoder_key_);
  double longest = 0.0;
  for (const auto& model : models) longest = std::max(longest, model->entry().expected_length);
  const double factor = max_length_factor_ > 0.0 ? max_length_factor_ : 2.0;
  const int stop = heading_encoder_.has_value() ? encoder_spec_->track.stop_symbol() : -1;
  spotter_.emplace(recognition_, std::move(models), num_symbols_, stop,
                   static_cast<std::size_t>(std::ceil(factor * longest)));
}

void RecognitionGroup::close() {
  if (spotter_.has_value()) spotter_->close(detections_);
}

void RecognitionGroup::open_sessions(
    const std::vector<std::shared_ptr<const registry::Model>>& models, bool replay_history) {
  for (const auto& model : models) {
    try {
      Scored scored{model, model->create_session()};
      scored.session->set_prediction(registry::Prediction::on_demand);  // read for one model
      if (replay_history) {
        for (int symbol : history_) scored.session->observe(symbol);
      }
      models_.push_back(std::move(scored));
    } catch (const std::exception&) {
      ++pending_failures_;  // a plugin that cannot open a session is skipped for this agent
    }
  }
  std::sort(models_.begin(), models_.end(),
            [](const Scored& a, const Scored& b) { return a.model->name() < b.model->name(); });
}

void RecognitionGroup::restart(const registry::Catalog& catalog, bool reset_encoder) {
  if (recognition_.continuous() && !raw_) {
    close();
    ++episode_;
    length_ = 0;
    has_latest_ = false;
    revision_ = catalog.revision;
    open_spotter(catalog);
    if (reset_encoder && heading_encoder_.has_value()) heading_encoder_->reset();
    if (reset_encoder && feature_encoder_.has_value()) feature_encoder_->reset();
    return;
  }
  models_.clear();
  history_.clear();
  history_complete_ = true;
  length_ = 0;
  has_latest_ = false;
  ++episode_;
  revision_ = catalog.revision;
  open_sessions(catalog.with_encoder(encoder_key_), false);
  if (reset_encoder && heading_encoder_.has_value()) heading_encoder_->reset();
  if (reset_encoder && feature_encoder_.has_value()) feature_encoder_->reset();
  // Feature vectors are not kept, so a density model added mid-episode joins at the next one.
  history_complete_ = !feature_encoder_.has_value();
}

std::size_t RecognitionGroup::reconcile(const registry::Catalog& catalog) {
  if (catalog.revision == revision_) return 0;
  revision_ = catalog.revision;
  if (spotter_.has_value()) {
    // A changed model set closes what is under way; the stream goes on under the new set.
    const auto models = catalog.with_encoder(encoder_key_);
    if (models == spotter_->models()) return 0;
    const auto removed = static_cast<std::size_t>(
        std::count_if(spotter_->models().begin(), spotter_->models().end(),
                      [&](const auto& model) { return catalog.find(model->name()) == nullptr; }));
    close();
    open_spotter(catalog);
    return removed;
  }
  // Removed models stop being scored now.
  const std::size_t before = models_.size();
  models_.erase(std::remove_if(models_.begin(), models_.end(),
                               [&](const Scored& scored) {
                                 return catalog.find(scored.model->name()) == nullptr;
                               }),
                models_.end());
  const std::size_t removed = before - models_.size();
  // Added models join now (catching up on this episode) when the history allows it.
  std::vector<std::shared_ptr<const registry::Model>> added;
  for (const auto& model : catalog.with_encoder(encoder_key_)) {
    const bool present = std::any_of(models_.begin(), models_.end(), [&](const Scored& scored) {
      return scored.model->name() == model->name();
    });
    if (!present) added.push_back(model);
  }
  if (!added.empty() && history_complete_) open_sessions(added, true);
  return removed;
}

double RecognitionGroup::longest_expected_length() const {
  double longest = 0.0;
  for (const auto& scored : models_) {
    longest = std::max(longest, scored.model->entry().expected_length);
  }
  return longest;
}

EstimateSpan RecognitionGroup::observe_sample(const TrackSample& sample, const Stamp& stamp,
                                              const std::string& frame_id, std::uint64_t agent_id,
                                              const EpisodePolicy& policy,
                                              const registry::Catalog& catalog,
                                              std::uint64_t& scoring_failures) {
  if (heading_encoder_.has_value()) {
    if (const auto symbol = heading_encoder_->observe(sample)) {
      trace::mark(trace::kEncoded);
      if (spotter_.has_value()) {
        return {&spot(*symbol, nullptr, heading_encoder_->last_event(), stamp, frame_id, agent_id,
                      scoring_failures),
                1};
      }
      return {
          &observe_symbol(*symbol, stamp, frame_id, agent_id, policy, catalog, scoring_failures),
          1};
    }
    return {};
  }
  if (feature_encoder_.has_value()) {
    if (const auto features = feature_encoder_->observe(sample)) {
      trace::mark(trace::kEncoded);
      if (spotter_.has_value()) {
        return {&spot(-1, &*features, feature_encoder_->last_event(), stamp, frame_id, agent_id,
                      scoring_failures),
                1};
      }
      const auto feed = [&](registry::ScoringSession& session) {
        session.observe_features(features->data(), static_cast<std::size_t>(features->size()));
      };
      return {&score_event(feed, -1, stamp, frame_id, agent_id, policy, catalog, scoring_failures),
              1};
    }
    return {};
  }
  if (!raw_) return {};
  // Raw-sample plugins decide their own events; each one that fires gets its own estimate.
  std::size_t fired = 0;
  for (auto& scored : models_) {
    try {
      if (const auto score = scored.session->observe_sample(sample)) {
        // The session's current() is this score.
        estimate_sessions_.assign(1, scored.session.get());
        estimate_names_.assign(1, &scored.model->name());
        if (raw_estimates_.size() <= fired) raw_estimates_.resize(fired + 1);
        EstimateRecord& estimate = raw_estimates_[fired];
        fill_estimate(estimate, score->symbol, stamp, frame_id, agent_id);
        estimate.t = static_cast<std::uint32_t>(score->length);
        ++fired;
      }
    } catch (const std::exception&) {
      ++scoring_failures;
    }
  }
  if (fired > 0) {
    latest_ = raw_estimates_[fired - 1];
    has_latest_ = true;
  }
  return {raw_estimates_.data(), fired};
}

const EstimateRecord& RecognitionGroup::observe_symbol(int symbol, const Stamp& stamp,
                                                       const std::string& frame_id,
                                                       std::uint64_t agent_id,
                                                       const EpisodePolicy& policy,
                                                       const registry::Catalog& catalog,
                                                       std::uint64_t& scoring_failures) {
  if (spotter_.has_value()) {
    return spot(symbol, nullptr, std::nullopt, stamp, frame_id, agent_id, scoring_failures);
  }
  const auto feed = [symbol](registry::ScoringSession& session) { session.observe(symbol); };
  return score_event(feed, symbol, stamp, frame_id, agent_id, policy, catalog, scoring_failures);
}

template <class Feed>
const EstimateRecord& RecognitionGroup::score_event(const Feed& feed, int symbol,
                                                    const Stamp& stamp, const std::string& frame_id,
                                                    std::uint64_t agent_id,
                                                    const EpisodePolicy& policy,
                                                    const registry::Catalog& catalog,
                                                    std::uint64_t& scoring_failures) {
  const double longest = longest_expected_length();
  if (policy.max_length_factor > 0.0 && longest > 0.0 &&
      static_cast<double>(length_) >= std::ceil(policy.max_length_factor * longest)) {
    restart(catalog, false);  // the longest behavior should have ended long ago
  }

  auto score_all = [&]() {
    // A session that throws (a failing plugin) is dropped for the rest of this episode.
    for (std::size_t i = models_.size(); i-- > 0;) {
      try {
        feed(*models_[i].session);
      } catch (const std::exception&) {
        ++scoring_failures;
        models_.erase(models_.begin() + static_cast<std::ptrdiff_t>(i));
      }
    }
    estimate_sessions_.clear();
    for (const auto& scored : models_) estimate_sessions_.push_back(scored.session.get());
  };

  score_all();
  const std::vector<const registry::ScoringSession*>& sessions = estimate_sessions_;
  const bool none_fits = !sessions.empty() && std::all_of(sessions.begin(), sessions.end(),
                                                          [](const registry::ScoringSession* s) {
                                                            const double log_p = s->current().log_p;
                                                            return std::isinf(log_p) && log_p < 0;
                                                          });
  if (none_fits && policy.restart_when_no_model_fits && length_ > 0) {
    // The behavior being scored has ended: this symbol opens the next episode.
    restart(catalog, false);
    score_all();
  }
  trace::mark(trace::kScored);
  ++length_;
  if (symbol >= 0 && history_.size() < kMaxHistory) {
    history_.push_back(symbol);
  } else {
    history_complete_ = false;
  }
  scoring_failures += pending_failures_;
  pending_failures_ = 0;
  estimate_names_.clear();
  for (const auto& scored : models_) estimate_names_.push_back(&scored.model->name());
  fill_estimate(latest_, symbol, stamp, frame_id, agent_id);
  has_latest_ = true;
  latest_.hypothesis = episode_;
  return latest_;
}

const EstimateRecord& RecognitionGroup::spot(int symbol, const Eigen::VectorXd* features,
                                             const std::optional<EventTiming>& timing,
                                             const Stamp& stamp, const std::string& frame_id,
                                             std::uint64_t agent_id,
                                             std::uint64_t& scoring_failures) {
  SpotEvent& event = spot_event_;  // its feature vectors' storage is reused
  event.symbol = symbol;
  event.first_symbol = -1;
  event.is_stop = false;
  event.stamp = stamp;
  const double now = stamp.seconds();
  if (features != nullptr) {
    // A feature vector is a settled turn: a behavior may begin at it, as its first turn.
    event.features = *features;
    event.first_features = as_first_turn(*encoder_spec_, *features);
    event.first_symbol = -1;
  } else if (encoder_spec_.has_value() && encoder_spec_->tracks_based()) {
    const TrackEncoderParams& params = encoder_spec_->track;
    event.is_stop = symbol == params.stop_symbol();
    event.first_symbol = params.is_turn_symbol(symbol) ? params.as_first_turn(symbol) : -1;
  } else {
    event.first_symbol = symbol;  // an external encoder's behavior may begin at any symbol
  }
  if (timing.has_value()) {
    event.leg_start = timing->leg_start;
    event.leg_end = timing->leg_end;
    const bool turn = event.first_symbol >= 0 || features != nullptr;
    event.ended_before = turn ? timing->leg_end : timing->leg_start;
  } else {
    event.leg_start = event.leg_end = now;  // symbols without legs: the event is its stamp
    event.ended_before = length_ > 0 ? last_event_time_ : now;
  }
  last_event_time_ = now;

  const std::size_t first_new = detections_.size();
  spotter_->observe(event, detections_, scoring_failures);
  for (std::size_t i = first_new; i < detections_.size(); ++i) {
    detections_[i].agent_id = agent_id;
    detections_[i].frame_id = frame_id;
    detections_[i].encoder = encoder_name();
  }
  trace::mark(trace::kScored);
  ++length_;

  estimate_sessions_.clear();
  estimate_names_.clear();
  const Spotter::View* view = spotter_->leading();
  if (view != nullptr) {
    for (std::size_t i = 0; i < view->sessions.size(); ++i) {
      if (view->sessions[i] == nullptr) continue;
      estimate_sessions_.push_back(view->sessions[i]);
      estimate_names_.push_back(&spotter_->models()[i]->name());
    }
  }
  fill_estimate(latest_, symbol, stamp, frame_id, agent_id);
  has_latest_ = true;
  if (view != nullptr) {
    latest_.t = static_cast<std::uint32_t>(view->length);
    latest_.hypothesis = view->id;
  }
  return latest_;
}

void RecognitionGroup::fill_estimate(EstimateRecord& estimate, int symbol, const Stamp& stamp,
                                     const std::string& frame_id, std::uint64_t agent_id) {
  const std::vector<const registry::ScoringSession*>& sessions = estimate_sessions_;
  estimate.stamp = stamp;
  estimate.frame_id = frame_id;
  estimate.agent_id = agent_id;
  estimate.encoder = encoder_name();
  estimate.episode = episode_;
  estimate.t = static_cast<std::uint32_t>(length_);
  estimate.symbol = symbol >= 0 ? static_cast<std::uint32_t>(symbol) : kNoSymbol;
  estimate.hypothesis = 0;

  const std::size_t n = sessions.size();
  log_p_scratch_.resize(n);
  for (std::size_t i = 0; i < n; ++i) log_p_scratch_[i] = sessions[i]->current().log_p;
  posterior_scratch_.resize(n);
  exclusive_posterior(log_p_scratch_.data(), n, posterior_scratch_.data());
  const int best = most_likely(posterior_scratch_.data(), n);

  estimate.scores.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const registry::Score& score = sessions[i]->current();
    ModelScoreRecord& record = estimate.scores[i];
    record.model = *estimate_names_[i];
    record.log_p = score.log_p;
    record.posterior = posterior_scratch_[i];
    record.likelihood = score.likelihood;
    record.fraction = score.fraction;
    record.occurring = score.occurring;
    record.normalizer_exact = score.likelihood_exact;
  }
  if (best >= 0) {
    const auto b = static_cast<std::size_t>(best);
    estimate.most_likely = estimate.scores[b].model;
    estimate.most_likely_fraction = sessions[b]->current().fraction;
    sessions[b]->predict_next_symbol(estimate.next_symbol_probabilities);
  } else {
    estimate.most_likely.clear();
    estimate.most_likely_fraction = 0.0;
    estimate.next_symbol_probabilities.assign(static_cast<std::size_t>(std::max(num_symbols_, 0)),
                                              0.0);
  }
}

}  // namespace augur::server
