// json_model.cpp: JSON behavior models in the registry, scored with core's ForwardFilter.
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "augur/core/forward_filter.hpp"
#include "augur/core/model.hpp"
#include "augur/core/recognizer.hpp"
#include "loaders.hpp"

namespace augur::registry::detail {
namespace {

/// One agent under one JSON model: core's online forward filter plus the paper's L_i.
class JsonSession final : public ScoringSession {
 public:
  explicit JsonSession(std::shared_ptr<const Model> model)
      : model_(std::move(model)), behavior_(model_->behavior_model()), filter_(behavior_->hmm) {
    reset();
  }

  const Score& observe(int symbol) override {
    const double log_p = filter_.observe(symbol);  // throws std::out_of_range
    const std::size_t t = filter_.length();
    const Likelihood l =
        nonexclusive_likelihood(log_p, t, behavior_->expected_length, behavior_->normalizer);
    score_.log_p = log_p;
    score_.likelihood = l.value;
    score_.likelihood_exact = l.exact;
    score_.fraction = static_cast<double>(t) / behavior_->expected_length;
    score_.occurring = l.value >= behavior_->threshold;
    score_.length = t;
    score_.symbol = symbol;
    fill_prediction();
    return score_;
  }

  std::optional<Score> observe_sample(const TrackSample&) override {
    throw std::logic_error("model \"" + model_->name() +
                           "\" consumes observation symbols, not raw track samples");
  }

  void reset() override {
    filter_.reset();
    score_ = Score{};
    fill_prediction();
  }

  const Score& current() const override { return score_; }

 private:
  void fill_prediction() {
    const Eigen::VectorXd next = filter_.predict_next_symbol();
    score_.next_symbol.assign(next.data(), next.data() + next.size());
  }

  std::shared_ptr<const Model> model_;  // keeps behavior_ alive
  std::shared_ptr<const BehaviorModel> behavior_;
  ForwardFilter filter_;
  Score score_;
};

class JsonModel final : public Model {
 public:
  JsonModel(CatalogEntry entry, EncoderSpec encoder, std::shared_ptr<const BehaviorModel> behavior)
      : Model(std::move(entry), std::move(encoder), std::move(behavior)) {}

  std::unique_ptr<ScoringSession> create_session() const override {
    return std::make_unique<JsonSession>(shared_from_this());
  }
};

}  // namespace

std::shared_ptr<const Model> load_json_model(const std::string& path,
                                             const RegistryOptions& options) {
  BehaviorModel parsed =
      behavior_model_from_json(read_json_file(path, options.max_json_bytes), path);
  const std::size_t horizon = normalizer_horizon(parsed);
  if (parsed.normalizer.empty() && horizon > kMaxNormalizerHorizon) {
    throw Error("augur.registry.104", path, "/expected_length",
                "expected_length " + std::to_string(parsed.expected_length) +
                    " needs a normaliser of " + std::to_string(horizon) +
                    " steps, more than the registry computes (" +
                    std::to_string(kMaxNormalizerHorizon) +
                    "); precompute \"normalizer\" with `augur normalize`");
  }
  auto behavior =
      std::make_shared<const BehaviorModel>(with_normalizer(std::move(parsed), options.normalizer));

  CatalogEntry entry;
  entry.name = behavior->name;
  entry.version = behavior->version;
  entry.description = behavior->description;
  entry.source_file = path;
  entry.kind = ModelKind::json;
  entry.num_states = behavior->hmm.num_states();
  entry.num_symbols = behavior->hmm.num_symbols();
  entry.expected_length = behavior->expected_length;
  entry.threshold = behavior->threshold;
  entry.encoder = behavior->encoder.key();
  entry.status = ModelStatus::loaded;
  entry.load_time = std::chrono::system_clock::now();
  EncoderSpec encoder = behavior->encoder;
  return std::make_shared<JsonModel>(std::move(entry), std::move(encoder), std::move(behavior));
}

}  // namespace augur::registry::detail
