// registry_latency.cpp: measures directory-change-to-catalogue latency of the model registry
// (target < 200 ms).
//
// For each kind of change (a new JSON model written in place, a JSON model replaced by rename, a
// .so copied in, a file deleted) it times from just before the file operation to the subscriber
// callback that publishes the catalogue showing the change. The latency is the debounce (the
// registry waits for the file to be quiet) plus validation, the normaliser and the swap.
//
// usage: augur-registry-latency [repetitions=30] [debounce_ms=50]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "augur/registry/registry.hpp"

namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

struct Waiter {
  std::mutex mutex;
  std::condition_variable changed;
  augur::registry::Snapshot latest;
  Clock::time_point when;

  /// Waits until `done(snapshot)` holds for a published snapshot; returns when it was published.
  Clock::time_point wait_for(const std::function<bool(const augur::registry::Catalog&)>& done) {
    std::unique_lock<std::mutex> lock(mutex);
    if (!changed.wait_for(lock, std::chrono::seconds(10),
                          [&] { return latest != nullptr && done(*latest); })) {
      std::fprintf(stderr, "timed out waiting for the catalogue\n");
      std::exit(1);
    }
    return when;
  }
};

std::string model_text(int version) {
  std::ifstream in(AUGUR_LATENCY_MODEL);
  nlohmann::json model = nlohmann::json::parse(in);
  model["version"] = std::to_string(version);
  return model.dump(1);
}

void report(const char* what, std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  const auto at = [&](double q) {
    return ms[std::min(ms.size() - 1, static_cast<std::size_t>(q * ms.size()))];
  };
  std::printf("%-28s n=%-3zu median %6.1f ms   p95 %6.1f ms   max %6.1f ms\n", what, ms.size(),
              at(0.5), at(0.95), ms.back());
}

}  // namespace

int main(int argc, char** argv) {
  const int repetitions = argc > 1 ? std::atoi(argv[1]) : 30;
  const int debounce_ms = argc > 2 ? std::atoi(argv[2]) : 50;
  const fs::path dir = fs::temp_directory_path() / ("augur-latency-" + std::to_string(::getpid()));
  fs::create_directories(dir);

  augur::registry::RegistryOptions options;
  options.debounce = std::chrono::milliseconds(debounce_ms);
  augur::registry::ModelRegistry registry(dir.string(), options);
  Waiter waiter;
  registry.subscribe([&](const augur::registry::Snapshot& s) {
    std::lock_guard<std::mutex> lock(waiter.mutex);
    waiter.latest = s;
    waiter.when = Clock::now();
    waiter.changed.notify_all();
  });
  registry.start();

  auto version_is = [](const std::string& name, int v) {
    return [name, v](const augur::registry::Catalog& c) {
      auto m = c.find(name);
      return m != nullptr && m->entry().version == std::to_string(v);
    };
  };
  auto absent = [](const std::string& name) {
    return [name](const augur::registry::Catalog& c) { return c.find(name) == nullptr; };
  };
  const auto ms = [](Clock::time_point from, Clock::time_point to) {
    return std::chrono::duration<double, std::milli>(to - from).count();
  };

  std::vector<double> create, replace, plugin, removal;
  int version = 0;
  for (int k = 0; k < repetitions; ++k) {
    const fs::path json = dir / "zigzag_demo.json";
    // 1. a new JSON file, written in place (IN_CREATE, IN_MODIFY, IN_CLOSE_WRITE).
    ++version;
    auto t0 = Clock::now();
    { std::ofstream(json) << model_text(version); }
    create.push_back(ms(t0, waiter.wait_for(version_is("zigzag_demo", version))));
    // 2. replaced by rename (IN_MOVED_TO), as installers and `mv` do.
    ++version;
    const std::string text = model_text(version);
    { std::ofstream(dir / ".staging") << text; }
    t0 = Clock::now();
    fs::rename(dir / ".staging", json);
    replace.push_back(ms(t0, waiter.wait_for(version_is("zigzag_demo", version))));
    // 3. a .so copied in (cp), then 4. deleted.
    t0 = Clock::now();
    fs::copy_file(AUGUR_LATENCY_PLUGIN, dir / "square_cdhmm.so",
                  fs::copy_options::overwrite_existing);
    plugin.push_back(ms(t0, waiter.wait_for([](const augur::registry::Catalog& c) {
      return c.find("square_cdhmm") != nullptr;
    })));
    t0 = Clock::now();
    fs::remove(dir / "square_cdhmm.so");
    fs::remove(json);
    removal.push_back(ms(t0, waiter.wait_for([&](const augur::registry::Catalog& c) {
      return absent("square_cdhmm")(c) && absent("zigzag_demo")(c);
    })));
  }
  registry.stop();
  fs::remove_all(dir);
  std::printf("registry change-to-catalogue latency, debounce %d ms (target < 200 ms):\n",
              debounce_ms);
  report("new JSON model (write)", create);
  report("JSON model replaced (mv)", replace);
  report(".so plugin copied in (cp)", plugin);
  report("files deleted", removal);
  return 0;
}
