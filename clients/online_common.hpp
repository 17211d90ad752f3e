// online_common.hpp: what every online `augur` command shares: DDS options, readers, output.
#pragma once

#include <CLI/CLI.hpp>
#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <string>

#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"

namespace augur::cli {

/// --domain, --dds-config, --json and --timeout, as every online command takes them.
struct OnlineOptions {
  std::uint32_t domain = 0;
  std::string dds_config;
  bool json = false;
  double timeout_s = 5.0;

  std::chrono::milliseconds timeout() const {
    return std::chrono::milliseconds(static_cast<long long>(timeout_s * 1000));
  }
};

/// Adds the shared options to `command`.
void add_online_options(CLI::App& command, OnlineOptions& options);

/// A reader on `topic_name` of `descriptor` with `qos`, on `participant`.
dds_entity_t make_reader(const dds::Participant& participant, const dds_topic_descriptor_t* descriptor,
                         const char* topic_name, const dds::Qos& qos);
dds_entity_t make_writer(const dds::Participant& participant, const dds_topic_descriptor_t* descriptor,
                         const char* topic_name, const dds::Qos& qos);

/// Exit codes of the online commands (documented in each --help).
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,     ///< timeout, no daemon, bad arguments
  kExitNotFound = 2,    ///< the daemon does not know that agent
  kExitNoEstimate = 3,  ///< the agent has no estimate in its current episode yet
};

/// Ends the command with `code`: CLI11's exit path, which main() turns into the exit status.
[[noreturn]] void exit_with(int code);

/// Makes SIGINT and SIGTERM set the flag that stop_requested() reads, so that a command's loop
/// ends cleanly (and watch restores the terminal).
void install_stop_handlers();
bool stop_requested();

}  // namespace augur::cli

namespace augur::cli {
/// `augur watch` (online_watch.cpp).
void register_watch_command(CLI::App& app);
/// `augur detections` (online_detections.cpp).
void register_detections_command(CLI::App& app);
/// `augur record`, `augur replay` and `augur publish-tracks` (online_recording.cpp).
void register_recording_commands(CLI::App& app);
}  // namespace augur::cli
