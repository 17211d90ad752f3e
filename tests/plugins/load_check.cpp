// load_check.cpp: loads plugins with the real registry loader and prints what it sees (for
// out_of_tree.cmake).
#include <cstdio>
#include <exception>
#include <random>
#include <string>
#include <vector>

#include "augur/registry/registry.hpp"

namespace {

// load_check --features EXPORTED.so MODEL.json: an exported density plugin (ABI 1.1) against its
// JSON model on random feature vectors; prints "identical" or where they differ.
int compare_features(const char* so, const char* json_path) {
  auto plugin = augur::registry::load_model_file(so);
  auto json = augur::registry::load_model_file(json_path);
  const auto d = static_cast<std::size_t>(json->density_model()->hmm.num_dimensions());
  std::printf("%s %s %s N=%d D=%zu features=%d\n", plugin->name().c_str(),
              plugin->entry().version.c_str(), augur::registry::to_string(plugin->kind()),
              plugin->entry().num_states, d, plugin->consumes_features() ? 1 : 0);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> turn(-180.0, 180.0), other(-3.0, 3.0);
  for (int run = 0; run < 50; ++run) {
    auto a = plugin->create_session();
    auto b = json->create_session();
    for (int t = 0; t < 40; ++t) {
      std::vector<double> features(d);
      for (std::size_t f = 0; f < d; ++f) features[f] = f == 0 ? turn(rng) : other(rng);
      const auto& x = a->observe_features(features.data(), d);
      const auto& y = b->observe_features(features.data(), d);
      if (x.log_p != y.log_p || x.likelihood != y.likelihood) {
        std::printf("differ at t=%d: %.17g %.17g\n", t + 1, x.log_p, y.log_p);
        return 1;
      }
    }
  }
  std::printf("identical\n");
  return 0;
}

}  // namespace

// usage: load_check PLUGIN.so... [EXPORTED.so MODEL.json]: prints one line per plugin; when the
// last two arguments are an exported .so and its JSON model, also compares them on random
// sequences. With --features first, see compare_features().
int main(int argc, char** argv) {
  try {
    if (argc == 4 && std::string(argv[1]) == "--features")
      return compare_features(argv[2], argv[3]);
    for (int k = 1; k < argc; ++k) {
      auto model = augur::registry::load_model_file(argv[k]);
      auto session = model->create_session();
      std::printf("%s %s %s N=%d M=%d log_p(0)=%.10f\n", model->name().c_str(),
                  model->entry().version.c_str(), augur::registry::to_string(model->kind()),
                  model->entry().num_states, model->num_symbols(), session->observe(0).log_p);
    }
    if (argc >= 4) {
      auto plugin = augur::registry::load_model_file(argv[argc - 2]);
      auto json = augur::registry::load_model_file(argv[argc - 1]);
      std::mt19937_64 rng(7);
      for (int run = 0; run < 50; ++run) {
        auto a = plugin->create_session();
        auto b = json->create_session();
        for (int t = 0; t < 40; ++t) {
          const int s = static_cast<int>(rng() % static_cast<unsigned>(json->num_symbols()));
          const auto& x = a->observe(s);
          const auto& y = b->observe(s);
          if (x.log_p != y.log_p || x.likelihood != y.likelihood) {
            std::printf("differ at t=%d: %.17g %.17g\n", t + 1, x.log_p, y.log_p);
            return 1;
          }
        }
      }
      std::printf("identical\n");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "load_check: %s\n", e.what());
    return 1;
  }
  return 0;
}
