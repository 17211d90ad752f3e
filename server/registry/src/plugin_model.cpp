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
#include "plugin_descriptor.hpp"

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
  if (in.fd < 0 && is_out_of_files(errno)) throw out_of_files_error(path, "cannot open", errno);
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
  if (out.fd < 0 && is_out_of_files(errno))
    throw out_of_files_error(path, "cannot create private copy " + copy, errno);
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

class PluginModel;

/// One agent's plugin session; keeps the model (hence the library) alive until destroyed.
class PluginSession final : public ScoringSession {
 public:
  PluginSession(std::shared_ptr<const PluginModel> model, augur_plugin_session* session);
  ~PluginSession() override;
  const Score& observe(int symbol) override;
  std::optional<Score> observe_sample(const TrackSample& sample) override;
  const Score& observe_features(const double* features, std::size_t size) override;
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
              std::shared_ptr<const BehaviorModel> behavior,
              std::shared_ptr<const DensityBehaviorModel> density,
              std::shared_ptr<PluginLibrary> library, const augur_plugin_descriptor& descriptor)
      : Model(std::move(entry), std::move(encoder), std::move(behavior), std::move(density)),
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
  if (model_->consumes_features()) {
    throw std::logic_error("model \"" + model_->name() +
                           "\" consumes feature vectors, not observation symbols");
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
    throw std::logic_error(
        "model \"" + model_->name() + "\" consumes " +
        (model_->consumes_features() ? "feature vectors" : "observation symbols") +
        ", not raw track samples");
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

const Score& PluginSession::observe_features(const double* features, std::size_t size) {
  const auto& d = model_->descriptor();
  if (d.observe_features == nullptr) return ScoringSession::observe_features(features, size);
  // The same checks, before anything changes, as a density model file's session
  // (DensityForwardFilter::observe); the plugin checks again (AUGUR_PLUGIN_E_ARGUMENT/_SAMPLE).
  if (size != d.feature_dimension) {
    throw std::invalid_argument("observation has " + std::to_string(size) + " features, expected " +
                                std::to_string(d.feature_dimension));
  }
  for (std::size_t f = 0; f < size; ++f) {
    if (!std::isfinite(features[f])) {
      throw std::invalid_argument("feature " + std::to_string(f) + " is " +
                                  (std::isnan(features[f]) ? "NaN" : "infinite") +
                                  ", expected a finite number");
    }
  }
  augur_plugin_score out{};
  // No symbol to predict: the host asks for no state distribution (Score::next_symbol stays
  // empty, as for a density model file).
  const std::int32_t rc =
      d.observe_features(session_, features, static_cast<std::uint32_t>(size), &out, nullptr, 0);
  if (rc == AUGUR_PLUGIN_E_SAMPLE || rc == AUGUR_PLUGIN_E_ARGUMENT) {
    throw std::invalid_argument("feature vector rejected by plugin \"" + model_->name() +
                                "\" (code " + std::to_string(rc) + ")");
  }
  if (rc != AUGUR_PLUGIN_OK) plugin_error(*model_, "observe_features", rc);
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
  errno = 0;
  void* handle = dlopen(copy.c_str(), RTLD_NOW | RTLD_LOCAL);
  // glibc's dlopen leaves the errno of the open or mmap that failed (dlerror quotes its text).
  const int open_errno = errno;
  const std::string open_error = handle == nullptr ? dl_message(copy, path) : std::string();
  // The mapping keeps the inode alive; nothing is left in copy_dir, and the original file can be
  // overwritten, replaced or deleted without affecting this process.
  ::unlink(copy.c_str());
  if (handle == nullptr && is_out_of_files(open_errno))
    throw out_of_files_error(path, "dlopen", open_errno);
  if (handle == nullptr && open_errno == ENOMEM) throw out_of_memory_error(path);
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
  CheckedDescriptor checked = check_plugin_descriptor(given, path, options);
  return std::make_shared<PluginModel>(std::move(checked.entry), std::move(checked.encoder),
                                       std::move(checked.behavior), std::move(checked.density),
                                       std::move(library), checked.descriptor);
}

}  // namespace detail
}  // namespace augur::registry
