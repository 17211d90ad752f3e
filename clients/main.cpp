// main.cpp: entry point of the `augur` command-line client.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "augur/core/error.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"augur: train, inspect and query behavior models (HMMs).\n"
               "Offline commands work on files; online commands talk to augurd over DDS."};
  app.require_subcommand(1);
  augur::cli::register_offline_commands(app);
  augur::cli::register_encode_command(app);
  augur::cli::register_train_set_command(app);
  augur::cli::register_plugin_commands(app);
  augur::cli::register_online_commands(app);
  augur::cli::register_security_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const augur::Error& e) {
    std::cerr << "augur: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "augur: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
