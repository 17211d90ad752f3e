// plugin_commands.cpp: `augur export-plugin` (placeholder until the plugin issue lands).
#include "commands.hpp"

namespace augur::cli {
void register_plugin_commands(CLI::App&) {}
}  // namespace augur::cli
