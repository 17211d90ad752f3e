// registry_concurrency_test.cpp: models are added, replaced and deleted while worker threads score
// continuously.
#include <atomic>
#include <deque>

#include "plugin_test_support.hpp"

namespace augur::test {
namespace {

using registry::ModelRegistry;

/// What one worker found.
struct Tally {
  std::uint64_t scores = 0;
  std::uint64_t torn = 0;      // a score that does not match the model version it came from
  std::uint64_t held_bad = 0;  // a long-lived session whose library changed under it
  std::string first_problem;
};

/// Checks a fresh or long-lived session's next score against the version signature of its model.
bool consistent(const registry::Model& model, registry::ScoringSession& session) {
  const int version = std::stoi(model.entry().version);
  const std::size_t t = session.current().length + 1;
  const double log_p = session.observe(0).log_p;
  if (model.kind() == registry::ModelKind::plugin)
    return log_p == -static_cast<double>(t) * version;
  return std::abs(log_p - static_cast<double>(t) * std::log(signature_probability(version))) < 1e-9;
}

// Workers score every model of the current snapshot, and keep some sessions across swaps, while
// a writer replaces (atomically and in place), deletes, re-adds and corrupts the files. No score
// may come from a half-loaded or mixed model, no long-lived session may lose its library, and
// every library is closed at the end.
TEST(RegistryConcurrency, SwapsUnderContinuousScoring) {
  const std::size_t libraries_before = registry::open_plugin_libraries();
  {
    TempDir dir;
    write_file(dir / "sig.json", signature_model("sig", 1));
    copy_file(so_path("tp_versioned_v1"), dir / "versioned.so");
    registry::RegistryOptions options;
    options.debounce = std::chrono::milliseconds(5);
    ModelRegistry registry(dir.path(), options);
    registry.start();

    std::atomic<bool> done{false};
    std::atomic<std::uint64_t> publications{0};
    registry.subscribe([&](const registry::Snapshot&) { ++publications; });
    constexpr int kWorkers = 4;
    std::vector<Tally> tallies(kWorkers);
    std::vector<std::thread> workers;
    for (int w = 0; w < kWorkers; ++w) {
      workers.emplace_back([&, w] {
        Tally& tally = tallies[static_cast<std::size_t>(w)];
        std::deque<std::pair<std::shared_ptr<const registry::Model>,
                             std::unique_ptr<registry::ScoringSession>>>
            held;
        while (!done.load()) {
          const auto snapshot = registry.snapshot();
          for (const auto& model : snapshot->models) {
            auto session = model->create_session();
            for (int k = 0; k < 3; ++k) {
              ++tally.scores;
              if (!consistent(*model, *session)) {
                ++tally.torn;
                if (tally.first_problem.empty())
                  tally.first_problem = model->name() + " v" + model->entry().version;
              }
            }
            if (held.size() < 16) held.emplace_back(model, std::move(session));
          }
          for (auto& [model, session] : held) {
            if (session->current().length > 1000) session->reset();
            if (!consistent(*model, *session)) ++tally.held_bad;
          }
          if (!held.empty() && tally.scores % 7 == 0)
            held.pop_front();  // end sessions now and then
        }
      });
    }

    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(2500);
    for (int step = 0; std::chrono::steady_clock::now() < deadline; ++step) {
      const int version = 1 + step % 3;
      switch (step % 6) {
        case 0:
          write_file_atomically(dir / "sig.json", signature_model("sig", version));
          break;
        case 1:
          install_file(so_path("tp_versioned_v" + std::to_string(version)), dir / "versioned.so");
          break;
        case 2:
          write_file(dir / "sig.json", signature_model("sig", version));
          break;  // in place
        case 3:
          write_file(dir / "sig.json",
                     "{\"format\": \"augur.behavior/1\", \"name\": \"sig\"");  // bad: kept old
          break;
        case 4:
          std::filesystem::remove(dir / "versioned.so");
          break;
        case 5:
          copy_file(so_path("tp_versioned_v" + std::to_string(version)), dir / "versioned.so");
          break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(15));
    }
    write_file(dir / "sig.json", signature_model("sig", 2));
    EXPECT_TRUE(eventually([&] {
      auto m = registry.snapshot()->find("sig");
      return m != nullptr && m->entry().version == "2";
    }));
    done = true;
    for (auto& t : workers) t.join();

    std::uint64_t scores = 0;
    for (const auto& tally : tallies) {
      scores += tally.scores;
      EXPECT_EQ(tally.torn, 0u) << tally.first_problem;
      EXPECT_EQ(tally.held_bad, 0u);
    }
    EXPECT_GT(scores, 1000u);
    EXPECT_GT(publications.load(), 20u);
    registry.stop();
  }
  EXPECT_EQ(registry::open_plugin_libraries(),
            libraries_before);  // every dlopen matched by a dlclose
}

}  // namespace
}  // namespace augur::test
