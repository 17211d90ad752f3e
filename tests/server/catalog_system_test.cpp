// catalog_system_test.cpp: the model catalogue over DDS: augur models, late joiners, hot reload.
#include <gtest/gtest.h>
#include <gmock/gmock.h>

#include <filesystem>
#include <thread>

#include "augur/core/algorithms.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

using ::testing::HasSubstr;

const nlohmann::json* find_entry(const nlohmann::json& catalog, const std::string& name,
                                 const std::string& status) {
  for (const auto& model : catalog.at("models")) {
    if (model.at("name") == name && model.at("status") == status) return &model;
  }
  return nullptr;
}

// `augur models --json` prints the documented shape: name, version, source, kind, status, error.
TEST(CatalogSystem, ModelsCommandPrintsTheCatalogue) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 1});
  write_model(models.file("beta.json"), {"beta", external_encoder(3), 3, 3, 2, 4.0, 0.5, "2.1"});
  Daemon daemon(60, models.path());
  TestBus bus(60);
  bus.wait_for_daemon();

  const CommandResult result = run_cli({"models", "--domain", "60", "--json"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const auto catalog = nlohmann::json::parse(result.out);
  ASSERT_EQ(catalog.at("models").size(), 2u);
  const auto& beta = catalog.at("models")[1];
  EXPECT_EQ(beta.at("name"), "beta");
  EXPECT_EQ(beta.at("version"), "2.1");
  EXPECT_EQ(beta.at("source"), std::filesystem::canonical(models.file("beta.json")).string());
  EXPECT_EQ(beta.at("kind"), "json");
  EXPECT_EQ(beta.at("status"), "loaded");
  EXPECT_TRUE(beta.at("error").is_null());
  EXPECT_EQ(beta.at("n_states"), 3);

  const CommandResult table = run_cli({"models", "--domain", "60"});
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_THAT(table.out, HasSubstr("beta                2.1       json  loaded"));
}

// A client that joins long after the catalogue was published still receives it at once
// (TRANSIENT_LOCAL), without any catalogue change.
TEST(CatalogSystem, LateJoinerReceivesTheCatalogue) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 1});
  Daemon daemon(61, models.path());
  {
    TestBus early(61);
    early.wait_for_daemon();
  }
  std::this_thread::sleep_for(1500ms);
  TestBus late(61);
  const auto start = std::chrono::steady_clock::now();
  const auto catalog = late.wait_for_catalog([](const nlohmann::json&) { return true; }, 5s);
  ASSERT_TRUE(catalog.has_value());
  EXPECT_LT(std::chrono::steady_clock::now() - start, 3s);
  EXPECT_EQ(catalog->at("revision"), 1);
  EXPECT_NE(find_entry(*catalog, "alpha", "loaded"), nullptr);
}

// A model file copied into the directory mid-stream is published in the catalogue and scored
// at once, without a restart; it catches up on the episode so far, so its log P equals the
// batch log-likelihood of every symbol of the episode.
TEST(CatalogSystem, ModelCopiedInMidStreamIsScored) {
  TempDir models;
  const ModelSpec alpha{"alpha", external_encoder(3), 2, 3, 11};
  const ModelSpec beta{"beta", external_encoder(3), 3, 3, 12, 8.0};
  write_model(models.file("alpha.json"), alpha);
  Daemon daemon(62, models.path(), kEpisodeMode);
  TestBus bus(62);
  bus.wait_for_daemon();

  const std::vector<int> symbols{0, 2, 1, 1, 0, 2};
  for (std::size_t i = 0; i < 3; ++i) bus.publish_observation(9, "test", symbols[i], i + 1, 10.0 + i);
  ASSERT_EQ(bus.take_estimates(3).size(), 3u);

  write_model(models.file("beta.json"), beta);
  const auto catalog = bus.wait_for_catalog(
      [](const nlohmann::json& c) { return find_entry(c, "beta", "loaded") != nullptr; });
  ASSERT_TRUE(catalog.has_value()) << daemon.log();

  for (std::size_t i = 3; i < symbols.size(); ++i) bus.publish_observation(9, "test", symbols[i], i + 1, 10.0 + i);
  const auto estimates = bus.take_estimates(3);
  ASSERT_EQ(estimates.size(), 3u);
  const auto& last = estimates.back();
  ASSERT_EQ(last.at("scores").size(), 2u);
  EXPECT_EQ(last.at("t"), 6);
  EXPECT_EQ(last.at("scores")[1].at("model"), "beta");
  EXPECT_NEAR(last.at("scores")[1].at("log_p").get<double>(), log_likelihood(model_hmm(beta), symbols), 1e-9);
  EXPECT_NEAR(last.at("scores")[0].at("log_p").get<double>(), log_likelihood(model_hmm(alpha), symbols), 1e-9);
}

// A corrupted replacement of a loaded model is shown as an error entry while the good model
// keeps its loaded entry and keeps scoring.
TEST(CatalogSystem, CorruptedReplacementKeepsTheOldModelRunning) {
  TempDir models;
  const ModelSpec alpha{"alpha", external_encoder(3), 2, 3, 21};
  write_model(models.file("alpha.json"), alpha);
  Daemon daemon(63, models.path());
  TestBus bus(63);
  bus.wait_for_daemon();

  write_file(models.file("alpha.json"), "{\"format\": \"augur.behavior/1\", \"name\": ");
  const auto catalog = bus.wait_for_catalog(
      [](const nlohmann::json& c) { return find_entry(c, "alpha", "error") != nullptr; });
  ASSERT_TRUE(catalog.has_value()) << daemon.log();
  ASSERT_NE(find_entry(*catalog, "alpha", "loaded"), nullptr);

  const CommandResult result = run_cli({"models", "--domain", "63", "--json"});
  ASSERT_EQ(result.exit_code, 0);
  const auto printed = nlohmann::json::parse(result.out);
  const auto* error = find_entry(printed, "alpha", "error");
  ASSERT_NE(error, nullptr);
  EXPECT_THAT(error->at("error").get<std::string>(), HasSubstr("alpha.json"));
  const auto* loaded = find_entry(printed, "alpha", "loaded");
  ASSERT_NE(loaded, nullptr);
  EXPECT_TRUE(loaded->at("error").is_null());

  const std::vector<int> symbols{1, 2, 0};
  for (std::size_t i = 0; i < symbols.size(); ++i) bus.publish_observation(4, "test", symbols[i], i + 1, 5.0 + i);
  const auto estimates = bus.take_estimates(3);
  ASSERT_EQ(estimates.size(), 3u);
  EXPECT_NEAR(estimates.back().at("scores")[0].at("log_p").get<double>(),
              log_likelihood(model_hmm(alpha), symbols), 1e-9);
}

// A removed model stops being scored at once, mid-episode.
TEST(CatalogSystem, RemovedModelStopsBeingScored) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 31});
  write_model(models.file("beta.json"), {"beta", external_encoder(3), 2, 3, 32});
  Daemon daemon(64, models.path(), kEpisodeMode);
  TestBus bus(64);
  bus.wait_for_daemon();
  bus.publish_observation(1, "test", 0, 1, 1.0);
  ASSERT_EQ(bus.take_estimates(1).at(0).at("scores").size(), 2u);

  std::filesystem::remove(models.file("beta.json"));
  ASSERT_TRUE(bus.wait_for_catalog([](const nlohmann::json& c) { return c.at("models").size() == 1; }));
  bus.publish_observation(1, "test", 1, 2, 2.0);
  const auto estimates = bus.take_estimates(1);
  ASSERT_EQ(estimates.size(), 1u);
  ASSERT_EQ(estimates[0].at("scores").size(), 1u);
  EXPECT_EQ(estimates[0].at("scores")[0].at("model"), "alpha");
  EXPECT_EQ(estimates[0].at("t"), 2);
}

// A bad edit of a loaded model is rejected and the loaded version keeps serving; the rejected
// file is an error everywhere errors are counted, as in the catalogue: `augur stats`, the stats
// reply, and the log's "N models loaded, E errors" line. Fixing the file clears it.
TEST(CatalogSystem, RejectedEditIsCountedAsAnError) {
  constexpr std::uint32_t kDomain = 150;
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 41});
  write_model(models.file("beta.json"), {"beta", external_encoder(3), 2, 3, 42});
  Daemon daemon(kDomain, models.path());
  TestBus bus(kDomain);
  bus.wait_for_daemon();
  ASSERT_EQ(bus.stats().at("model_errors"), 0);
  const std::string domain = std::to_string(kDomain);

  // The edit: beta.json is replaced (atomically, as an editor saves) by a truncated document.
  write_file(models.file("beta.json"), R"({"format": "augur.behavior/1", "name": "beta")");
  // The catalogue lists it twice: the loaded version that serves, and the rejected file.
  const auto rejected = bus.wait_for_catalog([](const nlohmann::json& catalog) {
    return find_entry(catalog, "beta", "loaded") != nullptr &&
           find_entry(catalog, "beta", "error") != nullptr;
  });
  ASSERT_TRUE(rejected.has_value()) << daemon.log();
  EXPECT_THAT(find_entry(*rejected, "beta", "error")->at("error").get<std::string>(),
              HasSubstr("[augur.json.104]"));

  const nlohmann::json stats = bus.stats();
  EXPECT_EQ(stats.at("models_loaded"), 2);  // beta's loaded version still serves
  EXPECT_EQ(stats.at("model_errors"), 1);
  const CommandResult cli = run_cli({"stats", "--domain", domain, "--json"});
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  EXPECT_EQ(nlohmann::json::parse(cli.out).at("model_errors"), 1);
  const std::string revision = std::to_string(rejected->at("revision").get<int>());
  EXPECT_TRUE(eventually(
      [&] {
        return daemon.log().find("catalogue revision " + revision +
                                 ": 2 models loaded, 1 errors") != std::string::npos;
      },
      5s))
      << daemon.log();

  // Fixed: no error any more.
  write_model(models.file("beta.json"), {"beta", external_encoder(3), 2, 3, 43, 4.0, 0.5, "2"});
  ASSERT_TRUE(bus.wait_for_catalog([](const nlohmann::json& catalog) {
    const auto* beta = find_entry(catalog, "beta", "loaded");
    return beta != nullptr && beta->at("version") == "2" &&
           find_entry(catalog, "beta", "error") == nullptr;
  }));
  EXPECT_EQ(bus.stats().at("model_errors"), 0);
  EXPECT_THAT(daemon.log(), HasSubstr("2 models loaded, 0 errors"));
}

}  // namespace
}  // namespace augur::test
