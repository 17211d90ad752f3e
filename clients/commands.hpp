// commands.hpp: the `augur` CLI's command groups; each group registers its subcommands.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <utility>

namespace augur::cli {

/// validate, score, posterior, predict, decode, train, normalize, sample (offline_commands.cpp),
/// for discrete and density models.
void register_offline_commands(CLI::App& app);
/// train: Baum-Welch from a model or from scratch (train_command.cpp); registered by
/// register_offline_commands().
void register_train_command(CLI::App& app);
/// encode: recorded tracks to symbol sequences (encode_command.cpp).
void register_encode_command(CLI::App& app);
/// train-set: a behavior set to a directory of trained models (train_set_command.cpp).
void register_train_set_command(CLI::App& app);
/// export-plugin (plugin_commands.cpp).
void register_plugin_commands(CLI::App& app);
/// security init: a DDS Security profile with roles (security_command.cpp).
void register_security_commands(CLI::App& app);
/// models, watch, detections, query, agents, reset, stats, record, replay, publish-tracks
/// (online_commands.cpp).
void register_online_commands(CLI::App& app);

/// "N" or "MIN:MAX" (sizes >= 1, MIN <= MAX) for --states and --components, as {MIN, MAX}.
/// @throws CLI::ValidationError naming `option`.
std::pair<int, int> parse_range(const std::string& text, const std::string& option);

}  // namespace augur::cli
