// data_files.hpp: finds the simulator's data (behaviors.json, worlds/) in the source tree or an install.
#pragma once

#include <string>

namespace augur::sim {

/// The directory holding data/behaviors.json and worlds/: $AUGUR_SIM_DATA_DIR when set, else
/// <exe>/../share/augur/simulator when it exists (an installed augur-sim), else the source
/// tree's simulator/ directory (a build tree).
std::string data_dir();
/// `name_or_path` as given when it names an existing file, else data_dir()/worlds/<name>.json.
std::string resolve_world(const std::string& name_or_path);
/// data_dir()/data/behaviors.json.
std::string default_behaviors_file();

}  // namespace augur::sim
