// main.cpp: augurd's command line: `augurd --models DIR --domain N [--config FILE]`, `--check`.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <iostream>
#include <optional>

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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "augurd: recognises and predicts agent behaviors with HMMs, over DDS.\n"
      "Loads behavior models (JSON or .so) from a directory and applies changes live.\n"
      "DDS stays on loopback unless --dds-config (or \"dds_config\") names another config.\n\n"
      "Examples:\n"
      "  augurd --models /var/lib/augur/models --domain 0\n"
      "  augurd --config /etc/augur/augurd.json --check"};
  std::string config_file;
  std::optional<std::string> models_dir, dds_config, log_level, recognition;
  std::string latency_trace;
  std::optional<std::uint32_t> domain, max_agents, spin_us;
  std::optional<int> workers;
  std::optional<double> idle_timeout;
  bool check = false;
  app.add_option("--config", config_file, "JSON config file (see packaging/augurd.json)")
      ->check(CLI::ExistingFile);
  app.add_option("--models", models_dir, "directory of behavior models (*.json, *.so)");
  app.add_option("--domain", domain, "DDS domain id (0..230)");
  app.add_option("--dds-config", dds_config,
                 "Cyclone DDS XML config file; default: built-in loopback-only config");
  app.add_option("--log-level", log_level, "debug, info, notice, warning or error");
  app.add_option("--workers", workers, "recognition threads (default 2; 0 scores on the DDS thread: lowest latency)");
  app.add_option("--max-agents", max_agents, "most agents tracked at once (default 10000)");
  app.add_option("--idle-timeout", idle_timeout, "seconds without input before an agent is dropped");
  app.add_option("--spin-us", spin_us,
                 "poll this many microseconds for more input before blocking (default 0; lower "
                 "latency, more CPU)");
  app.add_option("--latency-trace", latency_trace,
                 "benchmarking: write per-stage timestamps of each event to this CSV file at exit");
  app.add_option("--recognition", recognition,
                 "continuous (spot behaviors anywhere in the stream, the default) or episodes "
                 "(restart at a standstill; docs/recognition.md)");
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
    if (recognition) config.recognition.mode = *recognition;
    config.latency_trace = latency_trace;
    const std::string source = config_file.empty() ? "<command line>" : config_file;
    augur::server::validate(config, source);
    if (config.models_dir.empty()) {
      throw augur::Error("augur.server.105", source, "/models_dir",
                         "no models directory: pass --models DIR or set \"models_dir\"");
    }
    augur::server::set_log_level(augur::server::parse_log_level(config.log_level));
    if (check) return check_models(config);

    augur::server::block_service_signals();  // before DDS starts its threads
    augur::server::Daemon daemon(config);
    return daemon.run();
  } catch (const augur::Error& e) {
    augur::server::log_line(augur::server::LogLevel::error, std::string("augurd: ") + e.what());
    return 1;
  } catch (const std::exception& e) {
    augur::server::log_line(augur::server::LogLevel::error, std::string("augurd: ") + e.what());
    return 1;
  }
}
