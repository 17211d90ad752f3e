// plugin_commands.cpp: `augur export-plugin MODEL.json -o DIR`: a trained JSON model as a
// compilable .so plugin.
#include <iostream>
#include <memory>
#include <string>

#include "augur/core/model.hpp"
#include "commands.hpp"

#include "augur/plugin_export/export.hpp"

namespace augur::cli {
namespace {

struct ExportArgs {
  std::string model;
  std::string output;
};

void run_export(const ExportArgs& args) {
  // Discrete or density model, told apart by the file's content; the normaliser is computed once
  // here (unless the file carries one) and embedded in the source.
  const auto exported = plugin_export::export_model_file(args.model);
  for (const auto& path : plugin_export::write_plugin_project(exported.project, args.output))
    std::cout << path << "\n";
  std::cerr << "augur: exported " << exported.summary << "; build it with:\n  cmake -S "
            << args.output << " -B " << args.output
            << "/build -DCMAKE_PREFIX_PATH=<augur prefix> && cmake --build " << args.output
            << "/build\n";
}

}  // namespace

void register_plugin_commands(CLI::App& app) {
  auto* command = app.add_subcommand(
      "export-plugin",
      "Write a behavior model as a self-contained C plugin source and its CMake project.");
  auto args = std::make_shared<ExportArgs>();
  command
      ->add_option("MODEL", args->model,
                   "behavior model file (augur.behavior/1 JSON, discrete or density)")
      ->required()
      ->check(CLI::ExistingFile);
  command
      ->add_option("-o,--output", args->output,
                   "output directory (created when missing; files overwritten)")
      ->required();
  command->footer(
      "The .so scores exactly like the JSON model (bit-identical log P and L) and exports its "
      "HMM.\nA density model (feature vectors) becomes a plugin of plugin ABI 1.1.\n"
      "Example:\n"
      "  augur export-plugin plugins/models/turn_leg_ratio/triangle.json -o /tmp/triangle-plugin\n"
      "  cmake -S /tmp/triangle-plugin -B /tmp/triangle-plugin/build "
      "-DCMAKE_PREFIX_PATH=/usr/local\n"
      "  cmake --build /tmp/triangle-plugin/build && cp /tmp/triangle-plugin/build/triangle.so "
      "/var/lib/augur/models/\n"
      "Prints the paths written, one per line.");
  command->callback([args] { run_export(*args); });
}

}  // namespace augur::cli
