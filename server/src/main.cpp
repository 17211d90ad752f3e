// main.cpp: augurd's command line: `augurd --models DIR --domain N [--config FILE]`, `--check`.
#include <malloc.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <new>
#include <optional>
#include <string>
#include <system_error>

#include "augur/core/error.hpp"
#include "augur/registry/registry.hpp"
#include "config.hpp"
#include "daemon.hpp"
#include "log.hpp"

namespace {

/// `augurd --check`: validates the config and loads every model once, printing the catalogue.
int check_models(const augur::server::DaemonConfig& config) {
  augur::registry::RegistryOptions options;
  options.watch = false;
  augur::registry::ModelRegistry registry(config.models_dir, options);
  const auto catalog = registry.rescan();
  std::cout << "config ok: " << augur::server::to_json(config).dump() << "\n";
  for (const auto& entry : catalog->entries) {
    std::cout << augur::registry::to_string(entry.status) << "  " << entry.name << " "
              << entry.version << " (" << augur::registry::to_string(entry.kind) << ", "
              << entry.source_file << ")";
    if (!entry.last_error.empty()) std::cout << "\n    " << entry.last_error;
    std::cout << "\n";
  }
  std::cout << catalog->models.size() << " models loaded, " << catalog->num_errors() << " errors\n";
  return catalog->num_errors() == 0 ? 0 : 1;
}

/// The fewest open files augurd runs with: DDS sockets and waitsets, the models directory's
/// inotify watch, plugin copies while they load, and room for what each of those opens.
constexpr rlim_t kMinOpenFiles = 64;
/// What augurd raises a lower soft limit on open files to, within the hard limit.
constexpr rlim_t kWantedOpenFiles = 1024;
/// The least address space (virtual memory) augurd starts with: thread stacks and malloc
/// arenas reserve far more than they use, and Cyclone DDS maps its buffers at start.
constexpr rlim_t kMinAddressSpace = rlim_t{512} * 1024 * 1024;

std::string limit_text(rlim_t value, rlim_t unit, const char* unit_name) {
  if (value == RLIM_INFINITY) return "unlimited";
  return std::to_string(value / unit) + unit_name;
}

/// Raises the soft open-file limit towards kWantedOpenFiles and refuses to start, naming the
/// limit, when the open files or the address space are too few to run at all.
/// @throws augur::Error [augur.server.106] (open files) or [augur.server.107] (address space).
void check_resource_limits() {
  rlimit files{};
  if (getrlimit(RLIMIT_NOFILE, &files) == 0 && files.rlim_cur != RLIM_INFINITY &&
      files.rlim_cur < kWantedOpenFiles) {
    rlimit raised = files;
    raised.rlim_cur = files.rlim_max == RLIM_INFINITY ? kWantedOpenFiles
                                                      : std::min(kWantedOpenFiles, files.rlim_max);
    if (raised.rlim_cur > files.rlim_cur && setrlimit(RLIMIT_NOFILE, &raised) == 0) files = raised;
    if (files.rlim_cur < kMinOpenFiles) {
      throw augur::Error(
          "augur.server.106", "RLIMIT_NOFILE", "open files",
          "the open-file limit (RLIMIT_NOFILE, `ulimit -n`) is " + std::to_string(files.rlim_cur) +
              " (hard limit " + limit_text(files.rlim_max, 1, "") + "); augurd needs at least " +
              std::to_string(kMinOpenFiles) +
              " for its DDS sockets, the models directory watch and plugin copies: raise it "
              "(LimitNOFILE= in the systemd unit, or ulimit -n)");
    }
  }
  rlimit memory{};
  if (getrlimit(RLIMIT_AS, &memory) == 0 && memory.rlim_cur != RLIM_INFINITY &&
      memory.rlim_cur < kMinAddressSpace) {
    throw augur::Error(
        "augur.server.107", "RLIMIT_AS", "address space",
        "the address-space limit (RLIMIT_AS, `ulimit -v`) is " +
            limit_text(memory.rlim_cur, 1024 * 1024, " MiB") + "; augurd needs at least " +
            limit_text(kMinAddressSpace, 1024 * 1024, " MiB") +
            " of address space to start (thread stacks, malloc arenas, DDS buffers): raise it, "
            "or bound augurd's memory with MemoryMax= in the systemd unit instead, which counts "
            "only memory in use");
  }
}

/// What to add to an out-of-memory or out-of-resources message: the limits in force.
std::string limits_in_force() {
  rlimit files{};
  rlimit memory{};
  getrlimit(RLIMIT_NOFILE, &files);
  getrlimit(RLIMIT_AS, &memory);
  return " (open-file limit RLIMIT_NOFILE " + limit_text(files.rlim_cur, 1, "") +
         ", address-space limit RLIMIT_AS " + limit_text(memory.rlim_cur, 1024 * 1024, " MiB") +
         ") [augur.server.108]";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "augurd: recognises and predicts agent behaviors with HMMs, over DDS.\n"
      "Loads behavior models (JSON or .so) from a directory and applies changes live.\n"
      "DDS stays on loopback unless --dds-config (or \"dds_config\") names another config.\n\n"
      "Examples:\n"
      "  augurd --models /var/lib/augur/models --domain 0\n"
      "  augurd --models /var/lib/augur/models --shard 1/3   # the second of three instances\n"
      "  augurd --models /var/lib/augur/models --shard 1/3 --standby   # its hot standby\n"
      "  augurd --config /etc/augur/augurd.json --check"};
  std::string config_file;
  std::optional<std::string> models_dir, dds_config, log_level, recognition, estimate_topics, shard;
  std::string latency_trace;
  std::optional<std::uint32_t> domain, max_agents, spin_us;
  std::optional<int> workers;
  std::optional<bool> write_batch, listener_intake;
  std::optional<double> idle_timeout;
  bool check = false;
  bool standby = false;
  app.add_option("--config", config_file, "JSON config file (see packaging/augurd.json)")
      ->check(CLI::ExistingFile);
  app.add_option("--models", models_dir, "directory of behavior models (*.json, *.so)");
  app.add_option("--domain", domain, "DDS domain id (0..230)");
  app.add_option("--dds-config", dds_config,
                 "Cyclone DDS XML config file; default: built-in loopback-only config");
  app.add_option("--log-level", log_level, "debug, info, notice, warning or error");
  app.add_option("--workers", workers,
                 "recognition threads (default 2; 0 scores on the DDS thread: lowest latency)");
  app.add_option("--max-agents", max_agents, "most agents tracked at once (default 10000)");
  app.add_option("--idle-timeout", idle_timeout,
                 "seconds without input before an agent is dropped");
  app.add_option("--spin-us", spin_us,
                 "poll this many microseconds for more input before blocking (default 0; lower "
                 "latency, more CPU)");
  app.add_option("--write-batch", write_batch,
                 "true (default): pack estimates into few datagrams per input message; false: "
                 "one datagram per estimate");
  app.add_option("--listener-intake", listener_intake,
                 "true (default): take a small sample that finds augurd idle on DDS's receive "
                 "thread (one wake-up fewer); false: the ingest thread takes every sample");
  app.add_option("--estimate-topics", estimate_topics,
                 "single (default: one BehaviorEstimate per estimate on rt/augur/likelihoods), "
                 "array (one BehaviorEstimateArray per worker per input message on "
                 "rt/augur/likelihood_arrays) or both");
  app.add_option("--latency-trace", latency_trace,
                 "benchmarking: write per-stage timestamps of each event to this CSV file at exit");
  app.add_option("--recognition", recognition,
                 "continuous (spot behaviors anywhere in the stream, the default) or episodes "
                 "(restart at a standstill; docs/recognition.md)");
  app.add_option("--shard", shard,
                 "K/N: this instance is shard K of N augurd instances sharing the agents (e.g. "
                 "1/3; default 0/1, no sharding; docs/operations.md, \"Sharding\")");
  app.add_flag("--standby", standby,
               "hot standby of the shard: score everything, write estimates only while no "
               "primary of the shard is alive (docs/operations.md, \"Hot standby\")");
  app.add_flag("--check", check, "validate the config and the models, print them, and exit");
  CLI11_PARSE(app, argc, argv);

  try {
    augur::server::DaemonConfig config;
    if (!config_file.empty()) config = augur::server::load_config_file(config_file);
    if (models_dir) config.models_dir = *models_dir;
    if (domain) config.domain = *domain;
    if (dds_config) config.dds_config = *dds_config;
    if (log_level) config.log_level = *log_level;
    if (workers) config.workers = *workers;
    if (max_agents) config.max_agents = *max_agents;
    if (idle_timeout) config.idle_timeout_s = *idle_timeout;
    if (spin_us) config.spin_us = *spin_us;
    if (write_batch) config.write_batch = *write_batch;
    if (listener_intake) config.listener_intake = *listener_intake;
    if (estimate_topics) config.estimate_topics = *estimate_topics;
    if (recognition) config.recognition.mode = *recognition;
    if (shard) config.shard = augur::server::parse_shard(*shard, "<command line>");
    if (standby) config.standby = true;
    config.latency_trace = latency_trace;
    const std::string source = config_file.empty() ? "<command line>" : config_file;
    augur::server::validate(config, source);
    if (config.models_dir.empty()) {
      throw augur::Error("augur.server.105", source, "/models_dir",
                         "no models directory: pass --models DIR or set \"models_dir\"");
    }
    augur::server::set_log_level(augur::server::parse_log_level(config.log_level));
    if (check) return check_models(config);

    check_resource_limits();
    // A fixed threshold (glibc otherwise raises it to 32 MiB after the first large free): every
    // block of 256 KiB or more is its own mapping, returned to the system when freed, so a huge
    // sample's memory does not stay with augurd after it is dropped.
    mallopt(M_MMAP_THRESHOLD, 256 * 1024);
    augur::server::block_service_signals();  // before DDS starts its threads
    augur::server::Daemon daemon(config);
    return daemon.run();
  } catch (const augur::Error& e) {
    augur::server::log_line(augur::server::LogLevel::error, std::string("augurd: ") + e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    augur::server::log_line(augur::server::LogLevel::error,
                            "augurd: out of memory" + limits_in_force());
    return 1;
  } catch (const std::system_error& e) {
    // e.g. a thread that cannot be started (EAGAIN): a resource limit, most likely.
    augur::server::log_line(augur::server::LogLevel::error,
                            std::string("augurd: ") + e.what() + limits_in_force());
    return 1;
    augur::server::log_line(augur::server::LogLevel::error, std::string("augurd: ") + e.what());
    return 1;
  } catch (const std::exception& e) {
    augur::server::log_line(augur::server::LogLevel::error, std::string("augurd: ") + e.what());
    return 1;
  }
}
