// model_set.cpp: finds and loads a model set; every model must share one track encoder.
#include "augur/sim/model_set.hpp"

#include <algorithm>
#include <filesystem>
#include <optional>

#include "augur/sim/data_files.hpp"
#include "augur/sim/error.hpp"

namespace augur::sim {

namespace fs = std::filesystem;

std::string default_models_dir(const std::string& encoder) {
  const fs::path data(data_dir());
  for (const auto& base : {data.parent_path() / "plugins" / "models", data.parent_path() / "models"}) {
    if (fs::is_directory(base / encoder)) return (base / encoder).string();
  }
  return (data.parent_path() / "plugins" / "models" / encoder).string();
}

ModelSet load_model_set(const std::string& dir) {
  ModelSet set{dir, {}, {}, {}};
  if (!fs::is_directory(dir)) throw SimError(162, dir, "no such model directory");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  std::string key;
  std::vector<std::shared_ptr<const BehaviorModel>> models;
  for (const auto& file : files) {
    std::optional<BehaviorModel> loaded;
    try {
      loaded.emplace(with_normalizer(load_behavior_model(file.string())));
    } catch (const std::exception& e) {
      throw SimError(162, file.string(), e.what());
    }
    if (!loaded->encoder.tracks_based()) throw SimError(162, file.string(), "not a track encoder's model");
    if (!key.empty() && loaded->encoder.key() != key) {
      throw SimError(162, file.string(), "its encoder differs from the other models' in the set");
    }
    key = loaded->encoder.key();
    set.encoder = loaded->encoder;
    models.push_back(std::make_shared<const BehaviorModel>(std::move(*loaded)));
  }
  if (models.empty()) throw SimError(162, dir, "no *.json models");
  std::sort(models.begin(), models.end(), [](const auto& a, const auto& b) { return a->name < b->name; });
  for (const auto& m : models) set.names.push_back(m->name);
  set.models = std::move(models);
  return set;
}

}  // namespace augur::sim
