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
  ModelSet set{dir, {}, {}, {}, {}};
  if (!fs::is_directory(dir)) throw SimError(162, dir, "no such model directory");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  std::string key;
  std::vector<std::pair<std::string, std::string>> names;  // (name, file), to sort
  for (const auto& file : files) {
    try {
      const nlohmann::json json = read_json_file(file.string());
      if (is_density_model_json(json)) {
        auto model = std::make_shared<const DensityBehaviorModel>(
            with_normalizer(density_behavior_model_from_json(json, file.string())));
        set.encoder = model->encoder;
        names.emplace_back(model->name, file.string());
        set.density_models.push_back(std::move(model));
      } else {
        auto model = std::make_shared<const BehaviorModel>(
            with_normalizer(behavior_model_from_json(json, file.string())));
        if (!model->encoder.tracks_based()) {
          throw SimError(162, file.string(), "not a track encoder's model");
        }
        set.encoder = model->encoder;
        names.emplace_back(model->name, file.string());
        set.models.push_back(std::move(model));
      }
    } catch (const SimError&) {
      throw;
    } catch (const std::exception& e) {
      throw SimError(162, file.string(), e.what());
    }
    if (!key.empty() && set.encoder.key() != key) {
      throw SimError(162, file.string(), "its encoder differs from the other models' in the set");
    }
    key = set.encoder.key();
  }
  if (names.empty()) throw SimError(162, dir, "no *.json models");
  if (!set.models.empty() && !set.density_models.empty()) {
    throw SimError(162, dir, "mixes discrete and density models");
  }
  const auto by_name = [](const auto& a, const auto& b) { return a->name < b->name; };
  std::sort(set.models.begin(), set.models.end(), by_name);
  std::sort(set.density_models.begin(), set.density_models.end(), by_name);
  std::sort(names.begin(), names.end());
  for (const auto& entry : names) set.names.push_back(entry.first);
  return set;
}

}  // namespace augur::sim
