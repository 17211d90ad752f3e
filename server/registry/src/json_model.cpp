// json_model.cpp: JSON behavior models in the registry, scored with core's ForwardFilter (symbols)
// or DensityForwardFilter (feature vectors).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "augur/core/density_algorithms.hpp"
#include "augur/core/forward_filter.hpp"
#include "augur/core/model.hpp"
#include "augur/core/recognizer.hpp"
#include "loaders.hpp"

namespace augur::registry::detail {

/// The score after t events with log P `log_p` under `behavior` (either kind of model): the
/// paper's L_i with the normaliser's growth past its table, t / T_i and the threshold.
template <class Behavior>
void fill_score(Score& score, const Behavior& behavior, double log_p, std::size_t t, int symbol,
                double log_growth) {
  const Likelihood l =
      nonexclusive_likelihood(log_p, t, behavior.expected_length, behavior.normalizer, log_growth);
  score.log_p = log_p;
  score.likelihood = l.value;
  score.likelihood_exact = l.exact;
  score.fraction = static_cast<double>(t) / behavior.expected_length;
  score.occurring = l.value >= behavior.threshold;
  score.length = t;
  score.symbol = symbol;
}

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
    fill_score(score_, *behavior_, log_p, filter_.length(), symbol, 0.0);
    log_p_due_ = score_due_ = false;
    fill_prediction();
    return score_;
  }

  void add_symbol(int symbol) override {
    if (prediction_ != Prediction::on_demand) {
      observe(symbol);  // the prediction is formed with every event anyway
      return;
    }
    // observe()'s step without its log P and L_i, which wait until they are read: the filter's
    // state is the same then, so are they.
    filter_.add(symbol);  // throws std::out_of_range, changing nothing
    due_symbol_ = symbol;
    log_p_due_ = score_due_ = true;
  }

  double current_log_p() const override {
    if (log_p_due_) {
      score_.log_p = filter_.log_likelihood();
      log_p_due_ = false;
    }
    return score_.log_p;
  }

  std::optional<Score> observe_sample(const TrackSample&) override {
    throw std::logic_error("model \"" + model_->name() +
                           "\" consumes observation symbols, not raw track samples");
  }

  void reset() override {
    filter_.reset();
    std::vector<double> next = std::move(score_.next_symbol);  // keeps its storage
    score_ = Score{};
    score_.next_symbol = std::move(next);
    log_p_due_ = score_due_ = false;
    fill_prediction();
  }

  const Score& current() const override {
    if (score_due_) {
      fill_score(score_, *behavior_, current_log_p(), filter_.length(), due_symbol_, 0.0);
      score_due_ = false;
    }
    return score_;
  }

  void set_prediction(Prediction prediction) override {
    current();  // what add_symbol() left to form
    prediction_ = prediction;
    fill_prediction();
  }

  double next_symbol_probability(int symbol) const override {
    if (symbol < 0 || symbol >= behavior_->hmm.num_symbols()) return 0.0;
    return filter_.predict_symbol(symbol);
  }

  void predict_next_symbol(std::vector<double>& next_symbol) const override {
    next_symbol.resize(static_cast<std::size_t>(behavior_->hmm.num_symbols()));
    filter_.predict_next_symbol(next_symbol.data());
  }

 private:
  void fill_prediction() {
    if (prediction_ == Prediction::on_demand) {
      score_.next_symbol.clear();
      return;
    }
    predict_next_symbol(score_.next_symbol);
  }

  std::shared_ptr<const Model> model_;  // keeps behavior_ alive
  std::shared_ptr<const BehaviorModel> behavior_;
  ForwardFilter filter_;
  Prediction prediction_ = Prediction::every_event;
  // The score, formed when read after add_symbol() (current(), current_log_p()): one thread
  // uses a session at a time, so the const readers may fill it in.
  mutable Score score_;
  mutable bool log_p_due_ = false;  ///< score_.log_p is not yet formed
  mutable bool score_due_ = false;  ///< nor the rest of score_ (but next_symbol)
  int due_symbol_ = -1;             ///< the symbol add_symbol() added
};

class JsonModel final : public Model {
 public:
  JsonModel(CatalogEntry entry, EncoderSpec encoder, std::shared_ptr<const BehaviorModel> behavior)
      : Model(std::move(entry), std::move(encoder), std::move(behavior)) {}

  std::unique_ptr<ScoringSession> create_session() const override {
    return std::make_unique<JsonSession>(shared_from_this());
  }
};

/// One agent under one density model: core's DensityForwardFilter plus the paper's L_i, with
/// the normaliser extended past its table by the model's growth bound.
class DensitySession final : public ScoringSession {
 public:
  explicit DensitySession(std::shared_ptr<const Model> model)
      : model_(std::move(model)),
        density_(model_->density_model()),
        filter_(density_->hmm),
        log_growth_(density_log_growth(density_->hmm)) {
    reset();
  }

  const Score& observe(int) override {
    throw std::logic_error("model \"" + model_->name() +
                           "\" consumes feature vectors, not observation symbols");
  }

  std::optional<Score> observe_sample(const TrackSample&) override {
    throw std::logic_error("model \"" + model_->name() +
                           "\" consumes feature vectors, not raw track samples");
  }

  const Score& observe_features(const double* features, std::size_t size) override {
    // observe() checks the size and the values before it changes anything.
    const double log_p = filter_.observe(
        Eigen::Map<const Eigen::VectorXd>(features, static_cast<Eigen::Index>(size)));
    fill_score(score_, *density_, log_p, filter_.length(), -1, log_growth_);
    return score_;
  }

  void reset() override {
    filter_.reset();
    score_ = Score{};
  }

  const Score& current() const override { return score_; }

 private:
  std::shared_ptr<const Model> model_;  // keeps density_ alive
  std::shared_ptr<const DensityBehaviorModel> density_;
  DensityForwardFilter filter_;
  double log_growth_;
  Score score_;
};

class DensityJsonModel final : public Model {
 public:
  DensityJsonModel(CatalogEntry entry, EncoderSpec encoder,
                   std::shared_ptr<const DensityBehaviorModel> density)
      : Model(std::move(entry), std::move(encoder), nullptr, std::move(density)) {}

  std::unique_ptr<ScoringSession> create_session() const override {
    return std::make_unique<DensitySession>(shared_from_this());
  }
};

// A file whose normaliser would take more than the registry computes is refused.
template <class Parsed>
void check_horizon(const Parsed& parsed, const std::string& path) {
  const std::size_t horizon = normalizer_horizon(parsed);
  if (parsed.normalizer.empty() && horizon > kMaxNormalizerHorizon) {
    throw Error("augur.registry.104", path, "/expected_length",
                "expected_length " + std::to_string(parsed.expected_length) +
                    " needs a normaliser of " + std::to_string(horizon) +
                    " steps, more than the registry computes (" +
                    std::to_string(kMaxNormalizerHorizon) +
                    "); precompute \"normalizer\" with `augur normalize`");
  }
}

// The catalogue entry of a loaded model of either kind.
template <class Behavior>
CatalogEntry loaded_entry(const Behavior& behavior, const std::string& path) {
  CatalogEntry entry;
  entry.name = behavior.name;
  entry.version = behavior.version;
  entry.description = behavior.description;
  entry.source_file = path;
  entry.kind = ModelKind::json;
  entry.num_states = behavior.hmm.num_states();
  entry.expected_length = behavior.expected_length;
  entry.threshold = behavior.threshold;
  entry.encoder = behavior.encoder.key();
  entry.status = ModelStatus::loaded;
  entry.load_time = std::chrono::system_clock::now();
  return entry;
}

/// The text of `path`, as core's read_json_file reads it (augur.json.105 and 106, the same
/// messages), except that running out of open files is reported as such (augur.registry.106).
std::string read_model_text(const std::string& path, std::size_t max_bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 && is_out_of_files(errno)) throw out_of_files_error(path, "cannot open", errno);
  if (fd < 0)
    throw Error("augur.json.105", path, "", std::string("cannot open: ") + std::strerror(errno));
  std::string text;
  struct stat st {};
  const bool sized = ::fstat(fd, &st) == 0;
  if (sized && static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    ::close(fd);
    throw Error("augur.json.106", path, "",
                "file is " + std::to_string(st.st_size) + " bytes, larger than the limit of " +
                    std::to_string(max_bytes) + " bytes");
  }
  if (sized) text.reserve(static_cast<std::size_t>(st.st_size));
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n == 0) break;
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw Error("augur.json.105", path, "", "cannot read: " + why);
    }
    text.append(buffer, static_cast<std::size_t>(n));
    if (text.size() > max_bytes) {
      ::close(fd);
      throw Error("augur.json.106", path, "",
                  "file grew past the limit of " + std::to_string(max_bytes) + " bytes");
    }
  }
  ::close(fd);
  return text;
}

}  // namespace

std::shared_ptr<const Model> load_json_model(const std::string& path,
                                             const RegistryOptions& options) {
  const nlohmann::json json = parse_json_text(read_model_text(path, options.max_json_bytes), path);
  if (is_density_model_json(json)) {
    DensityBehaviorModel parsed = density_behavior_model_from_json(json, path);
    check_horizon(parsed, path);
    auto density = std::make_shared<const DensityBehaviorModel>(
        with_normalizer(std::move(parsed), options.density_normalizer));
    CatalogEntry entry = loaded_entry(*density, path);
    EncoderSpec encoder = density->encoder;
    return std::make_shared<DensityJsonModel>(std::move(entry), std::move(encoder),
                                              std::move(density));
  }
  BehaviorModel parsed = behavior_model_from_json(json, path);
  check_horizon(parsed, path);
  auto behavior =
      std::make_shared<const BehaviorModel>(with_normalizer(std::move(parsed), options.normalizer));
  CatalogEntry entry = loaded_entry(*behavior, path);
  entry.num_symbols = behavior->hmm.num_symbols();
  EncoderSpec encoder = behavior->encoder;
  return std::make_shared<JsonModel>(std::move(entry), std::move(encoder), std::move(behavior));
}

}  // namespace augur::registry::detail

namespace augur::registry {

void fill_symbol_score(Score& score, const BehaviorModel& behavior, double log_p, std::size_t t,
                       int symbol) {
  detail::fill_score(score, behavior, log_p, t, symbol, 0.0);
}

}  // namespace augur::registry
