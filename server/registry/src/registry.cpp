// registry.cpp: the model registry: directory scan, inotify watcher with debounce, atomic catalogue
// swaps.
#include "augur/registry/registry.hpp"

#include <dirent.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/inotify.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <new>
#include <set>
#include <stdexcept>
#include <utility>

#include "loaders.hpp"

namespace augur::registry {

const char* to_string(ModelKind kind) {
  return kind == ModelKind::json ? "json" : "so";
}
const char* to_string(ModelStatus status) {
  return status == ModelStatus::loaded ? "loaded" : "error";
}

const Score& ScoringSession::observe_features(const double*, std::size_t) {
  throw std::logic_error(
      "this model consumes observation symbols or raw samples, not feature "
      "vectors");
}

double ScoringSession::next_symbol_probability(int symbol) const {
  const std::vector<double>& next = current().next_symbol;
  return symbol >= 0 && static_cast<std::size_t>(symbol) < next.size()
             ? next[static_cast<std::size_t>(symbol)]
             : 0.0;
}

void ScoringSession::predict_next_symbol(std::vector<double>& next_symbol) const {
  next_symbol = current().next_symbol;
}

std::shared_ptr<const Model> Catalog::find(std::string_view name) const {
  auto it = std::lower_bound(
      models.begin(), models.end(), name,
      [](const std::shared_ptr<const Model>& m, std::string_view n) { return m->name() < n; });
  return it != models.end() && (*it)->name() == name ? *it : nullptr;
}

std::vector<std::shared_ptr<const Model>> Catalog::with_encoder(
    std::string_view encoder_key) const {
  std::vector<std::shared_ptr<const Model>> out;
  for (const auto& m : models) {
    if (m->entry().encoder == encoder_key) out.push_back(m);
  }
  return out;
}

std::vector<std::string> Catalog::encoder_keys() const {
  std::set<std::string> keys;
  for (const auto& m : models) keys.insert(m->entry().encoder);
  return {keys.begin(), keys.end()};
}

std::size_t Catalog::num_errors() const {
  return static_cast<std::size_t>(std::count_if(
      entries.begin(), entries.end(), [](const CatalogEntry& e) { return !e.last_error.empty(); }));
}

namespace detail {

std::string file_stem(const std::string& path) {
  return std::filesystem::path(path).stem().string();
}

std::string make_private_copy_dir() {
  const char* tmp = std::getenv("TMPDIR");
  std::string pattern =
      std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/augur-plugins-XXXXXX";
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  if (::mkdtemp(buffer.data()) == nullptr) {
    throw Error("augur.registry.103", pattern, "mkdtemp",
                std::string("cannot create a private directory for plugin copies: ") +
                    std::strerror(errno));
  }
  return buffer.data();
}

void remove_private_copy_dir(const std::string& dir) {
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

}  // namespace detail

namespace {

enum class FileType { none, json, plugin };

FileType file_type(const std::string& name) {
  if (name.empty() || name[0] == '.') return FileType::none;  // hidden, editor swap files
  auto ends_with = [&](const char* suffix) {
    const std::size_t n = std::strlen(suffix);
    return name.size() > n && name.compare(name.size() - n, n, suffix) == 0;
  };
  if (ends_with(".json")) return FileType::json;
  if (ends_with(".so")) return FileType::plugin;
  return FileType::none;
}

/// What identifies one version of a file on disk (for rescan's "unchanged" test).
struct Stamp {
  dev_t dev = 0;
  ino_t ino = 0;
  off_t size = -1;
  std::int64_t mtime_ns = 0;
  std::int64_t ctime_ns = 0;
  bool operator==(const Stamp& o) const {
    return dev == o.dev && ino == o.ino && size == o.size && mtime_ns == o.mtime_ns &&
           ctime_ns == o.ctime_ns;
  }
};

std::optional<Stamp> stamp_of(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return std::nullopt;
  Stamp s;
  s.dev = st.st_dev;
  s.ino = st.st_ino;
  s.size = st.st_size;
  s.mtime_ns = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  s.ctime_ns = static_cast<std::int64_t>(st.st_ctim.tv_sec) * 1000000000 + st.st_ctim.tv_nsec;
  return s;
}

struct FileRecord {
  CatalogEntry entry;
  std::shared_ptr<const Model> serving;  // null when nothing from this file serves
  Stamp stamp;
};

constexpr const char* kDuplicateId = "augur.registry.201";

/// True for a failure for want of open files or memory (retried, see detail::kResourceRetry).
bool is_resource_failure(const std::string& id) {
  return id == detail::kOutOfFilesId || id == detail::kOutOfMemoryId;
}

/// The warning for a model some of whose states always send the forward step into log space
/// (Hmm::log_space_states): it loads and scores correctly, only slower.
std::string log_space_warning(const std::string& path, const std::vector<int>& states) {
  std::string list;
  for (const int state : states) list += (list.empty() ? "" : ", ") + std::to_string(state);
  return path + ": /hmm/A: " + (states.size() == 1 ? "state " : "states ") + list +
         (states.size() == 1 ? " has" : " have") +
         " a transition too small for linear forward steps; every step from a distribution in "
         "which it has positive probability runs in log space (about 20x slower) "
         "[augur.registry.301]";
}
/// A pending-change key (never a file path) that stands for "rescan the whole directory".
const std::string kRescanEverything = "*";

}  // namespace

namespace detail {
struct RegistryState {
  // Serialises loading (watcher thread and rescan() callers). Guards `files`, `revision`,
  // `started`.
  std::mutex load_mutex;
  std::map<std::string, FileRecord> files;  // by path
  std::uint64_t revision = 0;
  bool started = false;
  bool changed = false;  // files changed since the last publication

  mutable std::mutex snapshot_mutex;  // guards `current` only (held for a pointer copy)
  Snapshot current = std::make_shared<const Catalog>();

  std::mutex subscribers_mutex;  // guards `subscribers`, `next_id`
  std::map<ModelRegistry::SubscriptionId, ModelRegistry::Subscriber> subscribers;
  ModelRegistry::SubscriptionId next_id = 1;
  std::recursive_mutex notify_mutex;  // held while subscribers run; orders publications

  std::string copy_dir;
  bool owns_copy_dir = false;
  int inotify_fd = -1;
  int watch_descriptor = -1;  // the models directory's, in inotify_fd
  int wake_fd = -1;
  std::vector<std::string> log_lines;  // collected under load_mutex, emitted after it

  void log(std::string line) { log_lines.push_back(std::move(line)); }
};
}  // namespace detail
using detail::RegistryState;

ModelRegistry::ModelRegistry(std::string models_dir, RegistryOptions options)
    : directory_(std::move(models_dir)),
      options_(std::move(options)),
      state_(std::make_unique<RegistryState>()) {
  std::error_code ec;
  const auto absolute = std::filesystem::absolute(directory_, ec);
  if (!ec) directory_ = absolute.lexically_normal().string();
  while (directory_.size() > 1 && directory_.back() == '/') directory_.pop_back();
  struct stat st {};
  std::string problem;
  if (::stat(directory_.c_str(), &st) != 0) {
    problem = std::strerror(errno);
  } else if (!S_ISDIR(st.st_mode)) {
    problem = "not a directory";
  } else if (::access(directory_.c_str(), R_OK | X_OK) != 0) {
    problem = std::strerror(errno);
  }
  if (!problem.empty()) {
    throw Error("augur.registry.101", directory_, "directory",
                "the models directory is not a readable directory: " + problem);
  }
  if (options_.plugin_copy_dir.empty()) {
    state_->copy_dir = detail::make_private_copy_dir();
    state_->owns_copy_dir = true;
  } else {
    state_->copy_dir = options_.plugin_copy_dir;
  }
}

ModelRegistry::~ModelRegistry() {
  stop();
  if (state_->owns_copy_dir) detail::remove_private_copy_dir(state_->copy_dir);
}

namespace {

std::shared_ptr<const Model> load_file(const std::string& path, const std::string& copy_dir,
                                       const RegistryOptions& options) {
  std::string name = std::filesystem::path(path).filename().string();
  if (file_type(name) == FileType::plugin)
    return detail::load_plugin_model(path, copy_dir, options);
  return detail::load_json_model(path, options);
}

}  // namespace

std::shared_ptr<const Model> load_model_file(const std::string& path,
                                             const RegistryOptions& options) {
  std::string dir = options.plugin_copy_dir;
  const bool own = dir.empty();
  if (own) dir = detail::make_private_copy_dir();
  try {
    auto model = load_file(path, dir, options);
    if (own) detail::remove_private_copy_dir(dir);
    return model;
  } catch (...) {
    if (own) detail::remove_private_copy_dir(dir);
    throw;
  }
}

namespace {

/// The loading half of the registry; every function runs with State::load_mutex held.
class Loader {
 public:
  Loader(RegistryState& state, const std::string& directory, const RegistryOptions& options)
      : s_(state), directory_(directory), options_(options) {}

  /// (Re)loads `path`, or drops it when it is gone. `force` reloads even an unchanged file.
  void refresh(const std::string& path, bool force) {
    const auto stamp = stamp_of(path);
    auto it = s_.files.find(path);
    if (!stamp.has_value()) {
      if (it == s_.files.end()) return;
      const std::string name = it->second.serving != nullptr ? it->second.serving->name() : "";
      s_.log("removed " + path + (name.empty() ? "" : " (model \"" + name + "\")"));
      s_.files.erase(it);
      s_.changed = true;
      if (!name.empty()) retry_waiting();
      return;
    }
    if (!force && it != s_.files.end() && it->second.stamp == *stamp) return;
    load(path, *stamp);
  }

  /// Full directory pass: new and changed files load (oldest first, so that of two files with
  /// one name the older keeps it), vanished files go, failed files are retried.
  void scan() {
    std::vector<std::pair<Stamp, std::string>> present;
    if (DIR* dir = ::opendir(directory_.c_str())) {
      while (const dirent* e = ::readdir(dir)) {
        if (file_type(e->d_name) == FileType::none) continue;
        const std::string path = directory_ + "/" + e->d_name;
        if (auto st = stamp_of(path)) present.emplace_back(*st, path);
      }
      ::closedir(dir);
    } else {
      s_.log("cannot read " + directory_ + ": " + std::strerror(errno));
      return;
    }
    std::set<std::string> seen;
    for (const auto& p : present) seen.insert(p.second);
    std::vector<std::string> gone;
    for (const auto& [path, record] : s_.files) {
      if (seen.count(path) == 0) gone.push_back(path);
    }
    for (const auto& path : gone) refresh(path, false);
    std::sort(present.begin(), present.end(), [](const auto& a, const auto& b) {
      return a.first.mtime_ns != b.first.mtime_ns ? a.first.mtime_ns < b.first.mtime_ns
                                                  : a.second < b.second;
    });
    for (const auto& [stamp, path] : present) {
      auto it = s_.files.find(path);
      const bool failed = it != s_.files.end() && !it->second.entry.last_error.empty();
      refresh(path, failed);
    }
  }

 private:
  void load(const std::string& path, const Stamp& stamp) {
    FileRecord& record = s_.files[path];
    const bool is_new = record.entry.source_file.empty();
    const std::string previous_error = record.entry.last_error;
    const bool changed_before = s_.changed;
    record.stamp = stamp;
    s_.changed = true;
    // A retry (detail::kResourceRetry) that fails as before changes nothing: no new revision, no
    // log.
    const auto reject_resource = [&](const Error& e) {
      if (e.what() == previous_error) {
        s_.changed = changed_before;
        return;
      }
      reject(record, path, e.id(), e.what());
    };
    std::shared_ptr<const Model> model;
    try {
      model = load_file(path, s_.copy_dir, options_);
    } catch (const Error& e) {
      if (is_resource_failure(e.id())) {
        reject_resource(e);
      } else {
        reject(record, path, e.id(), e.what());
      }
      return;
    } catch (const std::bad_alloc&) {
      // Out of memory (RLIMIT_AS, or the system): retried, as a file at fault is not.
      reject_resource(detail::out_of_memory_error(path));
      return;
    } catch (const std::exception& e) {
      // Not an augur::Error (e.g. std::bad_alloc from a hostile size): still never fatal.
      reject(record, path, "augur.registry.105",
             path + ": load: " + e.what() + " [augur.registry.105]");
      return;
    }
    const std::string& name = model->name();
    for (const auto& [other_path, other] : s_.files) {
      if (other_path != path && other.serving != nullptr && other.serving->name() == name) {
        reject(record, path, kDuplicateId,
               path + ": /name: model name \"" + name + "\" is already served by " + other_path +
                   " [" + kDuplicateId + "]");
        return;
      }
    }
    const std::string previous = record.serving != nullptr ? record.serving->name() : "";
    record.serving = model;
    record.entry = model->entry();
    s_.log(std::string(is_new || previous.empty() ? "loaded " : "replaced ") + path + " (model \"" +
           name + "\", " + to_string(model->kind()) + ")");
    if (model->behavior_model() != nullptr) {
      const std::vector<int> states = model->behavior_model()->hmm.log_space_states();
      if (!states.empty()) s_.log(log_space_warning(path, states));
    }
    if (!previous.empty() && previous != name) retry_waiting();
  }

  void reject(FileRecord& record, const std::string& path, const std::string& id,
              const std::string& message) {
    record.entry.last_error = message;
    record.entry.last_error_id = id;
    if (record.serving != nullptr) {
      record.entry.status = ModelStatus::loaded;  // the previous version keeps serving
      s_.log("rejected " + path + ", keeping the loaded version: " + message);
    } else {
      CatalogEntry entry;
      entry.name = detail::file_stem(path);
      entry.source_file = path;
      entry.kind = file_type(std::filesystem::path(path).filename().string()) == FileType::plugin
                       ? ModelKind::plugin
                       : ModelKind::json;
      entry.status = ModelStatus::error;
      entry.last_error = message;
      entry.last_error_id = id;
      entry.load_time = std::chrono::system_clock::now();
      record.entry = std::move(entry);
      s_.log("rejected " + path + ": " + message);
    }
  }

  /// Files that lost a name clash get another chance once a name is released.
  void retry_waiting() {
    std::vector<std::pair<std::string, Stamp>> waiting;
    for (const auto& [path, record] : s_.files) {
      if (record.entry.last_error_id == kDuplicateId) waiting.emplace_back(path, record.stamp);
    }
    for (const auto& [path, stamp] : waiting) {
      if (auto current = stamp_of(path)) load(path, *current);
    }
  }

  RegistryState& s_;
  const std::string& directory_;
  const RegistryOptions& options_;
};

Snapshot build_snapshot(const RegistryState& s) {
  auto catalog = std::make_shared<Catalog>();
  catalog->revision = s.revision;
  for (const auto& [path, record] : s.files) {
    catalog->entries.push_back(record.entry);
    if (record.serving != nullptr) catalog->models.push_back(record.serving);
  }
  std::sort(catalog->models.begin(), catalog->models.end(),
            [](const auto& a, const auto& b) { return a->name() < b->name(); });
  return catalog;
}

}  // namespace

namespace {

/// The inotify events the watcher asks for on the models directory.
constexpr std::uint32_t kWatchMask = IN_CREATE | IN_CLOSE_WRITE | IN_MOVED_TO | IN_MOVED_FROM |
                                     IN_DELETE | IN_MODIFY | IN_ATTRIB | IN_DELETE_SELF |
                                     IN_MOVE_SELF | IN_ONLYDIR;

/// A file that is still open for writing (IN_CREATE or IN_MODIFY without IN_CLOSE_WRITE yet) is
/// loaded once its writer closes it; a writer that keeps it open and quiet this long is taken
/// to be done (e.g. one that never closes).
constexpr auto kOpenWriterQuiet = std::chrono::seconds(10);

/// True when `path` is a regular file (not a symbolic link) of size 0.
bool is_empty_file(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && st.st_size == 0;
}

/// While the models directory is gone (deleted, or moved away before a new one is moved in),
/// the watcher looks for it again this often.
constexpr auto kDirectoryRetry = std::chrono::milliseconds(100);

}  // namespace

void ModelRegistry::reload(const std::vector<std::string>* paths) {
  Snapshot published;
  std::vector<std::string> lines;
  std::unique_lock<std::recursive_mutex> notify(state_->notify_mutex, std::defer_lock);
  {
    std::lock_guard<std::mutex> lock(state_->load_mutex);
    Loader loader(*state_, directory_, options_);
    if (paths == nullptr) {
      loader.scan();
    } else {
      for (const auto& path : *paths) loader.refresh(path, true);
    }
    if (state_->changed || state_->revision == 0) {
      state_->changed = false;
      ++state_->revision;
      published = build_snapshot(*state_);
      std::lock_guard<std::mutex> swap(state_->snapshot_mutex);
      state_->current = published;
    }
    lines.swap(state_->log_lines);
    // Taken before load_mutex is released, so subscribers see snapshots in publication order.
    notify.lock();
  }
  if (options_.log) {
    for (const auto& line : lines) options_.log(line);
  }
  if (published == nullptr) return;
  std::vector<Subscriber> subscribers;
  {
    std::lock_guard<std::mutex> lock(state_->subscribers_mutex);
    for (const auto& [id, subscriber] : state_->subscribers) subscribers.push_back(subscriber);
  }
  for (const auto& subscriber : subscribers) subscriber(published);
}

Snapshot ModelRegistry::rescan() {
  reload(nullptr);
  return snapshot();
}

void ModelRegistry::start() {
  {
    std::lock_guard<std::mutex> lock(state_->load_mutex);
    if (state_->started) return;
    state_->started = true;
  }
  if (options_.watch) {
    // Watch before the first scan, so that nothing written during the scan is missed.
    state_->inotify_fd = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
    if (state_->inotify_fd < 0) {
      throw Error("augur.registry.102", directory_, "inotify_init1", std::strerror(errno));
    }
    state_->watch_descriptor =
        ::inotify_add_watch(state_->inotify_fd, directory_.c_str(), kWatchMask);
    if (state_->watch_descriptor < 0) {
      const std::string why = std::strerror(errno);
      ::close(state_->inotify_fd);
      state_->inotify_fd = -1;
      throw Error("augur.registry.102", directory_, "inotify_add_watch",
                  "cannot watch the models directory: " + why +
                      (errno == ENOSPC ? " (raise fs.inotify.max_user_watches)" : ""));
    }
    state_->wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (state_->wake_fd < 0) {
      const std::string why = std::strerror(errno);
      ::close(state_->inotify_fd);
      state_->inotify_fd = -1;
      throw Error("augur.registry.102", directory_, "eventfd", why);
    }
  }
  rescan();
  if (options_.watch) watcher_ = std::thread([this] { watch_loop(); });
}

void ModelRegistry::stop() {
  if (watcher_.joinable()) {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(state_->wake_fd, &one, sizeof one);
    watcher_.join();
  }
  if (state_->inotify_fd >= 0) ::close(state_->inotify_fd);
  if (state_->wake_fd >= 0) ::close(state_->wake_fd);
  state_->inotify_fd = -1;
  state_->watch_descriptor = -1;
  state_->wake_fd = -1;
  std::lock_guard<std::mutex> lock(state_->load_mutex);
  state_->started = false;
}

void ModelRegistry::watch_loop() {
  using Clock = std::chrono::steady_clock;
  struct Pending {
    Clock::time_point due;  // when it will have been quiet long enough
    bool writing = false;   // still open for writing: wait for IN_CLOSE_WRITE
  };
  std::map<std::string, Pending> pending;  // by path
  bool full_rescan = false;
  int watch = -1;  // the directory's watch descriptor; -1 while the directory is not watched
  {
    std::lock_guard<std::mutex> lock(state_->load_mutex);
    watch = state_->watch_descriptor;
  }
  // Re-arms the watch on the directory's path (a new directory may have been renamed over it);
  // true when it is watched again, then everything is rescanned.
  auto rewatch = [&]() {
    if (watch >= 0) ::inotify_rm_watch(state_->inotify_fd, watch);
    watch = ::inotify_add_watch(state_->inotify_fd, directory_.c_str(), kWatchMask);
    if (watch < 0) return false;
    if (options_.log) options_.log("watching " + directory_ + " again; rescanning it");
    full_rescan = true;
    return true;
  };
  // Files that failed for want of open files or memory, and when they are tried again.
  const auto resource_failures = [&] {
    std::vector<std::string> paths;
    std::lock_guard<std::mutex> lock(state_->load_mutex);
    for (const auto& [path, record] : state_->files) {
      if (is_resource_failure(record.entry.last_error_id)) paths.push_back(path);
    }
    return paths;
  };
  auto next_resource_retry = Clock::now() + detail::kResourceRetry;
  alignas(inotify_event) char buffer[64 * 1024];
  for (;;) {
    int timeout_ms = -1;
    const bool retrying = !resource_failures().empty();
    if (full_rescan) {
      timeout_ms = 0;
    } else if (watch < 0) {
      timeout_ms = static_cast<int>(kDirectoryRetry.count());
    } else if (!pending.empty()) {
      Clock::time_point earliest = Clock::time_point::max();
      for (const auto& [path, item] : pending) earliest = std::min(earliest, item.due);
      const auto wait =
          std::chrono::ceil<std::chrono::milliseconds>(earliest - Clock::now()).count();
      timeout_ms = static_cast<int>(std::max<long long>(0, wait));
    }
    if (retrying) {
      const auto wait =
          std::chrono::ceil<std::chrono::milliseconds>(next_resource_retry - Clock::now()).count();
      const int retry_ms = static_cast<int>(std::max<long long>(0, wait));
      timeout_ms = timeout_ms < 0 ? retry_ms : std::min(timeout_ms, retry_ms);
    }
    pollfd fds[2] = {{state_->inotify_fd, POLLIN, 0}, {state_->wake_fd, POLLIN, 0}};
    const int ready = ::poll(fds, 2, timeout_ms);
    if (ready < 0 && errno != EINTR) {
      if (options_.log) options_.log(std::string("inotify poll failed: ") + std::strerror(errno));
      return;
    }
    if (fds[1].revents != 0) return;  // stop()
    bool directory_replaced = false;
    if (ready > 0 && (fds[0].revents & POLLIN) != 0) {
      for (;;) {
        const ssize_t n = ::read(state_->inotify_fd, buffer, sizeof buffer);
        if (n <= 0) break;
        for (ssize_t at = 0; at < n;) {
          const auto* event = reinterpret_cast<const inotify_event*>(buffer + at);
          at += static_cast<ssize_t>(sizeof(inotify_event) + event->len);
          if ((event->mask & IN_Q_OVERFLOW) != 0) {
            full_rescan = true;
            continue;
          }
          if (event->wd != watch) continue;  // an old directory's watch, being removed
          if ((event->mask & (IN_DELETE_SELF | IN_MOVE_SELF | IN_IGNORED)) != 0) {
            directory_replaced = true;
            continue;
          }
          if (event->len == 0) continue;
          const std::string name(event->name);
          if (name.compare(0, 2, "..") == 0 && (event->mask & IN_MOVED_TO) != 0) {
            // An atomic swap of a "..data" symlink (Kubernetes ConfigMap/Secret volumes, and
            // other deployers): the model files are symlinks through it, so re-read them all.
            pending[kRescanEverything] = Pending{Clock::now() + options_.debounce, false};
            continue;
          }
          if ((event->mask & IN_ISDIR) != 0 || file_type(name) == FileType::none) continue;
          const std::string path = directory_ + "/" + name;
          Pending& item = pending[path];
          if ((event->mask & IN_MODIFY) != 0) {
            item.writing = true;
          } else if ((event->mask & IN_CREATE) != 0) {
            // A file just made by open(O_CREAT) is empty and open for writing; a link (hard or
            // symbolic) arrives complete and is never "closed after writing".
            item.writing = is_empty_file(path);
          } else if ((event->mask & (IN_CLOSE_WRITE | IN_MOVED_TO | IN_MOVED_FROM | IN_DELETE)) !=
                     0) {
            item.writing = false;
          }
          item.due = Clock::now() + (item.writing ? kOpenWriterQuiet : options_.debounce);
        }
      }
    }
    if (directory_replaced) {
      // The watched directory was deleted or moved (e.g. a new one renamed over its path, or
      // swapped with renameat2(RENAME_EXCHANGE)): what is at the path now is what counts.
      if (options_.log)
        options_.log("the models directory " + directory_ +
                     " was removed, moved or replaced; models stay loaded until it is back");
      pending.clear();
      if (!rewatch()) watch = -1;
    } else if (watch < 0) {
      rewatch();
    }
    const auto now = Clock::now();
    std::vector<std::string> due;
    for (auto it = pending.begin(); it != pending.end();) {
      if (full_rescan || it->second.due <= now) {
        due.push_back(it->first);
        it = pending.erase(it);
      } else {
        ++it;
      }
    }
    if (full_rescan || std::find(due.begin(), due.end(), kRescanEverything) != due.end()) {
      full_rescan = false;
      reload(nullptr);
      continue;
    }
    if (retrying && now >= next_resource_retry) {
      for (const auto& path : resource_failures()) {
        if (std::find(due.begin(), due.end(), path) == due.end()) due.push_back(path);
      }
    }
    if (now >= next_resource_retry) next_resource_retry = now + detail::kResourceRetry;
    if (!due.empty()) reload(&due);
  }
}

Snapshot ModelRegistry::snapshot() const {
  std::lock_guard<std::mutex> lock(state_->snapshot_mutex);
  return state_->current;
}

ModelRegistry::SubscriptionId ModelRegistry::subscribe(Subscriber subscriber) {
  std::lock_guard<std::mutex> lock(state_->subscribers_mutex);
  const SubscriptionId id = state_->next_id++;
  state_->subscribers.emplace(id, std::move(subscriber));
  return id;
}

void ModelRegistry::unsubscribe(SubscriptionId id) {
  {
    std::lock_guard<std::mutex> lock(state_->subscribers_mutex);
    state_->subscribers.erase(id);
  }
  // Wait for a notification in progress (it may hold a copy of the callback) to finish.
  std::lock_guard<std::recursive_mutex> wait(state_->notify_mutex);
}

}  // namespace augur::registry
