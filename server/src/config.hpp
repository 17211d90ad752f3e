// config.hpp: augurd's configuration (JSON file plus command-line flags) and its validation.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "agent_hash.hpp"

namespace augur::server {

/// When an agent's recognisers restart (a new *episode*). See docs/operations.md, "Episodes".
struct EpisodePolicy {
  /// A track whose previous sample is older than this (sensor time) starts a new episode.
  double track_lost_timeout_s = 2.0;
  /// Below this speed (m/s) the agent counts as standing still.
  double standstill_speed = 0.05;
  /// Standing still this long (s, sensor time) ends the episode; the next event starts a new one.
  /// Only in the "episodes" recognition mode.
  /// Longer than the shipped encoders' stop_time (3 s), so their "stopped" symbol is scored first.
  double standstill_time_s = 4.0;
  /// When a symbol makes every model impossible (log P = -inf for all), the behavior that was
  /// being scored has ended: restart the episode and score the symbol as its first event.
  bool restart_when_no_model_fits = true;
  /// An episode longer than this many times the longest expected length T_i of its models
  /// restarts (past 2·T_i the normaliser table ends and L is only a bound). 0 disables.
  double max_length_factor = 2.0;
};

/// How an agent's stream is searched for behaviors (docs/recognition.md).
struct RecognitionPolicy {
  /// "continuous": behaviors are spotted anywhere in the stream, with a hypothesis opened at
  /// every turn, and published on rt/augur/detections (the default). "episodes": the
  /// recognisers restart at a standstill, and one episode is one behavior (the paper's setting;
  /// no detections).
  std::string mode = "continuous";
  /// Log-likelihood ratio (nats) over the filler model a hypothesis needs to be `started`.
  double start_llr = 2.0;
  /// Log-likelihood ratio (nats) over the filler model a complete instance needs to be
  /// `confirmed`, scored as if it stopped now (docs/recognition.md).
  double confirm_llr = 10.0;
  /// The same for density models (feature vectors). Their encoder has no "stopped" event, so a
  /// complete instance is scored as it stands, without the evidence a stop adds; 7 was chosen on
  /// the tuning seeds (docs/recognition.md).
  double density_confirm_llr = 7.0;
  /// An instance is complete once t / T_i (the paper's fraction) has reached this.
  double min_fraction = 0.5;
  /// A confirmed instance ends once its LLR has fallen this far (nats) below the best point to
  /// end it at; it ends at that point.
  double end_llr_drop = 3.0;
  /// Live hypotheses per agent and encoder at most (the oldest unused one goes first).
  std::uint32_t max_hypotheses = 32;
  /// At most one confirmed instance per agent and encoder at a time (an agent does one thing
  /// at a time); false lets overlapping instances of different behaviors be confirmed.
  bool exclusive = true;

  bool continuous() const { return mode == "continuous"; }
};

/// Everything augurd is configured with. Defaults are safe: loopback-only DDS.
struct DaemonConfig {
  std::string models_dir;          ///< required
  std::uint32_t domain = 0;        ///< DDS domain id
  std::string dds_config;          ///< Cyclone XML file; "" = the built-in loopback-only config
  std::string log_level = "info";  ///< debug, info, notice, warning, error
  /// Recognition threads; agents are sharded by id over them. 0 scores on the DDS ingest
  /// thread itself (one thread hop less: lowest latency, one core's throughput).
  int workers = 2;
  std::uint32_t max_agents = 10000;  ///< beyond it the least recently seen agent is evicted
  double idle_timeout_s = 60.0;      ///< an agent without input this long (wall clock) is dropped
  double status_period_s = 1.0;      ///< how often rt/augur/status is published
  /// After handling input, the ingest thread polls this many microseconds for more before it
  /// blocks (no wake-up when the next sample comes that soon; costs that much CPU per input).
  /// 0 = block at once. At most 10000.
  std::uint32_t spin_us = 0;
  /// Cyclone DDS write batching (Internal/WriteBatch) for augurd's writers: estimates and
  /// detections are packed into as few datagrams as fit and sent when their worker has handled
  /// an input message, instead of one datagram per sample (less CPU per estimate in augurd and
  /// in every reader; bench/server/README.md). augurd flushes every writer of its own, so
  /// nothing waits longer than the input message that caused it. false: one send per write.
  bool write_batch = true;
  /// A small input sample (at most kListenerIntakeBytes serialized) that arrives while augurd
  /// is idle is taken on Cyclone DDS's receive thread, in the input readers' data-available
  /// listener, instead of waking the ingest thread: one thread wake-up fewer between a sample
  /// and its estimate. Inline (workers 0) it is scored there; with workers it is handed to its
  /// worker there. Busy, or for larger samples, the ingest thread takes them as before.
  /// false: the ingest thread takes everything.
  bool listener_intake = true;
  /// Where estimates are published (docs/protocol.md): "single" (the default), one
  /// BehaviorEstimate_ per estimate on rt/augur/likelihoods, as ROS 2 subscribers expect;
  /// "array", one BehaviorEstimateArray_ per worker per input message on
  /// rt/augur/likelihood_arrays, holding every estimate the worker produced for that message
  /// (one write instead of one per estimate); "both", each estimate on both topics.
  std::string estimate_topics = "single";
  /// Command line only (--latency-trace FILE): stage timestamps of every input sample that
  /// gave an estimate, written as CSV at exit (bench/server reads them). "" = off.
  std::string latency_trace;
  /// Which agents this instance handles when several augurd instances share them
  /// (docs/operations.md, "Sharding"): "shard": {"index": K, "count": N}, --shard K/N. Every
  /// instance reads every input; it scores, lists and answers for its own agents only.
  InstanceShard shard;
  /// Hot standby (docs/operations.md, "Hot standby"): this instance runs the same shard as a
  /// primary and scores everything, but writes estimates and detections only while no primary
  /// of its shard is alive. Config "standby", --standby.
  bool standby = false;
  /// The lease of the shard heartbeat (s): a primary writes one every lease / 4; its standby
  /// takes over once no live primary has been seen for this long. In 0.05..60.
  double standby_lease_s = 0.5;
  EpisodePolicy episode;
  RecognitionPolicy recognition;

  bool publishes_single_estimates() const { return estimate_topics != "array"; }
  bool publishes_estimate_arrays() const { return estimate_topics != "single"; }
};

/// Reads a config file. Keys starting with "_" (e.g. "_comment") are ignored, so files can
/// carry their own documentation; any other unknown key is an error.
/// @throws augur::Error [augur.server.101] unreadable, [augur.server.102] not JSON,
///         [augur.server.103] unknown key, [augur.server.104] bad value.
DaemonConfig load_config_file(const std::string& path);
/// The same from already parsed JSON (`source` names it in errors).
DaemonConfig config_from_json(const nlohmann::json& json, const std::string& source,
                              DaemonConfig defaults = {});
/// Checks the values that flags may also have set.
/// @throws augur::Error [augur.server.104] naming the setting.
void validate(const DaemonConfig& config, const std::string& source);
/// Parses --shard's value "K/N" (0 <= K < N; e.g. "1/3").
/// @throws augur::Error [augur.server.104] naming `source` and /shard.
InstanceShard parse_shard(const std::string& text, const std::string& source);
/// The effective configuration, as JSON (for --check and the log).
nlohmann::json to_json(const DaemonConfig& config);

}  // namespace augur::server
