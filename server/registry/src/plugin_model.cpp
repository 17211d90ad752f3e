// plugin_model.cpp: loads a .so behavior plugin from a private copy, checks its descriptor, scores
// through it.
#include <dlfcn.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <utility>

#include "augur/core/forward_filter.hpp"
#include "augur/core/model.hpp"
#include "augur/plugin.h"
#include "loaders.hpp"

namespace augur::registry {
namespace {
std::atomic<std::size_t> g_open_libraries{0};
std::atomic<std::uint64_t> g_copy_counter{0};
}  // namespace

std::size_t open_plugin_libraries() {
  return g_open_libraries.load();
}

namespace detail {
namespace {

/// A dlopen'ed library; dlclose'd when the last owner (model or session) lets go.
class PluginLibrary {
 public:
  explicit PluginLibrary(void* handle) : handle_(handle) { ++g_open_libraries; }
  ~PluginLibrary() {
    dlclose(handle_);
    --g_open_libraries;
  }
  PluginLibrary(const PluginLibrary&) = delete;
  PluginLibrary& operator=(const PluginLibrary&) = delete;
  void* handle() const { return handle_; }

 private:
  void* handle_;
};

[[noreturn]] void fail(const std::string& id, const std::string& path, const std::string& location,
                       const std::string& rule) {
  throw Error(id, path, location, rule);
}

std::string errno_text() {
  return std::strerror(errno);
}

/// RAII file descriptor.
struct Fd {
  int fd = -1;
  explicit Fd(int f) : fd(f) {}
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
};

/// Copies `path` to a fresh file in `copy_dir`; returns the copy's path.
std::string private_copy(const std::string& path, const std::string& copy_dir,
                         std::size_t max_bytes) {
  Fd in(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (in.fd < 0) fail("augur.plugin.102", path, "file", "cannot open: " + errno_text());
  struct stat st {};
  if (::fstat(in.fd, &st) != 0)
    fail("augur.plugin.102", path, "file", "cannot stat: " + errno_text());
  if (!S_ISREG(st.st_mode)) fail("augur.plugin.102", path, "file", "not a regular file");
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    fail("augur.plugin.101", path, "file",
         "file is " + std::to_string(st.st_size) + " bytes, more than the limit of " +
             std::to_string(max_bytes) + " bytes");
  }
  const std::string copy = copy_dir + "/" + std::to_string(::getpid()) + "-" +
                           std::to_string(++g_copy_counter) + "-" + file_stem(path) + ".so";
  Fd out(::open(copy.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0700));
  if (out.fd < 0)
    fail("augur.plugin.102", path, "file",
         "cannot create private copy " + copy + ": " + errno_text());
  char buffer[1 << 16];
  std::uint64_t total = 0;
  for (;;) {
    const ssize_t n = ::read(in.fd, buffer, sizeof buffer);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = errno_text();
      ::unlink(copy.c_str());
      fail("augur.plugin.102", path, "file", "cannot read: " + why);
    }
    total += static_cast<std::uint64_t>(n);
    if (total > max_bytes) {
      ::unlink(copy.c_str());
      fail("augur.plugin.101", path, "file",
           "file grew past the limit of " + std::to_string(max_bytes) + " bytes");
    }
    for (ssize_t done = 0; done < n;) {
      const ssize_t w = ::write(out.fd, buffer + done, static_cast<std::size_t>(n - done));
      if (w < 0) {
        if (errno == EINTR) continue;
        const std::string why = errno_text();
        ::unlink(copy.c_str());
        fail("augur.plugin.102", path, "file", "cannot write private copy: " + why);
      }
      done += w;
    }
  }
  return copy;
}

/// dlerror() mentions the private copy; users want their own file name.
std::string dl_message(const std::string& copy, const std::string& path) {
  const char* raw = dlerror();
  std::string text = raw != nullptr ? raw : "unknown dlopen error";
  for (std::size_t at = text.find(copy); at != std::string::npos;
       at = text.find(copy, at + path.size())) {
    text.replace(at, copy.size(), path);
  }
  return text;
}

std::string number(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

/// Checks the optional HMM parameters and builds the BehaviorModel the host can score itself.
std::shared_ptr<const BehaviorModel> hmm_model(const augur_plugin_descriptor& d,
                                               const std::string& path, const CatalogEntry& entry,
                                               const EncoderSpec& encoder,
                                               const RegistryOptions& options) {
  augur_plugin_hmm h{};
  const std::uint32_t given = d.hmm->struct_size;
  const std::size_t min_size =
      offsetof(augur_plugin_hmm, normalizer_exact) + sizeof(const uint8_t*);
  if (given < min_size) {
    fail("augur.plugin.107", path, "descriptor.hmm",
         "struct_size is " + std::to_string(given) + ", expected at least " +
             std::to_string(min_size));
  }
  std::memcpy(&h, d.hmm, std::min<std::size_t>(given, sizeof h));
  const int n = static_cast<int>(h.num_states);
  const int m = static_cast<int>(h.num_symbols);
  if (h.num_states == 0 || h.num_states > 4096 || h.pi == nullptr || h.a == nullptr ||
      h.b == nullptr) {
    fail("augur.plugin.112", path, "descriptor.hmm",
         "num_states must be in 1..4096 and pi, a, b must not be NULL");
  }
  if (h.num_symbols != d.num_symbols) {
    fail("augur.plugin.112", path, "descriptor.hmm.num_symbols",
         "HMM has " + std::to_string(h.num_symbols) +
             " symbols but the descriptor declares num_symbols = " + std::to_string(d.num_symbols));
  }
  if (d.num_states != 0 && d.num_states != h.num_states) {
    fail("augur.plugin.112", path, "descriptor.hmm.num_states",
         "HMM has " + std::to_string(h.num_states) +
             " states but the descriptor declares num_states = " + std::to_string(d.num_states));
  }
  Eigen::VectorXd pi = Eigen::Map<const Eigen::VectorXd>(h.pi, n);
  Eigen::MatrixXd A =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          h.a, n, n);
  Eigen::MatrixXd B =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          h.b, n, m);
  if (auto error = Hmm::check(pi, A, B)) {
    throw Error("augur.plugin.112", path, "descriptor.hmm" + error->location(),
                error->rule() + " (" + error->id() + ")");
  }
  BehaviorModel model{entry.name,      entry.version,         entry.description, encoder,
                      Hmm(pi, A, B),   entry.expected_length, entry.threshold,   {},
                      nlohmann::json()};
  if (h.normalizer_length > 0) {
    if (h.normalizer_log_lower == nullptr || h.normalizer_log_upper == nullptr ||
        h.normalizer_exact == nullptr) {
      fail("augur.plugin.113", path, "descriptor.hmm",
           "normalizer_length is " + std::to_string(h.normalizer_length) +
               " but a normaliser array is NULL");
    }
    if (h.normalizer_length > 1000000)
      fail("augur.plugin.113", path, "descriptor.hmm", "normalizer_length is too large");
    for (std::uint32_t t = 0; t < h.normalizer_length; ++t) {
      const double lo = h.normalizer_log_lower[t];
      const double hi = h.normalizer_log_upper[t];
      if (std::isnan(lo) || std::isnan(hi) || lo > hi || hi > 0.0) {
        fail("augur.plugin.113", path, "descriptor.hmm.normalizer[" + std::to_string(t) + "]",
             "bounds [" + number(lo) + ", " + number(hi) +
                 "] are not an interval of log probabilities");
      }
      model.normalizer.push_back(NormalizerBound{lo, hi, h.normalizer_exact[t] != 0});
    }
  } else {
    const std::size_t horizon = normalizer_horizon(model);
    if (horizon > kMaxNormalizerHorizon) {
      fail("augur.registry.104", path, "descriptor.expected_length",
           "expected_length " + number(model.expected_length) + " needs a normaliser of " +
               std::to_string(horizon) + " steps, more than the registry computes (" +
               std::to_string(kMaxNormalizerHorizon) + ")");
    }
    model = with_normalizer(std::move(model), options.normalizer);
  }
  return std::make_shared<const BehaviorModel>(std::move(model));
}

class PluginModel;

/// One agent's plugin session; keeps the model (hence the library) alive until destroyed.
class PluginSession final : public ScoringSession {
 public:
  PluginSession(std::shared_ptr<const PluginModel> model, augur_plugin_session* session);
  ~PluginSession() override;
  const Score& observe(int symbol) override;
  std::optional<Score> observe_sample(const TrackSample& sample) override;
  void reset() override;
  const Score& current() const override { return score_; }

 private:
  void take(const augur_plugin_score& out);
  void initial_prediction();

  std::shared_ptr<const PluginModel> model_;
  augur_plugin_session* session_;
  Score score_;
  std::vector<double> next_;
};

class PluginModel final : public Model {
 public:
  PluginModel(CatalogEntry entry, std::optional<EncoderSpec> encoder,
              std::shared_ptr<const BehaviorModel> behavior, std::shared_ptr<PluginLibrary> library,
              const augur_plugin_descriptor& descriptor)
      : Model(std::move(entry), std::move(encoder), std::move(behavior)),
        library_(std::move(library)),
        descriptor_(descriptor) {}

  std::unique_ptr<ScoringSession> create_session() const override {
    augur_plugin_session* session = descriptor_.create_session();
    if (session == nullptr) {
      throw Error("augur.plugin.301", entry().source_file, "create_session",
                  "the plugin returned NULL");
    }
    return std::make_unique<PluginSession>(
        std::static_pointer_cast<const PluginModel>(Model::shared_from_this()), session);
  }

  const augur_plugin_descriptor& descriptor() const { return descriptor_; }

 private:
  std::shared_ptr<PluginLibrary> library_;
  augur_plugin_descriptor descriptor_;  // the host's zero-filled copy
};

PluginSession::PluginSession(std::shared_ptr<const PluginModel> model,
                             augur_plugin_session* session)
    : model_(std::move(model)),
      session_(session),
      next_(static_cast<std::size_t>(model_->num_symbols()), 0.0) {
  initial_prediction();
}

PluginSession::~PluginSession() {
  model_->descriptor().destroy_session(session_);
}

void PluginSession::initial_prediction() {
  score_ = Score{};
  std::fill(next_.begin(), next_.end(), 0.0);
  const auto& d = model_->descriptor();
  if (d.predict != nullptr) {
    d.predict(session_, next_.data(), static_cast<std::uint32_t>(next_.size()));
  } else if (model_->behavior_model() != nullptr) {
    ForwardFilter filter(model_->behavior_model()->hmm);
    const Eigen::VectorXd p = filter.predict_next_symbol();
    std::copy(p.data(), p.data() + p.size(), next_.begin());
  }
  score_.next_symbol = next_;
}

void PluginSession::take(const augur_plugin_score& out) {
  score_.log_p = std::isnan(out.log_p) ? -std::numeric_limits<double>::infinity() : out.log_p;
  score_.likelihood = std::isnan(out.likelihood) ? 0.0 : out.likelihood;
  score_.likelihood_exact = out.likelihood_exact != 0;
  score_.fraction = out.fraction;
  score_.length = static_cast<std::size_t>(out.length);
  score_.symbol = out.symbol;
  score_.occurring = score_.likelihood >= model_->entry().threshold;
  score_.next_symbol = next_;
}

[[noreturn]] void plugin_error(const PluginModel& model, const char* call, std::int32_t code) {
  throw Error("augur.plugin.302", model.entry().source_file, call,
              "the plugin failed with code " + std::to_string(code));
}

const Score& PluginSession::observe(int symbol) {
  if (model_->consumes_raw_samples()) {
    throw std::logic_error("model \"" + model_->name() +
                           "\" consumes raw track samples, not symbols");
  }
  if (symbol < 0 || symbol >= model_->num_symbols()) {
    throw std::out_of_range("symbol " + std::to_string(symbol) + " is out of range, expected 0.." +
                            std::to_string(model_->num_symbols() - 1) +
                            " (M = " + std::to_string(model_->num_symbols()) + ")");
  }
  augur_plugin_score out{};
  const std::int32_t rc = model_->descriptor().observe_symbol(
      session_, symbol, &out, next_.data(), static_cast<std::uint32_t>(next_.size()));
  if (rc == AUGUR_PLUGIN_E_SYMBOL)
    throw std::out_of_range("symbol " + std::to_string(symbol) + " rejected by the plugin");
  if (rc != AUGUR_PLUGIN_OK) plugin_error(*model_, "observe_symbol", rc);
  take(out);
  return score_;
}

std::optional<Score> PluginSession::observe_sample(const TrackSample& sample) {
  const auto& d = model_->descriptor();
  if (d.observe_sample == nullptr) {
    throw std::logic_error("model \"" + model_->name() +
                           "\" consumes observation symbols, not raw track samples");
  }
  const augur_track_sample in{sample.t, sample.x, sample.y, sample.vx, sample.vy};
  augur_plugin_score out{};
  const std::int32_t rc =
      d.observe_sample(session_, &in, &out, next_.data(), static_cast<std::uint32_t>(next_.size()));
  if (rc == AUGUR_PLUGIN_NO_EVENT) return std::nullopt;
  if (rc == AUGUR_PLUGIN_E_SAMPLE)
    throw std::invalid_argument("track sample rejected by plugin \"" + model_->name() + "\"");
  if (rc != AUGUR_PLUGIN_OK) plugin_error(*model_, "observe_sample", rc);
  take(out);
  return score_;
}

void PluginSession::reset() {
  model_->descriptor().reset(session_);
  initial_prediction();
}

}  // namespace

std::shared_ptr<const Model> load_plugin_model(const std::string& path, const std::string& copy_dir,
                                               const RegistryOptions& options) {
  const std::string copy = private_copy(path, copy_dir, options.max_plugin_bytes);
  dlerror();
  void* handle = dlopen(copy.c_str(), RTLD_NOW | RTLD_LOCAL);
  const std::string open_error = handle == nullptr ? dl_message(copy, path) : std::string();
  // The mapping keeps the inode alive; nothing is left in copy_dir, and the original file can be
  // overwritten, replaced or deleted without affecting this process.
  ::unlink(copy.c_str());
  if (handle == nullptr)
    fail("augur.plugin.103", path, "dlopen", "not a loadable shared library: " + open_error);
  auto library = std::make_shared<PluginLibrary>(handle);

  dlerror();
  void* symbol = dlsym(handle, AUGUR_PLUGIN_ENTRY_POINT);
  if (symbol == nullptr) {
    fail("augur.plugin.104", path, "dlsym",
         std::string("no entry point ") + AUGUR_PLUGIN_ENTRY_POINT +
             "(); is it declared extern \"C\" AUGUR_PLUGIN_EXPORT?");
  }
  augur_plugin_entry_fn entry_fn;
  static_assert(sizeof entry_fn == sizeof symbol, "function and object pointers differ in size");
  std::memcpy(&entry_fn, &symbol, sizeof entry_fn);
  const augur_plugin_descriptor* given = entry_fn();
  if (given == nullptr)
    fail("augur.plugin.105", path, AUGUR_PLUGIN_ENTRY_POINT, "the entry point returned NULL");

  // The three header fields are at fixed offsets in every ABI version.
  if (given->abi_major != AUGUR_PLUGIN_ABI_MAJOR) {
    fail("augur.plugin.106", path, "descriptor.abi_major",
         "plugin ABI " + std::to_string(given->abi_major) + "." + std::to_string(given->abi_minor) +
             " is not supported; this host supports ABI " + std::to_string(AUGUR_PLUGIN_ABI_MAJOR) +
             ".x (up to " + std::to_string(AUGUR_PLUGIN_ABI_MAJOR) + "." +
             std::to_string(AUGUR_PLUGIN_ABI_MINOR) +
             "); rebuild the plugin against this plugin.h");
  }
  if (given->struct_size < AUGUR_PLUGIN_DESCRIPTOR_MIN_SIZE_V1) {
    fail("augur.plugin.107", path, "descriptor.struct_size",
         "struct_size is " + std::to_string(given->struct_size) + ", expected at least " +
             std::to_string(AUGUR_PLUGIN_DESCRIPTOR_MIN_SIZE_V1) + " for ABI 1.x");
  }
  augur_plugin_descriptor d;
  std::memset(&d, 0, sizeof d);
  std::memcpy(&d, given, std::min<std::size_t>(given->struct_size, sizeof d));

  const char* missing = d.create_session == nullptr    ? "create_session"
                        : d.destroy_session == nullptr ? "destroy_session"
                        : d.reset == nullptr           ? "reset"
                                                       : nullptr;
  const bool raw = d.encoder != nullptr && std::strcmp(d.encoder, AUGUR_PLUGIN_ENCODER_RAW) == 0;
  if (missing == nullptr && raw && d.observe_sample == nullptr) missing = "observe_sample";
  if (missing == nullptr && !raw && d.observe_symbol == nullptr) missing = "observe_symbol";
  if (missing != nullptr) {
    fail("augur.plugin.108", path, std::string("descriptor.") + missing,
         std::string("required callback ") + missing + " is NULL");
  }

  CatalogEntry entry;
  entry.source_file = path;
  entry.kind = ModelKind::plugin;
  entry.name = d.name != nullptr ? d.name : "";
  if (!is_valid_model_name(entry.name)) {
    fail("augur.plugin.109", path, "descriptor.name",
         "name \"" + entry.name + "\" is not 1-64 characters of [A-Za-z0-9_.-]");
  }
  entry.version = d.version != nullptr ? d.version : "";
  entry.description = d.description != nullptr ? d.description : "";
  if (!(std::isfinite(d.expected_length) && d.expected_length > 0.0)) {
    fail("augur.plugin.109", path, "descriptor.expected_length",
         "expected_length is " + number(d.expected_length) + ", expected > 0");
  }
  if (!(d.threshold > 0.0 && d.threshold <= 1.0)) {
    fail("augur.plugin.109", path, "descriptor.threshold",
         "threshold is " + number(d.threshold) + ", expected in (0, 1]");
  }
  if (d.num_symbols == 0 || d.num_symbols > 65536) {
    fail("augur.plugin.109", path, "descriptor.num_symbols",
         "num_symbols is " + std::to_string(d.num_symbols) + ", expected 1..65536");
  }
  entry.expected_length = d.expected_length;
  entry.threshold = d.threshold;
  entry.num_symbols = static_cast<int>(d.num_symbols);
  entry.num_states = static_cast<int>(d.num_states);

  std::optional<EncoderSpec> encoder;
  if (d.encoder == nullptr) fail("augur.plugin.110", path, "descriptor.encoder", "encoder is NULL");
  if (raw) {
    entry.encoder = kRawEncoderKey;
  } else {
    try {
      encoder = parse_encoder_spec(parse_json_text(d.encoder, path), "descriptor.encoder");
    } catch (const Error& e) {
      throw Error("augur.plugin.110", path,
                  e.location().empty() ? "descriptor.encoder" : e.location(),
                  e.rule() + " (" + e.id() + ")");
    }
    if (encoder->alphabet_size() != entry.num_symbols) {
      fail("augur.plugin.111", path, "descriptor.num_symbols",
           "num_symbols is " + std::to_string(entry.num_symbols) + " but encoder " +
               encoder->key() + " has " + std::to_string(encoder->alphabet_size()) + " symbols");
    }
    entry.encoder = encoder->key();
  }

  std::shared_ptr<const BehaviorModel> behavior;
  if (d.hmm != nullptr) {
    if (raw)
      fail("augur.plugin.112", path, "descriptor.hmm",
           "a raw-sample plugin cannot export a discrete HMM");
    behavior = hmm_model(d, path, entry, *encoder, options);
    entry.num_states = behavior->hmm.num_states();
  }
  entry.status = ModelStatus::loaded;
  entry.load_time = std::chrono::system_clock::now();
  return std::make_shared<PluginModel>(std::move(entry), std::move(encoder), std::move(behavior),
                                       std::move(library), d);
}

}  // namespace detail
}  // namespace augur::registry
