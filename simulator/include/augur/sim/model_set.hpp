// model_set.hpp: a directory of behavior models that share one track encoder (a shipped model set):
// discrete models (symbol encoders) or density models (the feature encoder).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "augur/core/model.hpp"

namespace augur::sim {

/// The models of one directory, sorted by name (as augurd orders its scores).
struct ModelSet {
  std::string dir;
  std::vector<std::string> names;
  std::vector<std::shared_ptr<const BehaviorModel>> models;  ///< same order as names; empty
                                                             ///< for a density set
  std::vector<std::shared_ptr<const DensityBehaviorModel>> density_models;  ///< or these
  EncoderSpec encoder;
};

/// The shipped set of `encoder`: plugins/models/<encoder> of the source tree, or
/// share/augur/models/<encoder> of an install.
std::string default_models_dir(const std::string& encoder);

/// Loads every *.json model of `dir`.
/// @throws SimError 162 when the directory is missing or empty, a model is invalid, or the
///         models do not share one track encoder (symbol or feature encoder).
ModelSet load_model_set(const std::string& dir);

}  // namespace augur::sim
