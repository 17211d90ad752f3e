// spotter.hpp: finds behavior instances in one agent's continuous stream of symbols or feature
// vectors (docs/recognition.md).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "augur/core/forward_filter.hpp"
#include "augur/registry/registry.hpp"
#include "config.hpp"
#include "estimate.hpp"

namespace augur::server {

/// One observation event as the spotter sees it.
struct SpotEvent {
  int symbol = 0;          ///< as the encoder wrote it
  int first_symbol = -1;   ///< the symbol as a behavior's first event; -1: no behavior starts here
  bool is_stop = false;    ///< the encoder's "stopped": standing still ends a behavior
  double leg_start = 0.0;  ///< s: the event's timing (augur::EventTiming); both the stamp for
  double leg_end = 0.0;    ///<    pre-encoded observations
  double ended_before =
      0.0;      ///< s: when a behavior that ended before this event ended (a turn:
                ///< its corner; a progress symbol: its leg's corner; else the last event)
  Stamp stamp;  ///< sensor time of the input that completed the event
  /// A feature encoder's event (density models): its feature vector, and the same vector as a
  /// behavior's first event (augur::as_first_turn). Both empty for a symbol event.
  Eigen::VectorXd features;
  Eigen::VectorXd first_features;
  bool has_features() const { return features.size() > 0; }
};

/// Spotting over a stream with no episode boundaries, for one agent and the models of one
/// encoder. The method, and why, is docs/recognition.md; in short:
///
///  - Every event at which a behavior can begin (a turn) opens a *hypothesis*: a fresh scoring
///    session per model, fed from that event on (its first symbol written as a first turn). At
///    most policy.max_hypotheses live at once, none longer than `max_length` events.
///  - A *filler* model scores the same events: an i.i.d. model whose symbol distribution is the
///    mean of the emission rows of every state of every model (the ergodic threshold model of
///    Lee and Kim, with uniform transitions); for feature vectors, the mean of every state's
///    density. Its log-likelihood is a running sum.
///  - For each model the best hypothesis is the one with the highest log-likelihood ratio (LLR)
///    over the filler on the same events: the best start, as in segmental Viterbi. A start
///    inside an instance already confirmed (of any model, when exclusive) is not a candidate.
///  - An instance of a model is `started` once its best hypothesis has two events, LLR ≥
///    start_llr and L_i ≥ the model's threshold; `confirmed` once it is complete (t ≥
///    min_fraction · T_i) and strong enough scored as if it stopped now (LLR + log P(stop | O) −
///    log f(stop) ≥ confirm_llr), while its model is the most likely on its hypothesis; `ended`
///    at the best point to end it at (the highest such score), once its LLR has fallen
///    end_llr_drop below it, at a stop, or when it becomes impossible; `abandoned` when it stops
///    fitting (LLR < start_llr, log P = -inf, too long) before it was confirmed.
///
/// Memory and time per event are bounded: O(max_hypotheses · Σ_i N_i²).
/// A symbol model file's hypotheses are slots of one augur::ForwardFilterBank per model (their α̂
/// side by side, stepped in one pass: the same bits as a session each); plugins and density
/// models get a scoring session per hypothesis.
/// Not thread-safe: owned by one shard thread.
class Spotter {
 public:
  /// @param stop_symbol the encoder's "stopped" symbol, or -1
  /// @param max_length  events a hypothesis may last (policy max_length_factor · max T_i)
  Spotter(const RecognitionPolicy& policy,
          std::vector<std::shared_ptr<const registry::Model>> models, int num_symbols,
          int stop_symbol, std::size_t max_length);

  /// Scores one event under every live hypothesis and appends the detections it causes to
  /// `detections` (agent_id, encoder and frame_id are left for the caller). A session that
  /// throws (a failing plugin) is dropped from its hypothesis and counted in `failures`.
  void observe(const SpotEvent& event, std::vector<DetectionRecord>& detections,
               std::uint64_t& failures);
  /// Ends every instance under way (confirmed: ended; started: abandoned) and forgets every
  /// hypothesis: a new track, a reset, a model change or the agent dropped.
  void close(std::vector<DetectionRecord>& detections);

  const std::vector<std::shared_ptr<const registry::Model>>& models() const { return models_; }
  /// The hypothesis the estimates report: the one behind the strongest instance under way, or
  /// else the one that explains the stream best (highest LLR of any model); nullptr before the
  /// first. Its scores and sessions are in models() order (nullptr for a dropped session); the
  /// sessions form their prediction on demand (registry::Prediction::on_demand), so read it from
  /// them, not from the scores. The view is the spotter's own, valid until its next call.
  struct View {
    std::uint64_t id = 0;
    std::size_t length = 0;
    std::vector<const registry::Score*> scores;
    std::vector<const registry::ScoringSession*> sessions;
  };
  const View* leading();
  std::size_t num_hypotheses() const { return hypotheses_.size(); }

 private:
  static constexpr std::size_t kNoSlot = std::numeric_limits<std::size_t>::max();
  /// One model on one hypothesis: a slot of the model's bank, or a session of its own.
  struct Scoring {
    std::unique_ptr<registry::ScoringSession> session;  ///< plugins and density models
    std::size_t slot = kNoSlot;                         ///< symbol model files: in banks_[model]
    // A slot's log P and score, formed when read (as a session's add_symbol() leaves them):
    // each is current when its stamp is the spotter's events_.
    mutable double log_p = 0.0;
    mutable std::uint64_t log_p_at = 0;
    mutable registry::Score score;
    mutable std::uint64_t score_at = 0;
  };
  struct Hypothesis {
    std::uint64_t id = 0;
    double start_time = 0.0;  ///< s, when its first leg began
    std::size_t length = 0;   ///< events
    double filler_log_p = 0.0;
    int first_symbol = -1;         ///< its first event's symbol (as a first turn)
    std::vector<Scoring> scoring;  ///< per model
    std::vector<char> hosted;      ///< per model: an instance of it began here (never a second one)
  };
  /// A bank slot as a read-only scoring session, for View::sessions (the estimate reads its
  /// score and prediction): observe(), observe_sample() and reset() throw std::logic_error.
  class SlotSession final : public registry::ScoringSession {
   public:
    void show(const ForwardFilterBank& bank, std::size_t slot, const registry::Score& score,
              int num_symbols);
    const registry::Score& observe(int) override;
    std::optional<registry::Score> observe_sample(const TrackSample&) override;
    void reset() override;
    const registry::Score& current() const override { return *score_; }
    double next_symbol_probability(int symbol) const override;
    void predict_next_symbol(std::vector<double>& next_symbol) const override;

   private:
    const ForwardFilterBank* bank_ = nullptr;
    std::size_t slot_ = 0;
    const registry::Score* score_ = nullptr;
    int num_symbols_ = 0;
  };
  /// Where a confirmed instance could end, and its figures there.
  struct EndPoint {
    double llr = -std::numeric_limits<double>::infinity();  ///< as a complete instance
    double end = 0.0;                                       ///< s
    std::uint32_t t = 0;
    double likelihood = 0.0, posterior = 0.0;
  };
  struct Instance {
    bool active = false;
    bool confirmed = false;
    std::uint64_t hypothesis = 0;
    double start = 0.0, end = 0.0;  ///< s
    std::uint32_t t = 0;
    double likelihood = 0.0, posterior = 0.0, llr = 0.0;
    double found_until = -1e300;  ///< s: the end of the model's last confirmed instance
    EndPoint best;                ///< confirmed: the best end so far
  };

  // The steps of observe(), in order.
  void note_end_points(const SpotEvent& event);
  void extend(const SpotEvent& event, std::uint64_t& failures);
  void update_instances(const SpotEvent& event, std::vector<DetectionRecord>& detections);
  void start_instances(const SpotEvent& event, std::vector<DetectionRecord>& detections);
  void confirm_instances(const SpotEvent& event, std::vector<DetectionRecord>& detections);
  /// Where an instance that includes this event ends, so far: a stop's start, or the event's leg
  /// end.
  static double event_end(const SpotEvent& event);

  Hypothesis* find(std::uint64_t id);
  const Hypothesis* find(std::uint64_t id) const;
  /// Steps the hypothesis's sessions by the event (a session that throws is dropped and counted).
  void step_sessions(Hypothesis& h, const SpotEvent& event, std::uint64_t& failures);
  /// Steps every hypothesis's slot of every bank by the event's symbol.
  void step_banks(int symbol, std::uint64_t& failures);
  /// Gives up the hypothesis's slots and sessions (it keeps its storage).
  void release(Hypothesis& h);
  /// P(O_{t+1} = symbol | O_1..t) of the model on the hypothesis (it must be live).
  double next_symbol_probability(const Hypothesis& h, std::size_t model, int symbol) const;
  /// log P of the model on the hypothesis; -inf where it is not scored.
  double log_p(const Hypothesis& h, std::size_t model) const;
  double llr(const Hypothesis& h, std::size_t model) const;
  /// The exclusive posterior of every model on the hypothesis, in models() order: a view of
  /// posterior_scratch_, valid until the next call.
  const double* posteriors(const Hypothesis& h) const;
  double posterior(const Hypothesis& h, std::size_t model) const;
  /// True when the model has the highest exclusive posterior on the hypothesis.
  bool most_likely_on(const Hypothesis& h, std::size_t model) const;
  EndPoint end_point(const Hypothesis& h, std::size_t model, double complete_llr, double end) const;
  /// Ends a confirmed instance at its best end point and publishes it.
  void finish(std::size_t model, Instance& instance, const SpotEvent& event,
              std::vector<DetectionRecord>& detections);
  /// The LLR of the hypothesis as a complete instance, and whether it is complete (see the
  /// class comment); for the stop event itself the stop is already scored.
  struct Completion {
    bool complete = false;
    double llr = 0.0;
  };
  Completion completion(const Hypothesis& h, std::size_t model, bool at_stop) const;
  void refresh(Instance& instance, const Hypothesis& h, std::size_t model, double end) const;
  const registry::Score* score(const Hypothesis& h, std::size_t model) const;
  /// The live hypothesis with the highest LLR for the model (two events at least), or nullptr.
  const Hypothesis* best_for(std::size_t model) const;
  void emit(std::size_t model, const Instance& instance, const char* state, const Stamp& stamp,
            std::vector<DetectionRecord>& detections) const;
  void open_hypothesis(const SpotEvent& event, std::uint64_t& failures);
  /// Keeps a hypothesis that goes, so that the next one to open reuses its storage.
  void retire(Hypothesis&& h);
  /// Retires every hypothesis.
  void retire_all();
  void prune();
  void end_instances(std::vector<DetectionRecord>& detections);
  bool attached(std::uint64_t id) const;

  RecognitionPolicy policy_;
  std::vector<std::shared_ptr<const registry::Model>> models_;
  int num_symbols_ = 0;
  int stop_symbol_ = -1;
  std::size_t max_length_ = 0;
  double confirm_llr_ = 0.0;  ///< policy_.confirm_llr, or density_confirm_llr for density models
  /// Per model: the filters of every hypothesis, for a symbol model file; nullptr otherwise.
  std::vector<std::unique_ptr<ForwardFilterBank>> banks_;
  bool has_sessions_ = false;  ///< some model scores with a session per hypothesis (no bank)
  /// Per model: leading()'s view of a bank slot.
  std::vector<std::unique_ptr<SlotSession>> slot_sessions_;
  std::vector<double> filler_log_f_;  ///< log f(o), per symbol
  /// The density models whose states make the filler of feature vectors.
  std::vector<std::shared_ptr<const DensityBehaviorModel>> filler_densities_;
  double filler_log_states_ = 0.0;  ///< log of their states in all
  std::vector<double> filler_scratch_;
  /// log f(o) of a feature vector: log of the mean density of every state of filler_densities_.
  double filler_log_density(const Eigen::VectorXd& features);
  /// log f of the event as it comes (`as_first`: as a behavior's first event).
  double filler_log(const SpotEvent& event, bool as_first);
  std::vector<Hypothesis> hypotheses_;  ///< oldest first
  std::vector<Hypothesis> spare_;       ///< retired, their storage kept
  std::vector<Instance> instances_;     ///< per model
  // Buffers reused from event to event, so that scoring an event allocates nothing.
  mutable std::vector<double> log_p_scratch_;               ///< posteriors(): log P per model
  mutable std::vector<double> posterior_scratch_;           ///< posteriors(): the result
  std::vector<std::pair<double, std::size_t>> candidates_;  ///< confirm_instances()
  View lead_view_;                                          ///< leading()
  std::uint64_t next_id_ = 1;
  std::uint64_t events_ = 1;  ///< events scored, plus one (0: a stamp no value has)
  int last_symbol_ = -1;      ///< the last event's symbol
  Stamp last_stamp_;
  bool after_stop_ = false;
  double found_until_any_ =
      -1e300;  ///< s: the end of the last confirmed instance of any model  ///< the last event was
               ///< a stop: the hypotheses go at the next one
};

}  // namespace augur::server
