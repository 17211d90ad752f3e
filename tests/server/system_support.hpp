// system_support.hpp: helpers for augurd system tests: processes, model files, a DDS test bus.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "augur/core/hmm.hpp"
#include "augur/dds/control_client.hpp"
#include "augur/dds/participant.hpp"

namespace augur::test {

using namespace std::chrono_literals;

/// A fresh directory under $TMPDIR, removed with its contents at destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/// A child process (stdout and stderr to a log file), killed at destruction if still running.
class Process {
 public:
  Process(const std::vector<std::string>& argv, const std::string& log_path);
  ~Process();
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  bool running();
  void send(int signal) const;
  /// Waits for exit; returns the exit code (128 + signal when killed), nothing on timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  std::string log() const;
  /// Resident set size in KiB, from /proc (VmRSS).
  long rss_kib() const;
  /// The largest resident set size the process has had so far, in KiB (VmHWM).
  long peak_rss_kib() const;

 private:
  pid_t pid_ = -1;
  std::string log_path_;
  std::optional<int> exit_code_;
};

struct CommandResult {
  int exit_code = -1;
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};
/// Runs `program ARGS...` to completion (killed after `timeout`).
CommandResult run_program(const std::string& program, const std::vector<std::string>& args,
                          std::chrono::milliseconds timeout = 20s);
/// Runs `augur ARGS...` to completion (killed after `timeout`).
CommandResult run_cli(const std::vector<std::string>& args,
                      std::chrono::milliseconds timeout = 20s);
/// The augurd the tests start: this build's, or the one AUGUR_TEST_AUGURD names (to run a test
/// against another build, e.g. to show that it fails without a fix).
std::string augurd_path();
/// Runs `augurd ARGS...` to completion.
CommandResult run_daemon_to_exit(const std::vector<std::string>& args,
                                 std::chrono::milliseconds timeout = 20s);

/// A random HMM with N states and M symbols (fixed seed) and its model file.
struct ModelSpec {
  std::string name;
  nlohmann::json encoder;
  int states = 2;
  int symbols = 3;
  std::uint64_t seed = 1;
  double expected_length = 4.0;
  double threshold = 0.5;
  std::string version = "1.0";
};
/// The model JSON ("augur.behavior/1").
nlohmann::json model_json(const ModelSpec& spec);
/// The same parameters as an augur::Hmm, for independent checks with augur::log_likelihood.
Hmm model_hmm(const ModelSpec& spec);
/// Writes the model to `path` atomically (temporary file, then rename).
void write_model(const std::string& path, const ModelSpec& spec);
/// Writes raw bytes to `path` atomically.
void write_file(const std::string& path, const std::string& contents);

/// The external-encoder spec used by most tests: channel "test", M symbols.
nlohmann::json external_encoder(int symbols, const std::string& channel = "test");

/// augurd's arguments for the "episodes" recognition mode (recognisers restart at a standstill,
/// no spotting): what the tests of episode rules and of whole-sequence scoring run under.
inline const std::vector<std::string> kEpisodeMode = {"--recognition", "episodes"};

/// Claims DDS domain `domain` for this test process among every process on the machine that
/// runs Augur's system tests (an exclusive flock on /tmp/augur-test-dds-domain-N.lock, held until
/// the process exits, kill -9 included). A second test run on the machine at the same time (a
/// second worktree, or the release and asan suites side by side) uses the same domain ids: its
/// augurd would answer this test's requests and score its agents. The second claimant waits
/// for the first to finish instead (up to 10 minutes, then throws). Daemon and TestBus claim
/// their domain; claiming again in the same process is free.
void claim_domain(std::uint32_t domain);

/// A running augurd on `domain`, with its own log file. At destruction it is stopped with
/// SIGTERM (then SIGKILL after 10 s), so that its DDS participant leaves cleanly and no stale
/// endpoint of it is left for the next test on the domain to match.
class Daemon {
 public:
  Daemon(std::uint32_t domain, const std::string& models_dir,
         const std::vector<std::string>& extra_args = {});
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;
  Process& process() { return *process_; }
  std::string log() const { return process_->log(); }

 private:
  TempDir log_dir_;
  std::unique_ptr<Process> process_;
};

/// The test's own DDS participant: publishes tracks and observations, reads estimates and the
/// catalogue, and sends control requests.
class TestBus {
 public:
  /// Whether the bus subscribes to rt/augur/likelihoods. A bus that never takes them should not:
  /// its reader keeps every estimate (lossless_reader_qos) and receiving them costs CPU.
  enum class Estimates { read, ignore };
  /// `dds_config`: a Cyclone DDS config file for the bus's participant ("" = Augur's loopback
  /// config); every participant of this process on `domain` must then use the same one.
  explicit TestBus(std::uint32_t domain, const std::string& dds_config = "",
                   Estimates estimates = Estimates::read);
  ~TestBus();

  /// Waits until augurd's catalogue (revision >= 1) has arrived and its readers match ours (and
  /// its rt/augur/likelihoods writers our estimate reader, unless `single_estimates` is false: an
  /// augurd with "estimate_topics": "array" has none; nor does a bus with Estimates::ignore). With
  /// `shards` > 1, for that many augurd instances started with --shard K/shards: every one's stats,
  /// track readers and estimate writers.
  void wait_for_daemon(std::chrono::milliseconds timeout = 15s, bool single_estimates = true,
                       std::uint32_t shards = 1);

  void publish_observation(std::uint64_t agent_id, const std::string& channel, std::uint32_t symbol,
                           std::uint64_t sequence_number, double stamp_s);
  /// One ObservationArray_ holding the same observation (channel, symbol, sequence number,
  /// stamp) for each of `agents`. Returns false when the write timed out (a reliable reader
  /// that does not acknowledge, e.g. of an instance killed a moment ago, held it up for the
  /// input QoS's 1 s): that sample reached no one. Throws on any other failure.
  bool publish_observation_batch(const std::vector<std::uint64_t>& agents,
                                 const std::string& channel, std::uint32_t symbol,
                                 std::uint64_t sequence_number, double stamp_s);
  struct TrackState {
    std::uint64_t agent_id;
    double x, y, vx, vy;
  };
  void publish_tracks(const std::vector<TrackState>& tracks, double stamp_s);
  /// A frame with raw stamp fields (for bad-stamp tests) and any frame id (oversized ones too).
  void publish_tracks_raw(const std::vector<TrackState>& tracks, std::int32_t sec,
                          std::uint32_t nanosec, const std::string& frame_id = "map");

  /// Collects estimates (JSON, as augur query prints) until `count` arrived or `timeout`; throws
  /// on a bus made with Estimates::ignore.
  std::vector<nlohmann::json> take_estimates(std::size_t count,
                                             std::chrono::milliseconds timeout = 10s);
  /// The newest catalogue that satisfies `accept`, waiting up to `timeout`.
  std::optional<nlohmann::json> wait_for_catalog(
      const std::function<bool(const nlohmann::json&)>& accept,
      std::chrono::milliseconds timeout = 10s);
  /// One control request; throws when no reply comes within `timeout`.
  dds::ControlResult control(const std::string& command, std::uint64_t agent_id = 0,
                             std::chrono::milliseconds timeout = 10s);
  /// The daemon's stats (control "stats").
  /// The daemon's stats reply; throws when none comes within `timeout`.
  nlohmann::json stats(std::chrono::milliseconds timeout = 10s);
  /// Every shard's stats reply, in shard order (dds::ControlClient::request_shards); throws
  /// unless all `shards` answered within `timeout`.
  std::vector<nlohmann::json> shard_stats(std::uint32_t shards,
                                          std::chrono::milliseconds timeout = 10s);

  const dds::Participant& participant() const { return *participant_; }

 private:
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::ControlClient> control_;
  int tracks_writer_ = 0;
  int observations_writer_ = 0;
  int estimates_reader_ = 0;
  int catalog_reader_ = 0;
  std::optional<nlohmann::json> latest_catalog_;
};

/// A DDS Security profile made by the real `augur security init --protection PROTECTION`, in its
/// own temporary directory (roles augurd, tracker, viewer, admin; docs/security.md).
class SecurityProfile {
 public:
  explicit SecurityProfile(const std::string& protection = "layered");
  /// The --dds-config of `role`.
  std::string config(const std::string& role) const {
    return dir_.file("dds/" + role + "/cyclonedds.xml");
  }

 private:
  TempDir dir_;
};

/// Polls `condition` every 20 ms until it holds or `timeout` passes.
bool eventually(const std::function<bool()>& condition, std::chrono::milliseconds timeout = 10s);

/// The frame ids of the rt/augur/status samples that arrived since the last look (a reader
/// with a deep history: the topic is keyless, and every instance's samples count).
class StatusFrames {
 public:
  explicit StatusFrames(const dds::Participant& participant);
  ~StatusFrames();
  StatusFrames(const StatusFrames&) = delete;
  StatusFrames& operator=(const StatusFrames&) = delete;
  std::set<std::string> take();
  /// Waits until a status with `frame_id` arrives.
  bool wait_for(const std::string& frame_id, std::chrono::milliseconds timeout);

 private:
  int reader_ = 0;
};

/// A bound AF_UNIX datagram socket standing in for systemd's NOTIFY_SOCKET.
class NotifySocket {
 public:
  explicit NotifySocket(const std::string& path);
  ~NotifySocket();
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;
  /// Collects messages until one contains `needle` or `timeout` passes; returns every message
  /// received so far, one per line.
  std::string wait_for(const std::string& needle, std::chrono::milliseconds timeout);
  /// Every message received during `duration` only, one per line.
  std::string collect(std::chrono::milliseconds duration);

 private:
  std::string receive_for(std::chrono::milliseconds duration, const std::string& needle);
  int fd_ = -1;
  std::string received_;
};

}  // namespace augur::test
