// online_commands.cpp: the DDS-side `augur` commands (placeholder until the daemon issue lands).
#include "commands.hpp"

namespace augur::cli {
void register_online_commands(CLI::App&) {}
}  // namespace augur::cli
