// registry_test.cpp: the registry's catalogue rules and the bad-input corpus (real files, real
// dlopen, no inotify).
#include <algorithm>
#include <fstream>
#include <limits>

#include "augur/core/density_algorithms.hpp"
#include "plugin_test_support.hpp"

namespace augur::test {
namespace {

using registry::ModelRegistry;
using registry::ModelStatus;
using registry::RegistryOptions;
using ::testing::HasSubstr;

RegistryOptions no_watch() {
  RegistryOptions options;
  options.watch = false;
  return options;
}

/// A good model's JSON with one edit applied.
std::string edited(const std::function<void(nlohmann::json&)>& edit,
                   const std::string& name = "bad") {
  nlohmann::json model = nlohmann::json::parse(signature_model(name, 1));
  edit(model);
  return model.dump(1);
}

/// Sets the mtime of `path` `seconds_ago` in the past (for "older file wins" ordering).
void age(const std::string& path, int seconds_ago) {
  const auto when =
      std::filesystem::file_time_type::clock::now() - std::chrono::seconds(seconds_ago);
  std::filesystem::last_write_time(path, when);
}

struct Case {
  const char* file;
  std::vector<std::string> message;  // substrings the entry's last_error must contain
};

/// Writes every bad input of the corpus into `dir`; returns the expected messages.
std::vector<Case> write_corpus(const TempDir& dir) {
  const std::string good = signature_model("corpus", 1);
  write_file(dir / "malformed.json", R"({"format": "augur.behavior/1", "name": })");
  write_file(dir / "truncated.json", good.substr(0, good.size() / 2));
  write_file(dir / "empty.json", "");
  write_file(dir / "wrong_shape.json", edited([](auto& m) { m["hmm"]["A"] = {{0.5, 0.5}}; }));
  write_file(dir / "negative.json", edited([](auto& m) {
               m["hmm"]["B"][0] = {1.2, -0.1, -0.05, -0.05};
             }));
  write_file(dir / "nan_string.json", edited([](auto& m) { m["hmm"]["B"][0][1] = "NaN"; }));
  write_file(dir / "row_sum.json", edited([](auto& m) {
               m["hmm"]["B"][0] = {0.5, 0.5, 0.1, 0.1};
             }));
  write_file(dir / "m_mismatch.json", edited([](auto& m) { m["encoder"]["alphabet_size"] = 5; }));
  write_file(dir / "unknown_key.json", edited([](auto& m) { m["colour"] = "blue"; }));
  write_file(dir / "unknown_encoder.json", edited([](auto& m) {
               m["encoder"] = {{"name", "sonar"}};
             }));
  write_file(dir / "huge_t.json", edited([](auto& m) { m["expected_length"] = 1e9; }));
  {
    std::ofstream deep(dir / "deep.json");
    deep << std::string(100000, '[') << std::string(100000, ']');
  }
  {
    // 50 MB: a valid-looking model padded with whitespace (never read past the size check).
    std::ofstream huge(dir / "huge.json", std::ios::binary);
    huge << good;
    const std::string pad(1 << 20, ' ');
    for (int k = 0; k < 50; ++k) huge << pad;
  }
  write_file(dir / "text.so", "#!/bin/sh\necho this is a shell script, not a shared library\n");
  copy_file(so_path("tp_no_entry"), dir / "no_entry.so");
  copy_file(so_path("tp_bad_major"), dir / "bad_major.so");
  copy_file(so_path("tp_small_struct"), dir / "small_struct.so");
  copy_file(so_path("tp_null_observe"), dir / "null_observe.so");
  copy_file(so_path("tp_bad_dims"), dir / "bad_dims.so");
  copy_file(so_path("tp_bad_m"), dir / "bad_m.so");
  return {
      {"malformed.json",
       {dir / "malformed.json: line 1, column 40: malformed JSON: ", "[augur.json.102]"}},
      {"truncated.json", {dir / "truncated.json: ", "truncated JSON: ", "[augur.json.104]"}},
      {"empty.json",
       {dir /
        "empty.json: line 1, column 1: file is empty, expected a JSON object [augur.json.101]"}},
      {"wrong_shape.json",
       {dir /
        "wrong_shape.json: /hmm/A: A is 1x2, expected 1x1 (N = size of pi) [augur.model.201]"}},
      {"negative.json",
       {dir / "negative.json: /hmm/B/0/1: B[0][1] = -0.1 is negative, expected a probability >= 0 "
              "[augur.model.203]"}},
      {"nan_string.json",
       {dir / "nan_string.json: /hmm/B/0/1: expected a number, found a string (\"NaN\") "
              "[augur.model.202]"}},
      {"row_sum.json",
       {dir / "row_sum.json: /hmm/B/0: ", "sums to 1.2, expected 1 ± 1e-6 [augur.model.204]"}},
      {"m_mismatch.json",
       {dir / "m_mismatch.json: /hmm/B/0: B has M = 4 symbols, but encoder \"external\" emits 5 "
              "[augur.model.303]"}},
      {"unknown_key.json",
       {dir / "unknown_key.json: /colour: unknown key \"colour\"", "[augur.model.103]"}},
      {"unknown_encoder.json",
       {dir / "unknown_encoder.json: /encoder/name: ", "[augur.model.302]"}},
      {"huge_t.json",
       {dir / "huge_t.json: /expected_length: expected_length 1000000000.000000 needs a normaliser "
              "of "
              "2000000000 steps, more than the registry computes (4096)",
        "[augur.registry.104]"}},
      {"deep.json",
       {dir / "deep.json: line 1, column 65: JSON nested deeper than 64 levels [augur.json.103]"}},
      {"huge.json",
       {dir / "huge.json: file is ",
        "bytes, larger than the limit of 8388608 bytes [augur.json.106]"}},
      {"text.so", {dir / "text.so: dlopen: not a loadable shared library: ", "[augur.plugin.103]"}},
      {"no_entry.so",
       {dir / "no_entry.so: dlsym: no entry point augur_behavior_plugin()", "[augur.plugin.104]"}},
      {"bad_major.so",
       {dir / "bad_major.so: descriptor.abi_major: plugin ABI 2.0 is not supported",
        "[augur.plugin.106]"}},
      {"small_struct.so",
       {dir / "small_struct.so: descriptor.struct_size: struct_size is 16", "[augur.plugin.107]"}},
      {"null_observe.so",
       {dir /
        "null_observe.so: descriptor.observe_symbol: required callback observe_symbol is NULL "
        "[augur.plugin.108]"}},
      {"bad_dims.so",
       {dir / "bad_dims.so: descriptor.hmm.num_symbols: HMM has 5 symbols", "[augur.plugin.112]"}},
      {"bad_m.so",
       {dir / "bad_m.so: descriptor.num_symbols: num_symbols is 5 but encoder",
        "[augur.plugin.111]"}},
  };
}

// Every bad input is rejected with its specific message, while the good models keep working.
TEST(RegistryCorpus, EachBadInputIsRejectedWithItsMessage) {
  TempDir dir;
  write_file(dir / "good.json", signature_model("good", 3));
  copy_file(so_path("tp_versioned_v1"), dir / "good_plugin.so");
  const auto cases = write_corpus(dir);
  ModelRegistry registry(dir.path(), no_watch());
  registry.start();
  const auto snapshot = registry.snapshot();

  ASSERT_EQ(snapshot->entries.size(), cases.size() + 2);
  EXPECT_EQ(snapshot->num_errors(), cases.size());
  for (const auto& c : cases) {
    const auto* entry = entry_for(*snapshot, c.file);
    ASSERT_NE(entry, nullptr) << c.file;
    EXPECT_EQ(entry->status, ModelStatus::error) << c.file;
    EXPECT_EQ(entry->name, std::filesystem::path(c.file).stem().string());
    EXPECT_EQ(entry->source_file, dir / c.file);
    for (const auto& part : c.message) EXPECT_THAT(entry->last_error, HasSubstr(part)) << c.file;
    EXPECT_FALSE(entry->last_error_id.empty());
    EXPECT_THAT(entry->last_error, HasSubstr("[" + entry->last_error_id + "]"));
  }
  ASSERT_EQ(snapshot->models.size(), 2u);
  auto good = snapshot->find("good");
  ASSERT_NE(good, nullptr);
  EXPECT_NEAR(good->create_session()->observe(0).log_p, std::log(signature_probability(3)), 1e-12);
  auto plugin = snapshot->find("versioned");
  ASSERT_NE(plugin, nullptr);
  EXPECT_EQ(plugin->create_session()->observe(0).log_p, -1.0);

  // The registry stays healthy: a new good file loads on the next rescan.
  write_file(dir / "later.json", signature_model("later", 2));
  const auto after = registry.rescan();
  EXPECT_NE(after->find("later"), nullptr);
  EXPECT_EQ(after->num_errors(), cases.size());
  EXPECT_GT(after->revision, snapshot->revision);
}

// A duplicate name is an error on the newer file; the older model keeps running, and the newer
// file takes over when the older one is removed.
TEST(RegistryCatalog, DuplicateNameIsAnErrorOnTheNewerFile) {
  TempDir dir;
  write_file(dir / "b_old.json", signature_model("twin", 1));
  age(dir / "b_old.json", 60);
  write_file(dir / "a_new.json", signature_model("twin", 2));
  ModelRegistry registry(dir.path(), no_watch());
  registry.start();
  auto snapshot = registry.snapshot();
  ASSERT_NE(snapshot->find("twin"), nullptr);
  EXPECT_EQ(snapshot->find("twin")->entry().version, "1");
  const auto* newer = entry_for(*snapshot, "a_new.json");
  ASSERT_NE(newer, nullptr);
  EXPECT_EQ(newer->status, ModelStatus::error);
  EXPECT_EQ(newer->last_error,
            dir / "a_new.json: /name: model name \"twin\" is already served by " +
                (dir / "b_old.json") + " [augur.registry.201]");

  std::filesystem::remove(dir / "b_old.json");
  snapshot = registry.rescan();
  ASSERT_NE(snapshot->find("twin"), nullptr);
  EXPECT_EQ(snapshot->find("twin")->entry().version, "2");
  EXPECT_EQ(snapshot->num_errors(), 0u);
}

// A model with a transition too small for the linear forward step (a_01 = 1e-323, subnormal)
// loads and serves; the load logs a warning naming the state.
TEST(RegistryCatalog, ModelThatStepsInLogSpaceLoadsWithAWarning) {
  TempDir dir;
  write_file(dir / "slow.json",
             edited(
                 [](auto& m) {
                   m["hmm"] = {{"pi", {1.0, 0.0}},
                               {"A", {{1.0, 1e-323}, {0.5, 0.5}}},
                               {"B", {{0.25, 0.25, 0.25, 0.25}, {0.25, 0.25, 0.25, 0.25}}}};
                 },
                 "slow"));
  write_file(dir / "fast.json", signature_model("fast", 1));
  std::vector<std::string> lines;
  RegistryOptions options = no_watch();
  options.log = [&lines](std::string_view line) { lines.emplace_back(line); };
  ModelRegistry registry(dir.path(), options);
  registry.start();
  ASSERT_NE(registry.snapshot()->find("slow"), nullptr);
  ASSERT_NE(registry.snapshot()->find("fast"), nullptr);
  const std::string warning =
      dir /
      "slow.json: /hmm/A: state 0 has a transition too small for linear forward steps; "
      "every step from a distribution in which it has positive probability runs in log "
      "space (about 20x slower) [augur.registry.301]";
  EXPECT_THAT(lines, ::testing::Contains(warning));
  EXPECT_EQ(std::count_if(lines.begin(), lines.end(),
                          [](const std::string& line) {
                            return line.find("augur.registry.301") != std::string::npos;
                          }),
            1);
}

// A bad file never replaces a good model: the old version keeps serving and the entry says why.
TEST(RegistryCatalog, BadReplacementKeepsTheLoadedVersion) {
  TempDir dir;
  write_file(dir / "m.json", signature_model("m", 1));
  copy_file(so_path("tp_versioned_v1"), dir / "p.so");
  ModelRegistry registry(dir.path(), no_watch());
  registry.start();
  auto session = registry.snapshot()->find("m")->create_session();

  write_file(dir / "m.json", R"({"format": "augur.behavior/1")");
  copy_file(so_path("tp_bad_major"), dir / "p.so");
  auto snapshot = registry.rescan();
  for (const char* file : {"m.json", "p.so"}) {
    const auto* entry = entry_for(*snapshot, file);
    ASSERT_NE(entry, nullptr);
    EXPECT_EQ(entry->status, ModelStatus::loaded) << file;
    EXPECT_FALSE(entry->last_error.empty()) << file;
  }
  EXPECT_EQ(snapshot->find("m")->entry().version, "1");
  EXPECT_EQ(snapshot->find("versioned")->entry().version, "1");
  EXPECT_THAT(entry_for(*snapshot, "p.so")->last_error, HasSubstr("[augur.plugin.106]"));
  EXPECT_NEAR(session->observe(0).log_p, std::log(0.5), 1e-12);
  // Both rejected edits are errors, though both files still serve their loaded version.
  EXPECT_EQ(snapshot->models.size(), 2u);
  EXPECT_EQ(snapshot->num_errors(), 2u);

  // A good file clears the error.
  write_file(dir / "m.json", signature_model("m", 4));
  snapshot = registry.rescan();
  EXPECT_EQ(snapshot->find("m")->entry().version, "4");
  EXPECT_TRUE(entry_for(*snapshot, "m.json")->last_error.empty());
  EXPECT_EQ(snapshot->num_errors(), 1u);  // p.so's rejected edit
}

// The catalogue lists name, version, source, kind, N, M, T_i, encoder, status and load time.
TEST(RegistryCatalog, EntriesDescribeEachModel) {
  TempDir dir;
  write_file(dir / "m.json", signature_model("m", 1));
  copy_file(example_so("square_cdhmm"), dir / "cd.so");
  write_file(dir / "notes.txt", "ignored");
  write_file(dir / ".hidden.json", "ignored");
  const auto before = std::chrono::system_clock::now();
  ModelRegistry registry(dir.path(), no_watch());
  registry.start();
  const auto snapshot = registry.snapshot();
  ASSERT_EQ(snapshot->entries.size(), 2u);
  const auto& cd = *entry_for(*snapshot, "cd.so");
  EXPECT_EQ(cd.name, "square_cdhmm");
  EXPECT_EQ(cd.kind, registry::ModelKind::plugin);
  EXPECT_STREQ(registry::to_string(cd.kind), "so");
  EXPECT_EQ(cd.encoder, "raw");
  EXPECT_EQ(cd.num_states, 2);
  EXPECT_EQ(cd.num_symbols, 12);
  EXPECT_EQ(cd.expected_length, 4.0);
  const auto& m = *entry_for(*snapshot, "m.json");
  EXPECT_EQ(m.name, "m");
  EXPECT_EQ(m.version, "1");
  EXPECT_EQ(m.source_file, dir / "m.json");
  EXPECT_STREQ(registry::to_string(m.kind), "json");
  EXPECT_STREQ(registry::to_string(m.status), "loaded");
  EXPECT_EQ(m.num_states, 1);
  EXPECT_EQ(m.num_symbols, 4);
  EXPECT_EQ(m.threshold, 0.5);
  EXPECT_EQ(m.encoder, R"({"alphabet_size":4,"channel":"test","name":"external"})");
  EXPECT_GE(m.load_time, before);
  EXPECT_EQ(snapshot->encoder_keys().size(), 2u);
  EXPECT_EQ(snapshot->with_encoder("raw").size(), 1u);
}

// A density model file (tests/data/models/valid/square_corners.json) loads with its normaliser
// computed; its sessions take feature vectors only, score them as core's DensityForwardFilter
// does, and a bad vector changes nothing.
TEST(RegistryCatalog, DensityModelsAreServedAndTakeFeatureVectorsOnly) {
  TempDir dir;
  copy_file(std::string(AUGUR_TEST_DATA_DIR) + "/models/valid/square_corners.json",
            dir / "corners.json");
  ModelRegistry registry(dir.path(), no_watch());
  registry.start();
  const auto snapshot = registry.snapshot();
  ASSERT_EQ(snapshot->models.size(), 1u) << snapshot->entries.front().last_error;
  const auto& model = snapshot->models.front();
  EXPECT_TRUE(model->consumes_features());
  EXPECT_FALSE(model->consumes_raw_samples());
  EXPECT_EQ(model->behavior_model(), nullptr);
  ASSERT_NE(model->density_model(), nullptr);
  EXPECT_FALSE(model->density_model()->normalizer.empty());
  EXPECT_EQ(model->entry().num_states, 2);
  EXPECT_EQ(model->entry().num_symbols, 0);
  EXPECT_EQ(model->entry().encoder, model->density_model()->encoder.key());

  auto session = model->create_session();
  EXPECT_THROW(session->observe(0), std::logic_error);
  const double bad[2] = {90.0, NAN};
  EXPECT_THROW(session->observe_features(bad, 2), std::invalid_argument);
  EXPECT_THROW(session->observe_features(bad, 1), std::invalid_argument);
  EXPECT_EQ(session->current().length, 0u);
  DensityForwardFilter filter(model->density_model()->hmm);
  for (const Eigen::Vector2d& f : {Eigen::Vector2d(88.0, 0.0), Eigen::Vector2d(-91.0, 0.05)}) {
    const registry::Score& score = session->observe_features(f.data(), 2);
    EXPECT_EQ(score.log_p, filter.observe(f));
    EXPECT_EQ(score.symbol, -1);
    EXPECT_GT(score.likelihood, 0.0);
    EXPECT_LE(score.likelihood, 1.0);
  }
  // A symbol model's session refuses feature vectors.
  write_file(dir / "m.json", signature_model("m", 1));
  const auto both = registry.rescan();
  ASSERT_EQ(both->models.size(), 2u);
  EXPECT_THROW(both->find("m")->create_session()->observe_features(bad, 2), std::logic_error);
}

// A missing models directory is reported, not crashed on.
TEST(RegistryCatalog, MissingDirectoryThrows) {
  try {
    ModelRegistry registry("/nonexistent/augur-models", no_watch());
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "/nonexistent/augur-models: directory: the models directory is not a readable "
                 "directory: No such file "
                 "or directory [augur.registry.101]");
  }
}

// Subscribers see every published snapshot in order; unsubscribe stops them.
TEST(RegistryCatalog, SubscribersSeeEachChange) {
  TempDir dir;
  ModelRegistry registry(dir.path(), no_watch());
  std::vector<std::uint64_t> revisions;
  const auto id =
      registry.subscribe([&](const registry::Snapshot& s) { revisions.push_back(s->revision); });
  registry.start();
  write_file(dir / "m.json", signature_model("m", 1));
  registry.rescan();
  registry.rescan();  // nothing changed: no publication
  registry.unsubscribe(id);
  std::filesystem::remove(dir / "m.json");
  registry.rescan();
  EXPECT_THAT(revisions, ::testing::ElementsAre(1u, 2u));
  EXPECT_EQ(registry.snapshot()->revision, 3u);
}

/// A 3-state model over 4 symbols with zeros in A and B: only state 1 emits 3, and it never
/// leaves state 1, which cannot emit 2; so a 2 after a 3 is impossible.
std::string sparse_model(const std::string& name) {
  nlohmann::json model = {
      {"format", "augur.behavior/1"},
      {"name", name},
      {"version", "1"},
      {"description", "sparse model"},
      {"encoder", {{"name", "external"}, {"channel", "test"}, {"alphabet_size", 4}}},
      {"hmm",
       {{"pi", {0.5, 0.3, 0.2}},
        {"A", {{0.7, 0.3, 0.0}, {0.0, 1.0, 0.0}, {0.2, 0.0, 0.8}}},
        {"B", {{0.5, 0.3, 0.2, 0.0}, {0.1, 0.6, 0.0, 0.3}, {0.4, 0.3, 0.3, 0.0}}}}},
      {"expected_length", 5},
      {"threshold", 0.5}};
  return model.dump(1);
}

// A session that forms its prediction on demand gives, entry by entry and whole, bit for bit
// the prediction an every-event session puts in its score, at every step, through an impossible
// symbol and a reset, and leaves the score's own copy empty; a plugin keeps forming it.
TEST(RegistrySession, OnDemandPredictionIsTheEveryEventPredictionBitForBit) {
  TempDir dir;
  write_file(dir / "m.json", sparse_model("m"));
  copy_file(so_path("tp_versioned_v1"), dir / "p.so");
  ModelRegistry registry(dir.path(), no_watch());
  registry.start();
  for (const char* name : {"m", "versioned"}) {
    const auto model = registry.snapshot()->find(name);
    ASSERT_NE(model, nullptr) << name;
    auto every_event = model->create_session();
    auto on_demand = model->create_session();
    on_demand->set_prediction(registry::Prediction::on_demand);
    const bool plugin = model->kind() == registry::ModelKind::plugin;
    std::vector<double> whole;
    const auto expect_same = [&](const std::string& when) {
      const std::vector<double>& expected = every_event->current().next_symbol;
      ASSERT_EQ(expected.size(), 4u) << name << " " << when;
      EXPECT_EQ(on_demand->current().next_symbol.empty(), !plugin) << name << " " << when;
      on_demand->predict_next_symbol(whole);
      EXPECT_EQ(whole, expected) << name << " " << when;  // exact, element by element
      every_event->predict_next_symbol(whole);
      EXPECT_EQ(whole, expected) << name << " " << when;
      for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(on_demand->next_symbol_probability(k), expected[static_cast<std::size_t>(k)])
            << name << " " << when << " k " << k;
      }
      EXPECT_EQ(on_demand->next_symbol_probability(-1), 0.0);
      EXPECT_EQ(on_demand->next_symbol_probability(4), 0.0);
    };
    expect_same("before any symbol");
    // Under "m" the 2 at t = 9 is impossible (after the 3 at t = 6): steps past log P = -inf.
    const std::vector<int> symbols = {0, 1, 0, 2, 1, 3, 1, 0, 2, 2, 1};
    for (std::size_t t = 0; t < symbols.size(); ++t) {
      EXPECT_EQ(on_demand->observe(symbols[t]).log_p, every_event->observe(symbols[t]).log_p);
      expect_same("t " + std::to_string(t + 1));
    }
    if (!plugin) {
      EXPECT_EQ(every_event->current().log_p, -std::numeric_limits<double>::infinity());
    }
    every_event->reset();
    on_demand->reset();
    expect_same("after reset");
    EXPECT_EQ(on_demand->observe(1).log_p, every_event->observe(1).log_p);
    expect_same("after reset and one symbol");
  }
}

}  // namespace
}  // namespace augur::test
