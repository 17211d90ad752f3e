// spotter.cpp: hypotheses at candidate starts, a filler model, and the instance life cycle.
#include "spotter.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>

#include "augur/core/density_algorithms.hpp"
#include "augur/core/recognizer.hpp"
#include "augur/dds/topics.hpp"

namespace augur::server {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();
/// Share of the uniform distribution mixed into the filler, so that no symbol is impossible to it.
constexpr double kFillerUniformShare = 0.01;

double logistic(double x) {
  return 1.0 / (1.0 + std::exp(-x));
}

/// log f(o): the mean emission row over every state of every model with HMM parameters, mixed
/// with a little of the uniform distribution; uniform when no model has parameters.
std::vector<double> filler_log_distribution(
    const std::vector<std::shared_ptr<const registry::Model>>& models, int num_symbols) {
  const auto m = static_cast<std::size_t>(std::max(num_symbols, 1));
  std::vector<double> mean(m, 0.0);
  double states = 0.0;
  for (const auto& model : models) {
    const auto& behavior = model->behavior_model();
    if (behavior == nullptr || behavior->hmm.B().cols() != static_cast<Eigen::Index>(m)) continue;
    const Eigen::MatrixXd& b = behavior->hmm.B();
    for (Eigen::Index j = 0; j < b.rows(); ++j) {
      for (std::size_t o = 0; o < m; ++o) mean[o] += b(j, static_cast<Eigen::Index>(o));
    }
    states += static_cast<double>(b.rows());
  }
  std::vector<double> log_f(m);
  for (std::size_t o = 0; o < m; ++o) {
    const double uniform = 1.0 / static_cast<double>(m);
    const double f = states > 0.0 ? (1.0 - kFillerUniformShare) * mean[o] / states +
                                        kFillerUniformShare * uniform
                                  : uniform;
    log_f[o] = std::log(f);
  }
  return log_f;
}

/// The density models among `models` (those that take feature vectors).
std::vector<std::shared_ptr<const DensityBehaviorModel>> density_models(
    const std::vector<std::shared_ptr<const registry::Model>>& models) {
  std::vector<std::shared_ptr<const DensityBehaviorModel>> densities;
  for (const auto& model : models) {
    if (model->density_model() != nullptr) densities.push_back(model->density_model());
  }
  return densities;
}

double log_sum_exp(const std::vector<double>& values) {
  const double top = *std::max_element(values.begin(), values.end());
  if (std::isinf(top)) return top;
  double sum = 0.0;
  for (double value : values) sum += std::exp(value - top);
  return top + std::log(sum);
}

}  // namespace

Spotter::Spotter(const RecognitionPolicy& policy,
                 std::vector<std::shared_ptr<const registry::Model>> models, int num_symbols,
                 int stop_symbol, std::size_t max_length)
    : policy_(policy),
      models_(std::move(models)),
      num_symbols_(num_symbols),
      stop_symbol_(stop_symbol),
      max_length_(std::max<std::size_t>(max_length, 2)),
      filler_log_f_(filler_log_distribution(models_, num_symbols)),
      filler_densities_(density_models(models_)),
      instances_(models_.size()) {
  banks_.resize(models_.size());
  for (std::size_t i = 0; i < models_.size(); ++i) {
    // A symbol model file's filter is core's own (what its session would run); a plugin keeps
    // its own session, whatever it exports.
    const registry::Model& model = *models_[i];
    if (model.kind() == registry::ModelKind::json && model.behavior_model() != nullptr)
      banks_[i] = std::make_unique<ForwardFilterBank>(model.behavior_model()->hmm);
    else
      has_sessions_ = true;
    slot_sessions_.push_back(std::make_unique<SlotSession>());
  }
  // Density models' encoder reports no stop, so their instances are confirmed as they stand.
  confirm_llr_ = filler_densities_.empty() ? policy_.confirm_llr : policy_.density_confirm_llr;
  double states = 0.0;
  for (const auto& model : filler_densities_) states += model->hmm.num_states();
  filler_log_states_ = std::log(std::max(states, 1.0));
}

double Spotter::filler_log_density(const Eigen::VectorXd& features) {
  filler_scratch_.clear();  // log b_j(o) of every state of every model, one after another
  for (const auto& model : filler_densities_) {
    const DensityHmm& hmm = model->hmm;
    if (hmm.num_dimensions() != features.size()) continue;
    const std::size_t offset = filler_scratch_.size();
    filler_scratch_.resize(offset + static_cast<std::size_t>(hmm.num_states()));
    hmm.log_densities(features.data(), filler_scratch_.data() + offset);
  }
  if (filler_scratch_.empty()) return 0.0;  // no density model: every LLR is log p itself
  return log_sum_exp(filler_scratch_) - filler_log_states_;
}

double Spotter::filler_log(const SpotEvent& event, bool as_first) {
  if (event.has_features()) {
    return filler_log_density(as_first ? event.first_features : event.features);
  }
  return filler_log_f_[static_cast<std::size_t>(as_first ? event.first_symbol : event.symbol)];
}

Spotter::Hypothesis* Spotter::find(std::uint64_t id) {
  for (auto& h : hypotheses_) {
    if (h.id == id) return &h;
  }
  return nullptr;
}

const Spotter::Hypothesis* Spotter::find(std::uint64_t id) const {
  for (const auto& h : hypotheses_) {
    if (h.id == id) return &h;
  }
  return nullptr;
}

const registry::Score* Spotter::score(const Hypothesis& h, std::size_t model) const {
  const Scoring& scoring = h.scoring[model];
  if (scoring.session != nullptr) return &scoring.session->current();
  if (scoring.slot == kNoSlot) return nullptr;
  if (scoring.score_at != events_) {
    const int symbol = h.length == 1 ? h.first_symbol : last_symbol_;
    registry::fill_symbol_score(scoring.score, *models_[model]->behavior_model(), log_p(h, model),
                                banks_[model]->length(scoring.slot), symbol);
    scoring.score_at = events_;
  }
  return &scoring.score;
}

double Spotter::log_p(const Hypothesis& h, std::size_t model) const {
  const Scoring& scoring = h.scoring[model];
  if (scoring.session != nullptr) return scoring.session->current_log_p();
  if (scoring.slot == kNoSlot) return kNegInf;
  if (scoring.log_p_at != events_) {
    scoring.log_p = banks_[model]->log_likelihood(scoring.slot);
    scoring.log_p_at = events_;
  }
  return scoring.log_p;
}

double Spotter::next_symbol_probability(const Hypothesis& h, std::size_t model, int symbol) const {
  const Scoring& scoring = h.scoring[model];
  if (scoring.session != nullptr) return scoring.session->next_symbol_probability(symbol);
  if (symbol < 0 || symbol >= models_[model]->num_symbols()) return 0.0;  // as a session's
  return banks_[model]->predict_symbol(scoring.slot, symbol);
}

double Spotter::llr(const Hypothesis& h, std::size_t model) const {
  // log P alone: most hypotheses' L_i is never read, so it is not formed (add_symbol()).
  const double value = log_p(h, model);
  // An impossible instance stays -inf even where the filler is -inf too (a feature vector some
  // 1e150 standard deviations from every mean), never NaN.
  if (value == kNegInf) return kNegInf;
  return value - h.filler_log_p;
}

const double* Spotter::posteriors(const Hypothesis& h) const {
  log_p_scratch_.resize(models_.size());
  for (std::size_t i = 0; i < models_.size(); ++i) log_p_scratch_[i] = log_p(h, i);
  posterior_scratch_.resize(models_.size());
  exclusive_posterior(log_p_scratch_.data(), models_.size(), posterior_scratch_.data());
  return posterior_scratch_.data();
}

double Spotter::posterior(const Hypothesis& h, std::size_t model) const {
  return posteriors(h)[model];
}

bool Spotter::most_likely_on(const Hypothesis& h, std::size_t model) const {
  return most_likely(posteriors(h), models_.size()) == static_cast<int>(model);
}

Spotter::Completion Spotter::completion(const Hypothesis& h, std::size_t model,
                                        bool at_stop) const {
  const registry::Score* s = score(h, model);
  if (s == nullptr || std::isinf(s->log_p)) return {false, kNegInf};
  // The paper's fraction t / T_i: an instance far shorter than the behavior is not complete.
  const bool long_enough = static_cast<double>(h.length) >=
                           policy_.min_fraction * models_[model]->entry().expected_length;
  // Without a stop symbol, or at the stop itself, the instance is scored as it stands.
  if (at_stop || stop_symbol_ < 0) return {long_enough, llr(h, model)};
  const double p_stop = next_symbol_probability(h, model, stop_symbol_);
  if (!(p_stop > 0.0)) return {false, kNegInf};
  // As if the stop came now: the instance O_s..t followed by "stopped", against the filler. A
  // model that expects more of the behavior gives the stop little probability, and so the
  // instance little strength.
  return {long_enough,
          llr(h, model) + std::log(p_stop) - filler_log_f_[static_cast<std::size_t>(stop_symbol_)]};
}

const Spotter::Hypothesis* Spotter::best_for(std::size_t model) const {
  const Hypothesis* best = nullptr;
  double best_llr = kNegInf;
  for (const auto& h : hypotheses_) {
    if (h.length < 2 || h.hosted[model] != 0) continue;
    // Never inside an instance already found (of this model; of any, when exclusive).
    const double found_until = policy_.exclusive ? found_until_any_ : instances_[model].found_until;
    if (h.start_time < found_until) continue;
    const double value = llr(h, model);
    if (value > best_llr) {
      best_llr = value;
      best = &h;
    }
  }
  return best;
}

void Spotter::refresh(Instance& instance, const Hypothesis& h, std::size_t model,
                      double end) const {
  const registry::Score* s = score(h, model);
  instance.start = h.start_time;
  instance.end = end;
  instance.t = static_cast<std::uint32_t>(h.length);
  instance.likelihood = s != nullptr ? s->likelihood : 0.0;
  instance.posterior = posterior(h, model);
  instance.llr = llr(h, model);
}

void Spotter::emit(std::size_t model, const Instance& instance, const char* state,
                   const Stamp& stamp, std::vector<DetectionRecord>& detections) const {
  DetectionRecord record;
  record.stamp = stamp;
  record.behavior = models_[model]->name();
  record.hypothesis = instance.hypothesis;
  record.state = state;
  record.start = Stamp::from_seconds(instance.start);
  record.end = Stamp::from_seconds(std::max(instance.end, instance.start));
  record.t = instance.t;
  record.likelihood = instance.likelihood;
  record.posterior = instance.posterior;
  record.confidence = logistic(instance.llr);
  detections.push_back(std::move(record));
}

bool Spotter::attached(std::uint64_t id) const {
  return std::any_of(instances_.begin(), instances_.end(), [id](const Instance& instance) {
    return instance.active && instance.hypothesis == id;
  });
}

void Spotter::open_hypothesis(const SpotEvent& event, std::uint64_t& failures) {
  Hypothesis h;
  if (!spare_.empty()) {
    h = std::move(spare_.back());
    spare_.pop_back();
  }
  h.id = next_id_++;
  h.start_time = event.leg_start;
  h.length = 1;
  h.filler_log_p = filler_log(event, true);
  h.first_symbol = event.first_symbol;
  h.scoring.resize(models_.size());
  h.hosted.assign(models_.size(), 0);
  for (std::size_t i = 0; i < models_.size(); ++i) {
    Scoring& scoring = h.scoring[i];
    if (banks_[i] != nullptr) {
      if (event.has_features()) continue;  // a symbol model takes no feature vectors
      const std::size_t slot = banks_[i]->open();
      try {
        banks_[i]->add(slot, event.first_symbol);
      } catch (const std::exception&) {  // a symbol outside the model's M
        banks_[i]->close(slot);
        ++failures;
        continue;
      }
      scoring.slot = slot;
      scoring.log_p_at = scoring.score_at = 0;
      continue;
    }
    std::unique_ptr<registry::ScoringSession>& session = scoring.session;
    try {
      session = models_[i]->create_session();
      session->set_prediction(registry::Prediction::on_demand);  // read for few hypotheses
      if (event.has_features()) {
        session->observe_features(event.first_features.data(),
                                  static_cast<std::size_t>(event.first_features.size()));
      } else {
        session->add_symbol(event.first_symbol);  // its score is formed where it is read
      }
    } catch (const std::exception&) {
      session.reset();  // a plugin that cannot score is left out of this hypothesis
      ++failures;
    }
  }
  hypotheses_.push_back(std::move(h));
}

void Spotter::release(Hypothesis& h) {
  // A session is never reused: a plugin's reset is the plugin's own, and creating its session
  // may fail (and be counted); a density session keeps padded scratch it never resets.
  for (std::size_t i = 0; i < h.scoring.size(); ++i) {
    Scoring& scoring = h.scoring[i];
    scoring.session.reset();
    if (scoring.slot != kNoSlot) banks_[i]->close(scoring.slot);
    scoring.slot = kNoSlot;
  }
}

void Spotter::retire(Hypothesis&& h) {
  release(h);
  // At most one hypothesis opens per event, so a few spares serve the steady state; a stop
  // retires every hypothesis at once, and keeping them all would hold each agent's peak memory.
  constexpr std::size_t kMaxSpare = 4;
  if (spare_.size() < kMaxSpare) spare_.push_back(std::move(h));
}

void Spotter::retire_all() {
  for (auto& h : hypotheses_) retire(std::move(h));
  hypotheses_.clear();
}

void Spotter::observe(const SpotEvent& event, std::vector<DetectionRecord>& detections,
                      std::uint64_t& failures) {
  last_stamp_ = event.stamp;
  const bool valid_symbol = event.symbol >= 0 && event.symbol < num_symbols_;
  if (!event.has_features() && !valid_symbol) return;  // callers check; never scored
  if (after_stop_) {
    retire_all();  // kept until now only so that the stop's estimate had scores
    after_stop_ = false;
  }
  note_end_points(event);
  extend(event, failures);
  update_instances(event, detections);
  start_instances(event, detections);
  confirm_instances(event, detections);
  if (event.is_stop) {
    // Standing still ends every behavior: what is under way ends here, and the encoder starts
    // afresh, so no hypothesis outlives the stop (they go at the next event).
    end_instances(detections);
    after_stop_ = true;
    return;
  }
  prune();
}

void Spotter::note_end_points(const SpotEvent& event) {
  // Had the behavior ended just before this event, how strong would it be? The strongest such
  // point so far is where a confirmed instance ends (as segmental Viterbi picks the best end).
  for (std::size_t i = 0; i < models_.size(); ++i) {
    Instance& instance = instances_[i];
    if (!instance.active || !instance.confirmed) continue;
    const Hypothesis* h = find(instance.hypothesis);
    if (h == nullptr) continue;
    const Completion before = completion(*h, i, false);
    if (before.llr > instance.best.llr)
      instance.best = end_point(*h, i, before.llr, event.ended_before);
  }
}

void Spotter::step_banks(int symbol, std::uint64_t& failures) {
  for (std::size_t i = 0; i < models_.size(); ++i) {
    if (banks_[i] == nullptr || banks_[i]->num_open() == 0) continue;
    try {
      banks_[i]->add_to_all(symbol);
    } catch (const std::exception&) {  // a symbol outside the model's M: it drops out
      for (auto& h : hypotheses_) {
        if (h.scoring[i].slot == kNoSlot) continue;
        banks_[i]->close(h.scoring[i].slot);
        h.scoring[i].slot = kNoSlot;
        ++failures;
      }
    }
  }
}

void Spotter::step_sessions(Hypothesis& h, const SpotEvent& event, std::uint64_t& failures) {
  for (auto& scoring : h.scoring) {
    std::unique_ptr<registry::ScoringSession>& session = scoring.session;
    if (session == nullptr) continue;
    try {
      if (event.has_features()) {
        session->observe_features(event.features.data(),
                                  static_cast<std::size_t>(event.features.size()));
      } else {
        session->add_symbol(event.symbol);  // its score is formed where it is read
      }
    } catch (const std::exception&) {
      session.reset();
      ++failures;
    }
  }
}

void Spotter::extend(const SpotEvent& event, std::uint64_t& failures) {
  // Every live hypothesis takes the event; then a new one may open at it (at every feature
  // vector: each is a turn).
  const double filler = hypotheses_.empty() ? 0.0 : filler_log(event, false);
  ++events_;  // every slot's log P and score are due
  last_symbol_ = event.symbol;
  if (!event.has_features()) step_banks(event.symbol, failures);
  for (auto& h : hypotheses_) {
    if (has_sessions_) step_sessions(h, event, failures);
    h.filler_log_p += filler;
    ++h.length;
  }
  if (event.has_features() || (event.first_symbol >= 0 && event.first_symbol < num_symbols_))
    open_hypothesis(event, failures);
}

double Spotter::event_end(const SpotEvent& event) {
  return event.is_stop ? event.leg_start : event.leg_end;
}

void Spotter::update_instances(const SpotEvent& event, std::vector<DetectionRecord>& detections) {
  // Instances under way: go on, end, or give up.
  for (std::size_t i = 0; i < models_.size(); ++i) {
    Instance& instance = instances_[i];
    if (!instance.active) continue;
    const Hypothesis* h = find(instance.hypothesis);
    const registry::Score* s = h != nullptr ? score(*h, i) : nullptr;
    const bool impossible = s == nullptr || std::isinf(s->log_p);
    const bool too_long = h != nullptr && h->length > max_length_;
    if (instance.confirmed) {
      if (event.is_stop && !impossible) {
        const double with_stop = llr(*h, i);  // the stop is scored: the instance ends here
        if (with_stop > instance.best.llr) {
          instance.best = end_point(*h, i, with_stop, event_end(event));
        }
      } else if (!impossible && !too_long &&
                 llr(*h, i) >= instance.best.llr - policy_.end_llr_drop) {
        refresh(instance, *h, i, event_end(event));  // still going, or could still end better
        continue;
      }
      finish(i, instance, event, detections);
      continue;
    }
    if (impossible || too_long || llr(*h, i) < policy_.start_llr) {
      emit(i, instance, dds::kDetectionAbandoned, event.stamp, detections);
      instance.active = false;
      continue;
    }
    refresh(instance, *h, i, event_end(event));
  }
}

void Spotter::start_instances(const SpotEvent& event, std::vector<DetectionRecord>& detections) {
  // Each model's best start: a new instance, or a better start for one not yet confirmed (a
  // hypothesis hosts at most one instance of a model).
  for (std::size_t i = 0; i < models_.size(); ++i) {
    Instance& instance = instances_[i];
    if (instance.active && instance.confirmed) continue;
    const Hypothesis* best = best_for(i);
    if (best == nullptr) continue;
    const registry::Score* s = score(*best, i);
    const bool qualifies = s != nullptr && llr(*best, i) >= policy_.start_llr &&
                           s->likelihood >= models_[i]->entry().threshold;
    if (!qualifies || (instance.active && llr(*best, i) <= instance.llr)) continue;
    if (instance.active) emit(i, instance, dds::kDetectionAbandoned, event.stamp, detections);
    find(best->id)->hosted[i] = 1;
    const double found_until = instance.found_until;
    instance = Instance{};
    instance.found_until = found_until;
    instance.active = true;
    instance.hypothesis = best->id;
    refresh(instance, *best, i, event_end(event));
    emit(i, instance, dds::kDetectionStarted, event.stamp, detections);
  }
}

void Spotter::confirm_instances(const SpotEvent& event, std::vector<DetectionRecord>& detections) {
  // Started instances that are complete and strong enough are confirmed, the strongest first.
  std::vector<std::pair<double, std::size_t>>& candidates = candidates_;
  candidates.clear();
  for (std::size_t i = 0; i < models_.size(); ++i) {
    const Instance& instance = instances_[i];
    if (!instance.active || instance.confirmed) continue;
    const Hypothesis* h = find(instance.hypothesis);
    const Completion c = completion(*h, i, event.is_stop);
    if (c.complete && c.llr >= confirm_llr_ && most_likely_on(*h, i)) {
      candidates.emplace_back(c.llr, i);
    }
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [complete_llr, i] : candidates) {
    const bool another_confirmed =
        std::any_of(instances_.begin(), instances_.end(),
                    [](const Instance& other) { return other.active && other.confirmed; });
    if (policy_.exclusive && another_confirmed) break;
    // Begun inside an instance confirmed meanwhile: it overlaps what was already found.
    if (policy_.exclusive && instances_[i].start < found_until_any_) continue;
    Instance& instance = instances_[i];
    instance.confirmed = true;
    instance.llr = complete_llr;
    instance.best = EndPoint{};
    emit(i, instance, dds::kDetectionConfirmed, event.stamp, detections);
  }
}

void Spotter::prune() {
  const auto removable = [&](const Hypothesis& h) {
    if (attached(h.id)) return false;
    if (h.length > max_length_) return true;
    for (std::size_t i = 0; i < models_.size(); ++i) {
      if (!std::isinf(log_p(h, i))) return false;  // -inf where not scored
    }
    return true;
  };
  // Keeps the order of those that stay (oldest first), as std::remove_if would.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < hypotheses_.size(); ++i) {
    if (removable(hypotheses_[i])) {
      retire(std::move(hypotheses_[i]));
    } else {
      if (kept != i) hypotheses_[kept] = std::move(hypotheses_[i]);
      ++kept;
    }
  }
  hypotheses_.erase(hypotheses_.begin() + static_cast<std::ptrdiff_t>(kept), hypotheses_.end());
  while (hypotheses_.size() > policy_.max_hypotheses) {
    const auto oldest = std::find_if(hypotheses_.begin(), hypotheses_.end(),
                                     [&](const Hypothesis& h) { return !attached(h.id); });
    if (oldest == hypotheses_.end()) break;
    retire(std::move(*oldest));
    hypotheses_.erase(oldest);
  }
}

void Spotter::end_instances(std::vector<DetectionRecord>& detections) {
  for (std::size_t i = 0; i < models_.size(); ++i) {
    Instance& instance = instances_[i];
    if (!instance.active) continue;
    if (instance.confirmed) {
      SpotEvent now;
      now.stamp = last_stamp_;
      now.ended_before = instance.end;
      finish(i, instance, now, detections);
    } else {
      emit(i, instance, dds::kDetectionAbandoned, last_stamp_, detections);
      instance.active = false;
    }
  }
}

Spotter::EndPoint Spotter::end_point(const Hypothesis& h, std::size_t model, double complete_llr,
                                     double end) const {
  const registry::Score* s = score(h, model);
  return {complete_llr, end, static_cast<std::uint32_t>(h.length),
          s != nullptr ? s->likelihood : 0.0, posterior(h, model)};
}

void Spotter::finish(std::size_t model, Instance& instance, const SpotEvent& event,
                     std::vector<DetectionRecord>& detections) {
  if (std::isinf(instance.best.llr)) {
    instance.end = event.ended_before;  // no better point than just before this event
  } else {
    instance.end = instance.best.end;
    instance.t = instance.best.t;
    instance.likelihood = instance.best.likelihood;
    instance.posterior = instance.best.posterior;
    instance.llr = instance.best.llr;
  }
  emit(model, instance, dds::kDetectionEnded, event.stamp, detections);
  instance.active = false;
  instance.found_until = instance.end;
  found_until_any_ = std::max(found_until_any_, instance.end);
}

void Spotter::close(std::vector<DetectionRecord>& detections) {
  end_instances(detections);
  retire_all();
  after_stop_ = false;
}

const Spotter::View* Spotter::leading() {
  const Hypothesis* lead = nullptr;
  double lead_llr = kNegInf;
  bool lead_confirmed = false;
  for (std::size_t i = 0; i < models_.size(); ++i) {
    const Instance& instance = instances_[i];
    if (!instance.active) continue;
    const bool better = (instance.confirmed && !lead_confirmed) ||
                        (instance.confirmed == lead_confirmed && instance.llr > lead_llr);
    if (lead == nullptr || better) {
      lead = find(instance.hypothesis);
      lead_llr = instance.llr;
      lead_confirmed = instance.confirmed;
    }
  }
  if (lead == nullptr) {
    for (const auto& h : hypotheses_) {
      for (std::size_t i = 0; i < models_.size(); ++i) {
        const double value = llr(h, i);
        if (lead == nullptr || value > lead_llr) {
          lead = &h;
          lead_llr = value;
        }
      }
    }
  }
  if (lead == nullptr) return nullptr;
  View& view = lead_view_;  // its storage is reused from event to event
  view.id = lead->id;
  view.length = lead->length;
  view.scores.clear();
  view.sessions.clear();
  for (std::size_t i = 0; i < models_.size(); ++i) {
    const Scoring& scoring = lead->scoring[i];
    const registry::Score* s = score(*lead, i);
    view.scores.push_back(s);
    if (scoring.slot != kNoSlot) {
      slot_sessions_[i]->show(*banks_[i], scoring.slot, *s, models_[i]->num_symbols());
      view.sessions.push_back(slot_sessions_[i].get());
    } else {
      view.sessions.push_back(scoring.session.get());
    }
  }
  return &view;
}

void Spotter::SlotSession::show(const ForwardFilterBank& bank, std::size_t slot,
                                const registry::Score& score, int num_symbols) {
  bank_ = &bank;
  slot_ = slot;
  score_ = &score;
  num_symbols_ = num_symbols;
}

const registry::Score& Spotter::SlotSession::observe(int) {
  throw std::logic_error("a spotter's view of a hypothesis takes no events");
}

std::optional<registry::Score> Spotter::SlotSession::observe_sample(const TrackSample&) {
  throw std::logic_error("a spotter's view of a hypothesis takes no events");
}

void Spotter::SlotSession::reset() {
  throw std::logic_error("a spotter's view of a hypothesis cannot be reset");
}

double Spotter::SlotSession::next_symbol_probability(int symbol) const {
  if (symbol < 0 || symbol >= num_symbols_) return 0.0;
  return bank_->predict_symbol(slot_, symbol);
}

void Spotter::SlotSession::predict_next_symbol(std::vector<double>& next_symbol) const {
  next_symbol.resize(static_cast<std::size_t>(num_symbols_));
  bank_->predict_next_symbol(slot_, next_symbol.data());
}

}  // namespace augur::server
