// export.hpp: turns a behavior model into a self-contained C plugin source and its CMake project.
#pragma once

#include <string>
#include <vector>

#include "augur/core/model.hpp"

namespace augur::plugin_export {

/// The files of an exported plugin project.
struct PluginProject {
  std::string target;       ///< CMake target and .so name: the model name ("square" -> square.so)
  std::string source_name;  ///< e.g. "square_plugin.c"
  std::string source;       ///< the C99 source (includes only augur/plugin.h, <math.h>, <stdlib.h>)
  std::string
      cmake_lists;  ///< CMakeLists.txt using find_package(Augur) + augur_add_behavior_plugin
};

/// Generates the plugin for `model`. The model must carry its normaliser (augur::with_normalizer):
/// it is embedded, so the plugin needs no search at load time.
///
/// The generated observe_symbol() runs exactly the arithmetic of augur::ForwardFilter (same
/// operations in the same order, the same batched logarithm of the scale factors) and of
/// augur::nonexclusive_likelihood, and every table is printed with 17 significant digits, so
/// the .so gives bit-identical log P and L to the JSON model when compiled without FP
/// contraction (augur_add_behavior_plugin passes -ffp-contract=off). The plugin also exports
/// its HMM parameters and normaliser through the descriptor's optional `hmm`.
/// @pre !model.normalizer.empty()
/// @throws augur::Error [augur.plugin.401] when the model has no normaliser.
PluginProject generate_plugin_project(const BehaviorModel& model);

/// The same for a density model over feature vectors (ABI 1.1: feature_dimension,
/// observe_features, density_hmm). The generated observe_features() runs exactly the arithmetic
/// of augur::DensityForwardFilter: the same log-densities and log-sum-exp, the same exponential
/// (core/src/vector_exp.hpp, in portable C), the same switch between linear and log-space steps
/// and the same accumulation of log p; its derived tables (log π, log A, the Gaussians'
/// normalising constants, the normaliser's growth bound) are computed by the entry point with
/// the process's libm, as core computes them when it loads the JSON model. So log P, L and the
/// state distribution are bit-identical to the JSON model's in the same process when compiled
/// without FP contraction (docs/plugin-abi.md, "What bit-identity holds").
/// @throws augur::Error [augur.plugin.401] when the model has no normaliser.
PluginProject generate_plugin_project(const DensityBehaviorModel& model);

/// What export_model_file() made: the project and a line for people ("N = 6, M = 74, ...").
struct ExportedFile {
  PluginProject project;
  std::string summary;
};

/// Reads a model file of either kind (a discrete or a density behavior model, told apart by its
/// content), computes its normaliser unless the file carries one, and generates its project:
/// what `augur export-plugin` and the build-time exporter run.
/// @throws augur::Error naming the file when it is not a valid behavior model.
ExportedFile export_model_file(const std::string& path);

/// Writes the project's files into `directory` (created when missing) and returns their paths.
/// @throws augur::Error [augur.plugin.402] when a file cannot be written.
std::vector<std::string> write_plugin_project(const PluginProject& project,
                                              const std::string& directory);

}  // namespace augur::plugin_export
