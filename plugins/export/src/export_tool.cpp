// export_tool.cpp: build-time twin of `augur export-plugin` (the in-tree examples are generated
// with it).
#include <exception>
#include <iostream>

#include "augur/core/model.hpp"
#include "augur/plugin_export/export.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: augur-export-plugin-tool MODEL.json OUTPUT_DIR\n";
    return 2;
  }
  try {
    // Discrete and density models alike, as `augur export-plugin` does.
    augur::plugin_export::write_plugin_project(
        augur::plugin_export::export_model_file(argv[1]).project, argv[2]);
  } catch (const std::exception& e) {
    std::cerr << "augur-export-plugin-tool: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
