// registry.hpp: the hot-reloading behavior-model registry (JSON models and .so plugins) used by
// augurd.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "augur/core/density_normalizer.hpp"
#include "augur/core/encoder.hpp"
#include "augur/core/model.hpp"
#include "augur/core/normalizer.hpp"

namespace augur::registry {
namespace detail {
struct RegistryState;
}  // namespace detail

/// Where a model came from.
enum class ModelKind {
  json,    ///< an "augur.behavior/1" JSON file
  plugin,  ///< a compiled .so plugin (plugins/include/augur/plugin.h); catalogue spelling "so"
};
/// "json" or "so" (the spelling used in the DDS ModelInfo_ and in the CLI).
const char* to_string(ModelKind kind);

enum class ModelStatus {
  loaded,  ///< a model from this file is serving (last_error may still say its newest content was
           ///< rejected)
  error,   ///< no model from this file is serving; last_error says why
};
/// "loaded" or "error".
const char* to_string(ModelStatus status);

/// The encoder key of plugins that consume raw track samples instead of symbols.
inline constexpr const char* kRawEncoderKey = "raw";

/// One catalogue entry: one model file in the directory, good or bad.
///
/// Invariants:
///   - status == loaded  => a Model with this name is in Catalog::models;
///   - status == error   => last_error is not empty and nothing from this file serves;
///   - status == loaded && !last_error.empty() => the file's newest content was rejected and
///     the previously loaded version keeps serving (a bad file never replaces a good model).
struct CatalogEntry {
  std::string name;         ///< the model's name; the file stem when the file never loaded
  std::string version;      ///< "" when unknown
  std::string description;  ///< "" when unknown
  std::string source_file;  ///< absolute path of the file in the models directory
  ModelKind kind = ModelKind::json;
  int num_states = 0;            ///< N; 0 when unknown (e.g. a plugin without HMM parameters)
  int num_symbols = 0;           ///< M; 0 for a density model (it takes feature vectors)
  double expected_length = 0.0;  ///< T_i, in events
  double threshold = 0.0;        ///< L_i at or above which the behavior is "occurring"
  std::string encoder;           ///< EncoderSpec::key(), or kRawEncoderKey for raw-sample plugins
  ModelStatus status = ModelStatus::error;
  std::string last_error;     ///< full message "file: location: rule [augur.x.nnn]"; "" when none
  std::string last_error_id;  ///< the stable id alone, e.g. "augur.plugin.105"; "" when none
  /// When the serving version was loaded (or, for an error entry, when the last attempt failed).
  std::chrono::system_clock::time_point load_time{};
};

/// What a scoring session says after one event (one observation symbol).
struct Score {
  double log_p = 0.0;  ///< log P(O_1..t | λ); -inf once impossible (never NaN)
  double likelihood =
      0.0;  ///< the paper's non-exclusive L_i(t) (see augur::nonexclusive_likelihood)
  bool likelihood_exact = true;  ///< false when the normaliser was only bounded
  double fraction = 0.0;         ///< t / T_i, not capped
  bool occurring = false;        ///< likelihood >= threshold
  std::size_t length = 0;        ///< t, events since creation or reset()
  int symbol = -1;  ///< the symbol of this event (for raw-sample plugins, the plugin's own bin)
  /// P(O_{t+1} = k | O_1..t), size M; all zeros once impossible; empty where the session forms
  /// it on demand (Prediction::on_demand) and for density models (no symbols to predict).
  std::vector<double> next_symbol;
};

/// Fills `score` (all but next_symbol) as a symbol model file's session does after t events with
/// log P `log_p`, the last of them `symbol`: the paper's L_i, t / T_i and the threshold. For a
/// host that runs such a model's filter itself (the spotter's augur::ForwardFilterBank).
void fill_symbol_score(Score& score, const BehaviorModel& behavior, double log_p, std::size_t t,
                       int symbol);

/// When a session forms Score::next_symbol (ScoringSession::set_prediction).
enum class Prediction {
  every_event,  ///< observe() and reset() form it (the default)
  on_demand,    ///< left empty; next_symbol_probability() and predict_next_symbol() give it
};

/// The scoring state of one agent under one model. Not thread-safe: one thread at a time
/// (different sessions may run on different threads concurrently).
///
/// A session keeps its model alive (and, for a plugin, keeps the .so mapped) until it is
/// destroyed, so a model replaced or deleted from the directory never changes or disappears
/// under a running session. Sessions never throw except where documented.
class ScoringSession {
 public:
  virtual ~ScoringSession() = default;
  ScoringSession(const ScoringSession&) = delete;
  ScoringSession& operator=(const ScoringSession&) = delete;

  /// Adds one observation symbol and returns the updated score.
  /// @throws std::out_of_range when symbol is outside [0, M);
  /// @throws std::logic_error when the model consumes raw samples (consumes_raw_samples());
  /// @throws augur::Error [augur.plugin.302] when a plugin reports an internal failure.
  virtual const Score& observe(int symbol) = 0;
  /// Adds one observation symbol as observe() does, where the score may be formed only when it
  /// is read (current(), current_log_p()), with the same values bit for bit: for callers that
  /// read few of their sessions' scores (the spotter). Same exceptions as observe().
  virtual void add_symbol(int symbol) { observe(symbol); }

  /// Adds one raw track sample (t in seconds, position in m, velocity in m/s). Returns the new
  /// score when the sample completed an event, nothing otherwise.
  /// @throws std::logic_error when the model consumes symbols; std::invalid_argument when the
  ///         plugin rejects the sample (not finite, time going backwards).
  virtual std::optional<Score> observe_sample(const TrackSample& sample) = 0;

  /// Adds one feature vector (D values, the encoder's features) and returns the updated score;
  /// only density models consume them (consumes_features()).
  /// @throws std::logic_error for every other model; std::invalid_argument when the size is not
  ///         D or a value is not finite (nothing is changed then).
  virtual const Score& observe_features(const double* features, std::size_t size);

  /// Forgets every observation (a new episode).
  virtual void reset() = 0;

  /// The score after the last event; length == 0 and next_symbol = prediction before any event.
  virtual const Score& current() const = 0;
  /// current().log_p, which a session may give without forming the rest of the score.
  virtual double current_log_p() const { return current().log_p; }

  /// Chooses when next_symbol is formed. Prediction::on_demand saves its cost on every event
  /// where few sessions' predictions are read (the spotter reads one entry of some, the whole
  /// prediction of one). Sessions that get the prediction with each event anyway (plugins) keep
  /// forming it. Default: Prediction::every_event.
  virtual void set_prediction(Prediction) {}
  /// P(O_{t+1} = symbol | O_1..t) after the last event, in either mode: bit for bit the
  /// current().next_symbol[symbol] that Prediction::every_event forms; 0 for a symbol outside
  /// it (a density model has none).
  virtual double next_symbol_probability(int symbol) const;
  /// Writes the whole prediction (what every_event puts in current().next_symbol, bit for bit)
  /// into `next_symbol`, in either mode, reusing its storage.
  virtual void predict_next_symbol(std::vector<double>& next_symbol) const;

 protected:
  ScoringSession() = default;
};

/// One loaded, validated, immutable model (JSON or plugin). Always owned by a shared_ptr;
/// catalogues hand out shared_ptr<const Model>.
class Model : public std::enable_shared_from_this<Model> {
 public:
  virtual ~Model() = default;
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  /// The catalogue entry this model was loaded as (status == loaded, last_error empty).
  const CatalogEntry& entry() const { return entry_; }
  const std::string& name() const { return entry_.name; }
  ModelKind kind() const { return entry_.kind; }
  int num_symbols() const { return entry_.num_symbols; }

  /// True for plugins that take raw track samples (entry().encoder == kRawEncoderKey).
  bool consumes_raw_samples() const { return entry_.encoder == kRawEncoderKey; }
  /// True for density models, fed feature vectors by a feature encoder ("track_features"):
  /// density model files and plugins of feature vectors (ABI 1.1, feature_dimension != 0).
  bool consumes_features() const { return encoder_.has_value() && encoder_->feature_based(); }

  /// The encoder that feeds this model; nothing for raw-sample plugins.
  const std::optional<EncoderSpec>& encoder() const { return encoder_; }

  /// The HMM (with its normaliser computed) when the model has one: every JSON model, and
  /// plugins that export their HMM parameters. Such models may be scored by the host's own
  /// augur::RecognizerSet instead of through create_session(); both give the same log P and L.
  /// nullptr for plugins without HMM parameters.
  const std::shared_ptr<const BehaviorModel>& behavior_model() const { return behavior_model_; }
  /// The density model (with its normaliser computed) of a JSON density model, and of a plugin
  /// of feature vectors that exports its density HMM (ABI 1.1 density_hmm); such models may be
  /// scored by the host's own augur::DensityRecognizerSet, with the same log P and L as their
  /// sessions. nullptr for every other model.
  const std::shared_ptr<const DensityBehaviorModel>& density_model() const {
    return density_model_;
  }

  /// A fresh session for one agent. The session holds this model (shared_from_this()).
  /// @throws augur::Error [augur.plugin.301] when a plugin fails to create a session.
  virtual std::unique_ptr<ScoringSession> create_session() const = 0;

 protected:
  Model(CatalogEntry entry, std::optional<EncoderSpec> encoder,
        std::shared_ptr<const BehaviorModel> behavior_model,
        std::shared_ptr<const DensityBehaviorModel> density_model = nullptr)
      : entry_(std::move(entry)),
        encoder_(std::move(encoder)),
        behavior_model_(std::move(behavior_model)),
        density_model_(std::move(density_model)) {}

 private:
  CatalogEntry entry_;
  std::optional<EncoderSpec> encoder_;
  std::shared_ptr<const BehaviorModel> behavior_model_;
  std::shared_ptr<const DensityBehaviorModel> density_model_;
};

/// An immutable snapshot of the registry: every file's entry and every serving model.
/// A snapshot never changes; the registry publishes a new one on every change.
struct Catalog {
  std::uint64_t revision = 0;         ///< increments on every published change; 0 before start()
  std::vector<CatalogEntry> entries;  ///< one per model file, sorted by source_file
  std::vector<std::shared_ptr<const Model>> models;  ///< the serving models, sorted by name

  /// The serving model with this name, or nullptr.
  std::shared_ptr<const Model> find(std::string_view name) const;
  /// The serving models whose entry().encoder equals `encoder_key` (a recogniser set), by name.
  std::vector<std::shared_ptr<const Model>> with_encoder(std::string_view encoder_key) const;
  /// The distinct encoder keys of the serving models, sorted.
  std::vector<std::string> encoder_keys() const;
  /// The entries with a last_error: files that serve nothing, and files whose newest content
  /// was rejected while their previous version keeps serving (a rejected edit is an error until
  /// the file is fixed, wherever errors are counted: `augur stats`, rt/augur/status, the log).
  std::size_t num_errors() const;
};
using Snapshot = std::shared_ptr<const Catalog>;

struct RegistryOptions {
  /// A file must be quiet (no further inotify event) this long before it is (re)loaded, so an
  /// editor's save or a cp of a large .so counts as one change.
  std::chrono::milliseconds debounce{50};
  /// Watch the directory with inotify after start(); false means only start() and rescan() load.
  bool watch = true;
  /// Where private copies of .so files are made before dlopen. "" means a fresh directory made
  /// with mkdtemp under $TMPDIR (or /tmp), removed by the destructor. Copies are unlinked right
  /// after dlopen, so nothing accumulates there.
  std::string plugin_copy_dir;
  /// Used to compute the normaliser of models that do not carry one.
  NormalizerOptions normalizer;
  /// The same for density models.
  DensityNormalizerOptions density_normalizer;
  /// Files larger than this are rejected before they are read (JSON) or copied (.so).
  std::size_t max_json_bytes = kMaxModelFileBytes;
  std::size_t max_plugin_bytes = 256u * 1024u * 1024u;
  /// Receives one line per load, replacement, removal and error (e.g. to spdlog). May be empty.
  /// Called on the loading thread, before the subscribers, under the same rules as they are.
  std::function<void(std::string_view line)> log;
};

/// Watches a models directory and keeps an atomically swapped catalogue of its models.
///
/// - Files named *.json are behavior models (augur::load_behavior_model, then with_normalizer),
///   discrete or density models (a density HMM, fed feature vectors; docs/model-format.md);
///   files named *.so are plugins (plugins/include/augur/plugin.h). Hidden files (".x") and
///   other names are ignored.
/// - Every file is validated fully before anything is swapped in. A bad file never replaces a
///   good model that is already loaded: its error goes into that file's catalogue entry and the
///   previous version keeps serving. The registry never throws or aborts on bad files.
/// - Names are unique: a file whose model name is already served by another file is an error
///   (augur.registry.201) and the model already loaded keeps running. When the holder goes
///   away, the waiting file is retried.
/// - Each .so is loaded from a private copy, so overwriting it in place cannot crash the
///   process; a replaced .so stays mapped until its last session ends, then it is dlclose'd.
/// - Readers call snapshot() and get an immutable catalogue; a scoring session never sees a
///   torn or half-loaded model.
///
/// Threading: every public member is thread-safe. Loading runs on the watcher thread (after
/// start()) or on the thread calling rescan(); loads are serialised. Subscribers are called
/// after a new snapshot is published, one at a time, in publication order, on the loading
/// thread, with no registry lock held. A callback may call snapshot(), subscribe() and
/// unsubscribe(), but not rescan(), stop() or the destructor (hand work to another thread).
///
/// @throws augur::Error [augur.registry.1xx] from the constructor or start() when the
///         directory is missing or cannot be watched. Nothing else throws on bad model files.
///
/// Example:
///   augur::registry::ModelRegistry registry("/var/lib/augur/models");
///   registry.subscribe([](const augur::registry::Snapshot& s) { publish_catalog(*s); });
///   registry.start();                       // loads everything, then watches
///   auto snap = registry.snapshot();
///   if (auto model = snap->find("square")) {
///     auto session = model->create_session();
///     const auto& score = session->observe(3);  // score.log_p, score.likelihood, ...
///   }
class ModelRegistry {
 public:
  using Subscriber = std::function<void(const Snapshot&)>;
  using SubscriptionId = std::uint64_t;

  /// @throws augur::Error [augur.registry.101] when `models_dir` is not a readable directory.
  explicit ModelRegistry(std::string models_dir, RegistryOptions options = {});
  /// Stops the watcher. Models and sessions handed out stay valid (they own what they use).
  ~ModelRegistry();
  ModelRegistry(const ModelRegistry&) = delete;
  ModelRegistry& operator=(const ModelRegistry&) = delete;

  /// Loads every model file (synchronously; the first snapshot is complete when this returns),
  /// then starts the watcher thread when options.watch. Calling start() twice is a no-op.
  /// @throws augur::Error [augur.registry.102] when inotify cannot watch the directory.
  void start();
  /// Stops the watcher thread (idempotent). The current snapshot stays available.
  void stop();

  /// Re-reads the whole directory now (e.g. on SIGHUP): loads new and changed files, drops
  /// removed ones, retries failed ones. Returns the snapshot after the rescan. Works with or
  /// without start().
  Snapshot rescan();

  /// The current catalogue; never null (revision 0 and empty before start()/rescan()).
  Snapshot snapshot() const;

  /// Registers a callback for every published catalogue change; returns its id.
  SubscriptionId subscribe(Subscriber subscriber);
  /// Removes a subscriber; when this returns the callback is not running and will not run.
  void unsubscribe(SubscriptionId id);

  const std::string& directory() const { return directory_; }

 private:
  void watch_loop();
  /// Reloads `paths` (nullptr: the whole directory), publishes and notifies when anything changed.
  void reload(const std::vector<std::string>* paths);

  std::string directory_;
  RegistryOptions options_;
  std::unique_ptr<detail::RegistryState>
      state_;  // file table, snapshot, subscribers; see registry.cpp
  std::thread watcher_;
};

/// Loads one model file as the registry would (JSON or .so by extension), without a registry.
/// For `augur validate` and tests. Plugins are loaded from a private copy in `plugin_copy_dir`
/// ("" = $TMPDIR or /tmp).
/// @throws augur::Error naming the file, the location and the rule.
std::shared_ptr<const Model> load_model_file(const std::string& path,
                                             const RegistryOptions& options = {});

/// Number of plugin libraries currently dlopen'ed by this process through the registry
/// (a replaced .so is counted until its last session ends). For tests and `stats`.
std::size_t open_plugin_libraries();

}  // namespace augur::registry
