// system_support.cpp: processes, temporary model files and the DDS test bus for system tests.
#include "system_support.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "augur/dds/json_views.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"

namespace augur::test {
namespace fs = std::filesystem;

TempDir::TempDir() {
  const char* base = std::getenv("TMPDIR");
  std::string pattern = std::string(base != nullptr ? base : "/tmp") + "/augurd-test-XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

Process::Process(const std::vector<std::string>& argv, const std::string& log_path)
    : log_path_(log_path) {
  std::vector<char*> args;
  for (const auto& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
  args.push_back(nullptr);
  pid_ = fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    execv(args[0], args.data());
    _exit(127);
  }
}

Process::~Process() {
  if (running()) {
    kill(pid_, SIGKILL);
    wait(5s);
  }
}

bool Process::running() {
  if (exit_code_.has_value()) return false;
  int status = 0;
  const pid_t done = waitpid(pid_, &status, WNOHANG);
  if (done == pid_) {
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return false;
  }
  return true;
}

void Process::send(int signal) const {
  kill(pid_, signal);
}

std::optional<int> Process::wait(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (running()) {
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(10ms);
  }
  return exit_code_;
}

std::string Process::log() const {
  std::ifstream in(log_path_);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

namespace {

/// A "Name:   N kB" field of /proc/PID/status, in KiB; -1 when absent.
long status_kib(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field, 0) == 0) return std::stol(line.substr(field.size()));
  }
  return -1;
}

}  // namespace

long Process::rss_kib() const {
  return status_kib(pid_, "VmRSS:");
}

long Process::peak_rss_kib() const {
  return status_kib(pid_, "VmHWM:");
}

namespace {

std::string read_all(int fd) {
  std::string out;
  char buffer[4096];
  ssize_t n = 0;
  while ((n = read(fd, buffer, sizeof buffer)) > 0) out.append(buffer, static_cast<std::size_t>(n));
  return out;
}

CommandResult run(const std::string& program, const std::vector<std::string>& args,
                  std::chrono::milliseconds timeout) {
  TempDir dir;
  const std::string out_path = dir.file("out");
  const std::string err_path = dir.file("err");
  std::vector<std::string> argv{program};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> raw;
  for (auto& arg : argv) raw.push_back(arg.data());
  raw.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(out, STDOUT_FILENO);
    dup2(err, STDERR_FILENO);
    execv(raw[0], raw.data());
    _exit(127);
  }
  CommandResult result;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() >= deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(5ms);
  }
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  const int out = open(out_path.c_str(), O_RDONLY);
  result.out = read_all(out);
  close(out);
  const int err = open(err_path.c_str(), O_RDONLY);
  result.err = read_all(err);
  close(err);
  return result;
}

std::vector<double> random_row(std::mt19937_64& rng, int size) {
  std::uniform_real_distribution<double> uniform(0.1, 1.0);
  std::vector<double> row(static_cast<std::size_t>(size));
  double sum = 0;
  for (auto& value : row) sum += value = uniform(rng);
  for (auto& value : row) value /= sum;
  return row;
}

}  // namespace

CommandResult run_program(const std::string& program, const std::vector<std::string>& args,
                          std::chrono::milliseconds timeout) {
  return run(program, args, timeout);
}

CommandResult run_cli(const std::vector<std::string>& args, std::chrono::milliseconds timeout) {
  return run(AUGUR_CLI_PATH, args, timeout);
}

std::string augurd_path() {
  const char* other = std::getenv("AUGUR_TEST_AUGURD");
  return other != nullptr && *other != '\0' ? other : AUGURD_PATH;
}

CommandResult run_daemon_to_exit(const std::vector<std::string>& args,
                                 std::chrono::milliseconds timeout) {
  return run(augurd_path(), args, timeout);
}

nlohmann::json external_encoder(int symbols, const std::string& channel) {
  return {{"name", "external"}, {"channel", channel}, {"alphabet_size", symbols}};
}

nlohmann::json model_json(const ModelSpec& spec) {
  std::mt19937_64 rng(spec.seed);
  nlohmann::json a = nlohmann::json::array();
  nlohmann::json b = nlohmann::json::array();
  for (int i = 0; i < spec.states; ++i) a.push_back(random_row(rng, spec.states));
  for (int i = 0; i < spec.states; ++i) b.push_back(random_row(rng, spec.symbols));
  return {{"format", "augur.behavior/1"},
          {"name", spec.name},
          {"version", spec.version},
          {"description", "sampled for a system test"},
          {"encoder", spec.encoder},
          {"hmm", {{"pi", random_row(rng, spec.states)}, {"A", a}, {"B", b}}},
          {"expected_length", spec.expected_length},
          {"threshold", spec.threshold}};
}

Hmm model_hmm(const ModelSpec& spec) {
  const nlohmann::json hmm = model_json(spec).at("hmm");
  const int n = spec.states;
  const int m = spec.symbols;
  Eigen::VectorXd pi(n);
  Eigen::MatrixXd a(n, n);
  Eigen::MatrixXd b(n, m);
  for (int i = 0; i < n; ++i) {
    pi(i) = hmm["pi"][static_cast<std::size_t>(i)].get<double>();
    for (int j = 0; j < n; ++j)
      a(i, j) = hmm["A"][static_cast<std::size_t>(i)][static_cast<std::size_t>(j)].get<double>();
    for (int k = 0; k < m; ++k)
      b(i, k) = hmm["B"][static_cast<std::size_t>(i)][static_cast<std::size_t>(k)].get<double>();
  }
  return Hmm(pi, a, b);
}

void write_file(const std::string& path, const std::string& contents) {
  const std::string temporary =
      fs::path(path).parent_path() / ("." + fs::path(path).filename().string() + ".tmp");
  {
    std::ofstream out(temporary, std::ios::binary);
    out << contents;
  }
  fs::rename(temporary, path);
}

void write_model(const std::string& path, const ModelSpec& spec) {
  write_file(path, model_json(spec).dump(2));
}

void claim_domain(std::uint32_t domain) {
  static std::mutex mutex;
  static std::set<std::uint32_t> claimed;
  std::lock_guard<std::mutex> lock(mutex);
  if (claimed.count(domain) > 0) return;
  const std::string path = "/tmp/augur-test-dds-domain-" + std::to_string(domain) + ".lock";
  // O_CLOEXEC: augurd and the CLIs started later must not inherit (and so hold) the claim.
  // Read-only is enough for flock, and works on a lock file another user made.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) throw std::runtime_error("cannot open " + path);
  const auto deadline = std::chrono::steady_clock::now() + 10min;
  bool reported = false;
  while (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (std::chrono::steady_clock::now() >= deadline) {
      ::close(fd);
      throw std::runtime_error("DDS domain " + std::to_string(domain) +
                               " stayed claimed by another test process for 10 minutes (" + path +
                               ")");
    }
    if (!reported) {
      std::fprintf(stderr, "DDS domain %u is in use by another test run; waiting for it\n", domain);
      reported = true;
    }
    std::this_thread::sleep_for(100ms);
  }
  claimed.insert(domain);  // the descriptor stays open until the process exits
}

Daemon::Daemon(std::uint32_t domain, const std::string& models_dir,
               const std::vector<std::string>& extra_args) {
  claim_domain(domain);
  std::vector<std::string> argv{augurd_path(), "--models", models_dir, "--domain",
                                std::to_string(domain)};
  argv.insert(argv.end(), extra_args.begin(), extra_args.end());
  process_ = std::make_unique<Process>(argv, log_dir_.file("augurd.log"));
}

Daemon::~Daemon() {
  if (process_->running()) {
    process_->send(SIGTERM);
    process_->wait(10s);
  }
}

TestBus::TestBus(std::uint32_t domain, const std::string& dds_config, Estimates estimates) {
  claim_domain(domain);
  participant_ = std::make_unique<dds::Participant>(domain, dds_config);
  const dds_entity_t p = participant_->handle();
  const dds::Qos input = dds::input_stream_qos();
  const dds::Qos lossless = dds::lossless_reader_qos();
  const dds::Qos latest = dds::latest_state_qos();
  tracks_writer_ = dds::check(
      dds_create_writer(
          p, participant_->topic(&augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic),
          input.get(), nullptr),
      "writer");
  observations_writer_ = dds::check(
      dds_create_writer(
          p,
          participant_->topic(&augur_msgs_msg_dds__ObservationArray__desc, dds::kObservationsTopic),
          input.get(), nullptr),
      "writer");
  if (estimates == Estimates::read) {
    estimates_reader_ = dds::check(
        dds_create_reader(p,
                          participant_->topic(&augur_msgs_msg_dds__BehaviorEstimate__desc,
                                              dds::kLikelihoodsTopic),
                          lossless.get(), nullptr),
        "reader");
  }
  catalog_reader_ = dds::check(
      dds_create_reader(
          p, participant_->topic(&augur_msgs_msg_dds__ModelCatalog__desc, dds::kModelsTopic),
          latest.get(), nullptr),
      "reader");
  control_ = std::make_unique<dds::ControlClient>(*participant_);
}

TestBus::~TestBus() {
  control_.reset();
  participant_.reset();
}

void TestBus::wait_for_daemon(std::chrono::milliseconds timeout, bool single_estimates,
                              std::uint32_t shards) {
  if (estimates_reader_ == 0) single_estimates = false;
  const auto catalog =
      wait_for_catalog([](const nlohmann::json& c) { return c.at("revision") >= 1; }, timeout);
  if (!catalog.has_value()) throw std::runtime_error("augurd published no catalogue");
  auto matched = [&] {
    dds_publication_matched_status_t tracks{}, observations{};
    dds_subscription_matched_status_t estimates{};
    dds_get_publication_matched_status(tracks_writer_, &tracks);
    dds_get_publication_matched_status(observations_writer_, &observations);
    dds_get_subscription_matched_status(estimates_reader_, &estimates);
    return tracks.current_count > 0 && observations.current_count > 0 &&
           (estimates.current_count > 0 || !single_estimates);
  };
  if (!eventually(matched, timeout)) throw std::runtime_error("augurd's endpoints did not match");
  if (!control_->wait_for_daemon(timeout))
    throw std::runtime_error("augurd's control endpoints did not match");
  // Every instance's two track readers (the reliable one and the best-effort one, which a
  // reliable writer matches too) and, with shards, every instance's estimate writers (one per
  // worker, each one's stats says how many): a frame sent before an instance has matched would
  // lose its agents' tracks.
  std::int32_t track_readers = 0;
  std::int32_t estimate_writers = 0;
  for (const nlohmann::json& instance :
       shards > 1 ? shard_stats(shards, timeout) : std::vector<nlohmann::json>{stats(timeout)}) {
    const int workers = instance.value("workers", 1);
    track_readers += 2;
    estimate_writers += std::max(1, workers);
  }
  const auto all_matched = [&] {
    dds_publication_matched_status_t tracks{};
    dds_subscription_matched_status_t estimates{};
    dds_get_publication_matched_status(tracks_writer_, &tracks);
    dds_get_subscription_matched_status(estimates_reader_, &estimates);
    return static_cast<std::int32_t>(tracks.current_count) >= track_readers &&
           (shards <= 1 || !single_estimates ||
            static_cast<std::int32_t>(estimates.current_count) >= estimate_writers);
  };
  if (!eventually(all_matched, timeout))
    throw std::runtime_error("augurd's track readers did not all match");
}

std::vector<nlohmann::json> TestBus::shard_stats(std::uint32_t shards,
                                                 std::chrono::milliseconds timeout) {
  const dds::ShardReplies replies = control_->request_shards(dds::kStats, 0, timeout);
  if (replies.count != shards || !replies.complete()) {
    throw std::runtime_error("stats from " + std::to_string(replies.by_shard.size()) + " of " +
                             std::to_string(shards) + " shards (they said " +
                             std::to_string(replies.count) + ")");
  }
  std::vector<nlohmann::json> stats;
  for (const auto& [index, reply] : replies.by_shard)
    stats.push_back(nlohmann::json::parse(reply.payload_json));
  return stats;
}

void TestBus::publish_observation(std::uint64_t agent_id, const std::string& channel,
                                  std::uint32_t symbol, std::uint64_t sequence_number,
                                  double stamp_s) {
  dds::Observation observation{};
  observation.agent_id = agent_id;
  observation.encoder = const_cast<char*>(channel.c_str());
  observation.symbol = symbol;
  observation.sequence_number = sequence_number;
  observation.stamp.sec = static_cast<int32_t>(std::floor(stamp_s));
  observation.stamp.nanosec = static_cast<uint32_t>((stamp_s - std::floor(stamp_s)) * 1e9);
  dds::ObservationArray batch{};
  batch.header.stamp = observation.stamp;
  batch.header.frame_id = const_cast<char*>("test");
  batch.observations._buffer = &observation;
  batch.observations._length = 1;
  batch.observations._maximum = 1;
  dds::check_status(dds_write(observations_writer_, &batch), "dds_write(observations)");
}

bool TestBus::publish_observation_batch(const std::vector<std::uint64_t>& agents,
                                        const std::string& channel, std::uint32_t symbol,
                                        std::uint64_t sequence_number, double stamp_s) {
  std::vector<dds::Observation> observations(agents.size());
  dds::Time stamp{};
  stamp.sec = static_cast<int32_t>(std::floor(stamp_s));
  stamp.nanosec = static_cast<uint32_t>((stamp_s - std::floor(stamp_s)) * 1e9);
  for (std::size_t i = 0; i < agents.size(); ++i) {
    observations[i] = dds::Observation{};
    observations[i].agent_id = agents[i];
    observations[i].encoder = const_cast<char*>(channel.c_str());
    observations[i].symbol = symbol;
    observations[i].sequence_number = sequence_number;
    observations[i].stamp = stamp;
  }
  dds::ObservationArray batch{};
  batch.header.stamp = stamp;
  batch.header.frame_id = const_cast<char*>("test");
  batch.observations._buffer = observations.data();
  batch.observations._length = static_cast<uint32_t>(observations.size());
  batch.observations._maximum = batch.observations._length;
  const dds_return_t result = dds_write(observations_writer_, &batch);
  if (result == DDS_RETCODE_TIMEOUT) return false;
  dds::check_status(result, "dds_write(observations)");
  return true;
}

void TestBus::publish_tracks_raw(const std::vector<TrackState>& tracks, std::int32_t sec,
                                 std::uint32_t nanosec, const std::string& frame_id) {
  std::vector<dds::Track> wire(tracks.size());
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    wire[i] = dds::Track{};
    wire[i].agent_id = tracks[i].agent_id;
    wire[i].x = tracks[i].x;
    wire[i].y = tracks[i].y;
    wire[i].vx = tracks[i].vx;
    wire[i].vy = tracks[i].vy;
  }
  dds::TrackArray frame{};
  frame.header.stamp.sec = sec;
  frame.header.stamp.nanosec = nanosec;
  frame.header.frame_id = const_cast<char*>(frame_id.c_str());
  frame.tracks._buffer = wire.data();
  frame.tracks._length = static_cast<uint32_t>(wire.size());
  frame.tracks._maximum = frame.tracks._length;
  dds::check_status(dds_write(tracks_writer_, &frame), "dds_write(tracks)");
}

void TestBus::publish_tracks(const std::vector<TrackState>& tracks, double stamp_s) {
  // Rounded to whole nanoseconds first, so that 1000.9999999999 becomes 1001 s, not 1000 s.
  const long long nanoseconds = std::llround(stamp_s * 1e9);
  publish_tracks_raw(tracks, static_cast<std::int32_t>(nanoseconds / 1000000000),
                     static_cast<std::uint32_t>(nanoseconds % 1000000000));
}

std::vector<nlohmann::json> TestBus::take_estimates(std::size_t count,
                                                    std::chrono::milliseconds timeout) {
  if (estimates_reader_ == 0) throw std::logic_error("take_estimates on a bus that ignores them");
  std::vector<nlohmann::json> estimates;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (estimates.size() < count && std::chrono::steady_clock::now() < deadline) {
    void* samples[64] = {};
    dds_sample_info_t infos[64];
    const int taken = dds_take(estimates_reader_, samples, infos, 64, 64);
    for (int i = 0; i < taken; ++i) {
      if (infos[i].valid_data)
        estimates.push_back(dds::to_json(*static_cast<const dds::BehaviorEstimate*>(samples[i])));
    }
    if (taken > 0) dds_return_loan(estimates_reader_, samples, taken);
    if (taken <= 0) std::this_thread::sleep_for(2ms);
  }
  return estimates;
}

std::optional<nlohmann::json> TestBus::wait_for_catalog(
    const std::function<bool(const nlohmann::json&)>& accept, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    void* samples[8] = {};
    dds_sample_info_t infos[8];
    const int taken = dds_take(catalog_reader_, samples, infos, 8, 8);
    for (int i = 0; i < taken; ++i) {
      if (infos[i].valid_data)
        latest_catalog_ = dds::to_json(*static_cast<const dds::ModelCatalog*>(samples[i]));
    }
    if (taken > 0) dds_return_loan(catalog_reader_, samples, taken);
    if (latest_catalog_.has_value() && accept(*latest_catalog_)) return latest_catalog_;
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(10ms);
  }
}

dds::ControlResult TestBus::control(const std::string& command, std::uint64_t agent_id,
                                    std::chrono::milliseconds timeout) {
  const auto reply = control_->request(command, agent_id, timeout);
  if (!reply.has_value()) throw std::runtime_error("no reply to " + command);
  return *reply;
}

nlohmann::json TestBus::stats(std::chrono::milliseconds timeout) {
  return nlohmann::json::parse(control(dds::kStats, 0, timeout).payload_json);
}

SecurityProfile::SecurityProfile(const std::string& protection) {
  const CommandResult init =
      run_cli({"security", "init", dir_.file("dds"), "--protection", protection}, 60s);
  if (init.exit_code != 0) throw std::runtime_error("augur security init failed: " + init.err);
}

bool eventually(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(20ms);
  }
  return true;
}

NotifySocket::NotifySocket(const std::string& path) {
  fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof address.sun_path, "%s", path.c_str());
  bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address);
}

NotifySocket::~NotifySocket() {
  close(fd_);
}

std::string NotifySocket::receive_for(std::chrono::milliseconds duration,
                                      const std::string& needle) {
  std::string received;
  const auto deadline = std::chrono::steady_clock::now() + duration;
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd poll_fd{fd_, POLLIN, 0};
    if (poll(&poll_fd, 1, 20) > 0) {
      char buffer[4096];
      const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
      if (n > 0) received += std::string(buffer, static_cast<std::size_t>(n)) + "\n";
    }
    if (!needle.empty() && received.find(needle) != std::string::npos) break;
  }
  return received;
}

std::string NotifySocket::wait_for(const std::string& needle, std::chrono::milliseconds timeout) {
  if (received_.find(needle) == std::string::npos) received_ += receive_for(timeout, needle);
  return received_;
}

std::string NotifySocket::collect(std::chrono::milliseconds duration) {
  return receive_for(duration, "");
}

StatusFrames::StatusFrames(const dds::Participant& participant) {
  dds::Qos qos = dds::latest_state_qos();
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 64);  // every instance's, not the newest
  reader_ = dds::check(dds_create_reader(participant.handle(),
                                         participant.topic(&augur_msgs_msg_dds__DaemonStatus__desc,
                                                           dds::kStatusTopic),
                                         qos.get(), nullptr),
                       "dds_create_reader(status)");
}

StatusFrames::~StatusFrames() {
  dds_delete(reader_);
}

std::set<std::string> StatusFrames::take() {
  std::set<std::string> frames;
  void* samples[64] = {};
  dds_sample_info_t infos[64];
  const int taken = dds_take(reader_, samples, infos, 64, 64);
  for (int i = 0; i < taken; ++i) {
    const auto* status = static_cast<const dds::DaemonStatus*>(samples[i]);
    if (infos[i].valid_data && status->header.frame_id != nullptr)
      frames.insert(status->header.frame_id);
  }
  if (taken > 0) dds_return_loan(reader_, samples, taken);
  return frames;
}

bool StatusFrames::wait_for(const std::string& frame_id, std::chrono::milliseconds timeout) {
  return eventually([&] { return take().count(frame_id) > 0; }, timeout);
}

}  // namespace augur::test
