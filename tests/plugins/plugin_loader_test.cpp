// plugin_loader_test.cpp: real dlopen of good and defective .so plugins, exported-plugin equality
// (discrete and density models), ABI 1.0 and 1.1 plugins, the CD-HMM example.
#include <dlfcn.h>

#include <cstring>
#include <iostream>
#include <random>

#include "augur/core/recognizer.hpp"
#include "augur/plugin.h"
#include "augur/plugin_export/export.hpp"
#include "plugin_test_support.hpp"

namespace augur::test {
namespace {

using registry::load_model_file;
using ::testing::HasSubstr;

/// The message load_model_file() throws for `path`, or "" when it loads.
std::string load_error(const std::string& path) {
  try {
    load_model_file(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

/// A copy of a built test plugin under a name of our choosing, so messages name a known file.
std::string staged(const TempDir& dir, const std::string& variant) {
  const std::string path = dir / (variant + ".so");
  copy_file(so_path(variant), path);
  return path;
}

// A good plugin loads, reports its metadata and scores through its own callbacks.
TEST(PluginLoader, LoadsGoodPluginAndScoresThroughIt) {
  auto model = load_model_file(so_path("tp_versioned_v1"));
  EXPECT_EQ(model->name(), "versioned");
  EXPECT_EQ(model->entry().version, "1");
  EXPECT_EQ(model->kind(), registry::ModelKind::plugin);
  EXPECT_EQ(model->num_symbols(), 4);
  EXPECT_EQ(model->entry().encoder, R"({"alphabet_size":4,"channel":"test","name":"external"})");
  EXPECT_FALSE(model->consumes_raw_samples());
  EXPECT_EQ(model->behavior_model(), nullptr);
  auto session = model->create_session();
  EXPECT_EQ(session->observe(1).log_p, -1.0);
  const auto& score = session->observe(2);
  EXPECT_EQ(score.log_p, -2.0);
  EXPECT_EQ(score.length, 2u);
  EXPECT_EQ(score.symbol, 2);
  EXPECT_TRUE(score.occurring);  // L = 1 >= threshold 0.5
  EXPECT_THAT(score.next_symbol, ::testing::ElementsAre(0.25, 0.25, 0.25, 0.25));
  EXPECT_THROW(session->observe(4), std::out_of_range);
  EXPECT_THROW(session->observe_sample({0, 0, 0, 1, 0}), std::logic_error);
  session->reset();
  EXPECT_EQ(session->observe(0).log_p, -1.0);
}

// A text file named .so is rejected by dlopen, and the message names the user's file, not the
// private copy.
TEST(PluginLoader, RejectsTextFileNamedSo) {
  TempDir dir;
  write_file(dir / "text.so", "this is not a shared library\n");
  const std::string message = load_error(dir / "text.so");
  EXPECT_THAT(message, HasSubstr(dir / "text.so: dlopen: not a loadable shared library: "));
  EXPECT_THAT(message, HasSubstr("[augur.plugin.103]"));
  EXPECT_THAT(message, ::testing::Not(HasSubstr("augur-plugins-")));
}

// An empty .so is rejected the same way.
TEST(PluginLoader, RejectsEmptySo) {
  TempDir dir;
  write_file(dir / "empty.so", "");
  EXPECT_THAT(load_error(dir / "empty.so"), HasSubstr("[augur.plugin.103]"));
}

// A library without augur_behavior_plugin() is rejected, naming the entry point.
TEST(PluginLoader, RejectsMissingEntryPoint) {
  TempDir dir;
  EXPECT_EQ(load_error(staged(dir, "tp_no_entry")),
            dir /
                "tp_no_entry.so: dlsym: no entry point augur_behavior_plugin(); is it declared "
                "extern \"C\" "
                "AUGUR_PLUGIN_EXPORT? [augur.plugin.104]");
}

// A plugin built for another major ABI is rejected before anything else is read.
TEST(PluginLoader, RejectsWrongMajorAbi) {
  TempDir dir;
  EXPECT_EQ(load_error(staged(dir, "tp_bad_major")),
            dir /
                "tp_bad_major.so: descriptor.abi_major: plugin ABI 2.0 is not supported; this host "
                "supports ABI "
                "1.x (up to 1.1); rebuild the plugin against this plugin.h [augur.plugin.106]");
}

// A descriptor shorter than ABI 1.0's required fields is rejected.
TEST(PluginLoader, RejectsTooSmallStructSize) {
  TempDir dir;
  EXPECT_EQ(
      load_error(staged(dir, "tp_small_struct")),
      dir / ("tp_small_struct.so: descriptor.struct_size: struct_size is 16, expected at least " +
             std::to_string(AUGUR_PLUGIN_DESCRIPTOR_MIN_SIZE_V1) +
             " for ABI 1.x [augur.plugin.107]"));
}

// A NULL required callback is named in the message.
TEST(PluginLoader, RejectsNullRequiredCallback) {
  TempDir dir;
  EXPECT_EQ(
      load_error(staged(dir, "tp_null_observe")),
      dir /
          "tp_null_observe.so: descriptor.observe_symbol: required callback observe_symbol is NULL "
          "[augur.plugin.108]");
}

// HMM parameters whose M differs from the descriptor's are rejected.
TEST(PluginLoader, RejectsMismatchedHmmDimensions) {
  TempDir dir;
  EXPECT_EQ(load_error(staged(dir, "tp_bad_dims")),
            dir /
                "tp_bad_dims.so: descriptor.hmm.num_symbols: HMM has 5 symbols but the descriptor "
                "declares "
                "num_symbols = 4 [augur.plugin.112]");
}

// num_symbols must equal the encoder's alphabet.
TEST(PluginLoader, RejectsMNotMatchingEncoder) {
  TempDir dir;
  EXPECT_EQ(
      load_error(staged(dir, "tp_bad_m")),
      dir /
          "tp_bad_m.so: descriptor.num_symbols: num_symbols is 5 but encoder "
          R"({"alphabet_size":4,"channel":"test","name":"external"} has 4 symbols [augur.plugin.111])");
}

// A plugin's HMM parameters become a BehaviorModel (with a normaliser) the host can score itself.
TEST(PluginLoader, ExposesHmmParametersForTheHostRecognizer) {
  auto model = load_model_file(so_path("tp_with_hmm"));
  ASSERT_NE(model->behavior_model(), nullptr);
  EXPECT_EQ(model->entry().num_states, 2);
  EXPECT_EQ(model->behavior_model()->hmm.B()(1, 0), 0.7);
  EXPECT_EQ(model->behavior_model()->normalizer.size(), 8u);  // ceil(2 T), T = 4
}

// A plugin's own normaliser is checked against its HMM, as a model file's is: a true one is
// kept as given, one that claims more than any sequence reaches is refused.
TEST(PluginLoader, PluginNormaliserIsCheckedAgainstItsHmm) {
  auto model = load_model_file(so_path("tp_good_normalizer"));
  ASSERT_NE(model->behavior_model(), nullptr);
  ASSERT_EQ(model->behavior_model()->normalizer.size(), 1u);  // the plugin's, not recomputed
  EXPECT_EQ(model->behavior_model()->normalizer[0].log_upper, -0.7444404749474959);

  TempDir dir;
  EXPECT_EQ(load_error(staged(dir, "tp_bad_normalizer")),
            dir /
                "tp_bad_normalizer.so: descriptor.hmm.normalizer[0]: t = 1: log_lower "
                "-0.1053605157 is above what any sequence can reach (-0.7444404749) "
                "(augur.model.402) [augur.plugin.113]");
}

// Every session and every library is released: nothing stays mapped once the last owner goes.
TEST(PluginLoader, LibraryIsClosedAfterLastSession) {
  const std::size_t before = registry::open_plugin_libraries();
  std::unique_ptr<registry::ScoringSession> session;
  {
    auto model = load_model_file(so_path("tp_versioned_v2"));
    EXPECT_EQ(registry::open_plugin_libraries(), before + 1);
    session = model->create_session();
  }
  EXPECT_EQ(registry::open_plugin_libraries(), before + 1);  // the session keeps it mapped
  EXPECT_EQ(session->observe(0).log_p, -2.0);
  session.reset();
  EXPECT_EQ(registry::open_plugin_libraries(), before);
}

/// Scores `sequence` with `a` and `b` and expects bit-identical results at every step.
void expect_identical(const registry::Model& a, const registry::Model& b,
                      const std::vector<int>& sequence) {
  auto sa = a.create_session();
  auto sb = b.create_session();
  EXPECT_EQ(sa->current().next_symbol, sb->current().next_symbol);
  for (std::size_t t = 0; t < sequence.size(); ++t) {
    const auto& x = sa->observe(sequence[t]);
    const auto& y = sb->observe(sequence[t]);
    ASSERT_EQ(x.log_p, y.log_p) << "t = " << t + 1;  // EXPECT_EQ on doubles: exact, -inf == -inf
    ASSERT_EQ(x.likelihood, y.likelihood) << "t = " << t + 1;
    ASSERT_EQ(x.likelihood_exact, y.likelihood_exact) << "t = " << t + 1;
    ASSERT_EQ(x.fraction, y.fraction);
    ASSERT_EQ(x.occurring, y.occurring);
    ASSERT_EQ(x.next_symbol, y.next_symbol) << "t = " << t + 1;
  }
}

class ExportedPlugin : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

// The exported .so gives exactly the JSON model's log P, L, fraction and prediction, step by step,
// past the end of the normaliser table and through impossible observations.
TEST_P(ExportedPlugin, MatchesJsonModelBitForBit) {
  const auto& [json_path, so] = GetParam();
  auto json = load_model_file(json_path);
  auto plugin = load_model_file(so);
  ASSERT_EQ(json->name(), plugin->name());
  EXPECT_EQ(json->entry().encoder, plugin->entry().encoder);
  EXPECT_EQ(json->entry().num_states, plugin->entry().num_states);
  ASSERT_NE(plugin->behavior_model(), nullptr);
  const auto& nj = json->behavior_model()->normalizer;
  const auto& np = plugin->behavior_model()->normalizer;
  ASSERT_EQ(nj.size(), np.size());
  for (std::size_t t = 0; t < nj.size(); ++t) {
    EXPECT_EQ(nj[t].log_upper, np[t].log_upper);
    EXPECT_EQ(nj[t].log_lower, np[t].log_lower);
  }
  std::mt19937_64 rng(20261214);
  const int m = json->num_symbols();
  for (int k = 0; k < 200; ++k) {
    std::vector<int> sequence(1 + rng() % 60);
    for (int& s : sequence) s = static_cast<int>(rng() % static_cast<unsigned>(m));
    expect_identical(*json, *plugin, sequence);
    if (HasFatalFailure()) return;
  }
  std::vector<int> long_sequence(5000);
  for (int& s : long_sequence) s = static_cast<int>(rng() % static_cast<unsigned>(m));
  expect_identical(*json, *plugin, long_sequence);  // many ScaleAccumulator flushes
}

INSTANTIATE_TEST_SUITE_P(
    Models, ExportedPlugin,
    ::testing::Values(std::make_pair(std::string(AUGUR_EXAMPLE_JSON_DIR) + "/zigzag_demo.json",
                                     example_so("zigzag_demo")),
                      std::make_pair(plugin_data("sparse_export.json"), so_path("sparse_export")),
                      std::make_pair(plugin_data("rand_export.json"), so_path("rand_export")),
                      std::make_pair(plugin_data("tiny_transition_export.json"),
                                     so_path("tiny_transition_export"))),
    [](const auto& info) { return std::filesystem::path(info.param.second).stem().string(); });

// A plugin that exports its HMM can be scored by the host's own RecognizerSet, with the same
// log P and L as the plugin's own sessions (and as the JSON model it came from).
TEST(ExportedPluginHost, RecognizerSetOnExportedHmmMatchesPluginSession) {
  auto plugin = load_model_file(so_path("rand_export"));
  ASSERT_NE(plugin->behavior_model(), nullptr);
  RecognizerSet set({plugin->behavior_model()});
  auto session = plugin->create_session();
  std::mt19937_64 rng(99);
  for (int t = 0; t < 40; ++t) {
    const int symbol = static_cast<int>(rng() % 6);
    set.observe(symbol);
    const auto& score = session->observe(symbol);
    ASSERT_EQ(set.scores()[0].log_p, score.log_p) << "t = " << t + 1;
    ASSERT_EQ(set.scores()[0].likelihood, score.likelihood) << "t = " << t + 1;
    ASSERT_EQ(set.scores()[0].occurring, score.occurring);
  }
}

// The sparse model's reference sequences include impossible ones: both give -inf, never NaN.
TEST(ExportedPluginReference, ImpossibleSequencesGiveMinusInfinity) {
  auto plugin = load_model_file(so_path("sparse_export"));
  auto session = plugin->create_session();
  // sparse_n5_m4 has structural zeros; find a symbol run the model cannot emit by brute force.
  bool saw_impossible = false;
  for (int a = 0; a < 4 && !saw_impossible; ++a) {
    for (int b = 0; b < 4 && !saw_impossible; ++b) {
      for (int c = 0; c < 4 && !saw_impossible; ++c) {
        session->reset();
        session->observe(a);
        session->observe(b);
        const auto& s = session->observe(c);
        EXPECT_FALSE(std::isnan(s.log_p));
        if (std::isinf(s.log_p)) {
          saw_impossible = true;
          EXPECT_EQ(s.likelihood, 0.0);
          EXPECT_THAT(s.next_symbol, ::testing::Each(0.0));
        }
      }
    }
  }
  EXPECT_TRUE(saw_impossible);
}

// Exporting a model without its normaliser is refused with a clear message.
TEST(PluginExport, RequiresNormalizer) {
  const BehaviorModel model = load_behavior_model(plugin_data("rand_export.json"));
  try {
    plugin_export::generate_plugin_project(model);
    FAIL() << "expected augur::Error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "rand_export: /normalizer: the model has no normaliser; compute it first "
                 "(augur::with_normalizer) "
                 "[augur.plugin.401]");
  }
}

// The generated project is self-contained: only plugin.h and the C library, and a
// find_package(Augur) build.
TEST(PluginExport, GeneratesSelfContainedProject) {
  const auto project = plugin_export::generate_plugin_project(
      with_normalizer(load_behavior_model(plugin_data("rand_export.json"))));
  EXPECT_EQ(project.source_name, "rand_export_plugin.c");
  EXPECT_THAT(project.source, HasSubstr("#include \"augur/plugin.h\""));
  EXPECT_THAT(project.source, ::testing::Not(HasSubstr("#include <augur/core")));
  EXPECT_THAT(project.cmake_lists, HasSubstr("find_package(Augur 0.1 REQUIRED)"));
  EXPECT_THAT(project.cmake_lists,
              HasSubstr("augur_add_behavior_plugin(rand_export SOURCES rand_export_plugin.c)"));
}

// ---------------------------------------------------------------------------------------------
// ABI 1.1: plugins of feature vectors

/// A plugin's own descriptor, by a dlopen of our own (not the registry's private copy), for the
/// callbacks and fields the host does not expose.
class RawPlugin {
 public:
  explicit RawPlugin(const std::string& path)
      : handle_(dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL)) {
    if (handle_ == nullptr) throw std::runtime_error(dlerror());
    void* entry = dlsym(handle_, AUGUR_PLUGIN_ENTRY_POINT);
    if (entry == nullptr) throw std::runtime_error("no entry point in " + path);
    augur_plugin_entry_fn entry_fn;
    std::memcpy(&entry_fn, &entry, sizeof entry_fn);
    descriptor_ = entry_fn();
  }
  ~RawPlugin() { dlclose(handle_); }
  RawPlugin(const RawPlugin&) = delete;
  RawPlugin& operator=(const RawPlugin&) = delete;
  const augur_plugin_descriptor& descriptor() const { return *descriptor_; }

 private:
  void* handle_;
  const augur_plugin_descriptor* descriptor_ = nullptr;
};

// A plugin built against ABI 1.0's header (tests/plugins/abi_1_0) loads and scores on this host:
// its zero-filled 1.1 fields are "absent".
TEST(PluginAbi, OldAbi10PluginStillLoads) {
  {
    const RawPlugin raw(so_path("tp_abi_1_0"));
    EXPECT_EQ(raw.descriptor().abi_minor, 0u);  // really built as a 1.0 plugin
    EXPECT_EQ(raw.descriptor().struct_size, AUGUR_PLUGIN_DESCRIPTOR_SIZE_V1);
    EXPECT_EQ(raw.descriptor().observe_features, nullptr);
    EXPECT_EQ(raw.descriptor().feature_dimension, 0u);
  }
  auto model = load_model_file(so_path("tp_abi_1_0"));
  EXPECT_EQ(model->name(), "old_abi");
  EXPECT_FALSE(model->consumes_features());
  EXPECT_EQ(model->density_model(), nullptr);
  auto session = model->create_session();
  EXPECT_EQ(session->observe(3).log_p, -1.0);
  EXPECT_EQ(session->observe(0).log_p, -2.0);
  const double features[2] = {0.0, 0.0};
  EXPECT_THROW(session->observe_features(features, 2), std::logic_error);
}

// A plugin of feature vectors is a model that consumes features: the host feeds it vectors
// (checked first, as a density model file's session does) and refuses symbols and samples.
TEST(PluginAbi, FeaturePluginConsumesFeatureVectors) {
  auto model = load_model_file(so_path("tp_features"));
  EXPECT_EQ(model->name(), "features");
  EXPECT_TRUE(model->consumes_features());
  EXPECT_FALSE(model->consumes_raw_samples());
  EXPECT_EQ(model->num_symbols(), 0);
  EXPECT_EQ(model->behavior_model(), nullptr);
  EXPECT_EQ(model->density_model(), nullptr);
  ASSERT_TRUE(model->encoder().has_value());
  EXPECT_TRUE(model->encoder()->feature_based());
  EXPECT_EQ(model->entry().encoder, model->encoder()->key());
  auto session = model->create_session();
  EXPECT_TRUE(session->current().next_symbol.empty());
  EXPECT_THROW(session->observe(0), std::logic_error);
  EXPECT_THROW(session->observe_sample({0, 0, 0, 1, 0}), std::logic_error);
  const double nan_feature[2] = {1.0, NAN};
  const double infinite[2] = {INFINITY, 1.0};
  EXPECT_THROW(session->observe_features(nan_feature, 2), std::invalid_argument);
  EXPECT_THROW(session->observe_features(infinite, 2), std::invalid_argument);
  EXPECT_THROW(session->observe_features(nan_feature, 3), std::invalid_argument);
  EXPECT_EQ(session->current().length, 0u);  // nothing changed
  double expected = 0.0;
  for (const auto& f : {std::array<double, 2>{3.0, -1.0}, std::array<double, 2>{0.5, 2.0}}) {
    expected -= 0.5 * (f[0] * f[0] + f[1] * f[1]) * 1.0;
    const auto& score = session->observe_features(f.data(), 2);
    EXPECT_EQ(score.log_p, expected);
    EXPECT_EQ(score.symbol, -1);  // AUGUR_PLUGIN_NO_SYMBOL; augurd publishes 4294967295
    EXPECT_TRUE(score.occurring);
    EXPECT_TRUE(score.next_symbol.empty());
  }
  EXPECT_EQ(session->current().length, 2u);
  session->reset();
  EXPECT_EQ(session->current().length, 0u);
}

// The descriptor rules of ABI 1.1, one defective plugin each.
TEST(PluginAbi, RejectsBrokenFeatureDescriptors) {
  TempDir dir;
  const std::string features_encoder =
      R"({"features":["turn_deg","log_leg_ratio"],"min_speed":0.08,"min_turn_deg":30.0,)"
      R"("name":"track_features","settle_time":0.5,"settle_tolerance_deg":8.0})";
  EXPECT_EQ(load_error(staged(dir, "tp_features_null_observe")),
            dir /
                "tp_features_null_observe.so: descriptor.observe_features: required callback "
                "observe_features is NULL [augur.plugin.108]");
  EXPECT_EQ(load_error(staged(dir, "tp_features_bad_dim")),
            dir / ("tp_features_bad_dim.so: descriptor.feature_dimension: feature_dimension is 3 "
                   "but encoder " +
                   features_encoder + " measures 2 features [augur.plugin.114]"));
  EXPECT_EQ(load_error(staged(dir, "tp_features_with_m")),
            dir /
                "tp_features_with_m.so: descriptor.num_symbols: num_symbols is 4, expected 0 for "
                "a plugin of feature vectors (feature_dimension = 2) [augur.plugin.109]");
  EXPECT_EQ(load_error(staged(dir, "tp_features_with_hmm")),
            dir /
                "tp_features_with_hmm.so: descriptor.hmm: a plugin of feature vectors cannot "
                "export a discrete HMM; use density_hmm [augur.plugin.112]");
  EXPECT_EQ(load_error(staged(dir, "tp_observe_features_only")),
            dir /
                "tp_observe_features_only.so: descriptor.feature_dimension: observe_features is "
                "set but feature_dimension is 0; give D, the length of the feature vectors "
                "[augur.plugin.114]");
  EXPECT_EQ(load_error(staged(dir, "tp_density_bad_dims")),
            dir /
                "tp_density_bad_dims.so: descriptor.density_hmm.num_dimensions: density HMM has "
                "3 dimensions but the descriptor declares feature_dimension = 2 "
                "[augur.plugin.112]");
  EXPECT_THAT(load_error(staged(dir, "tp_density_bad_weights")),
              ::testing::StartsWith(dir / "tp_density_bad_weights.so: "
                                          "descriptor.density_hmm/emissions/0/weights: "));
  EXPECT_THAT(load_error(staged(dir, "tp_density_bad_weights")),
              HasSubstr("(augur.model.204) [augur.plugin.112]"));
}

// A plugin's density HMM becomes a DensityBehaviorModel the host can score itself, with a
// normaliser: computed by the host when the plugin gives none, else the plugin's, checked
// against the HMM as a density model file's is.
TEST(PluginAbi, DensityHmmIsExposedAndItsNormaliserChecked) {
  auto model = load_model_file(so_path("tp_density"));
  ASSERT_NE(model->density_model(), nullptr);
  EXPECT_TRUE(model->consumes_features());
  EXPECT_EQ(model->entry().num_states, 1);
  const DensityHmm& hmm = model->density_model()->hmm;
  EXPECT_EQ(hmm.num_dimensions(), 2);
  EXPECT_EQ(hmm.emissions()[0].variances(0, 1), 1.0);
  const auto& computed = model->density_model()->normalizer;
  ASSERT_EQ(computed.size(), 8u);  // ceil(2 T), T = 4
  // One standard normal in two features: max_o p(o) = 1 / (2 pi), each step alike.
  EXPECT_NEAR(computed[0].log_upper, -std::log(2.0 * M_PI), 1e-9);
  EXPECT_NEAR(computed[7].log_lower, -8.0 * std::log(2.0 * M_PI), 1e-8);

  auto normalized = load_model_file(so_path("tp_density_good_normalizer"));
  ASSERT_EQ(normalized->density_model()->normalizer.size(), 1u);  // the plugin's, kept
  EXPECT_EQ(normalized->density_model()->normalizer[0].log_upper, -1.8378770664093453);

  TempDir dir;
  const std::string message = load_error(staged(dir, "tp_density_bad_normalizer"));
  EXPECT_THAT(message, ::testing::StartsWith(dir / "tp_density_bad_normalizer.so: "
                                                   "descriptor.density_hmm.normalizer[0]: "));
  EXPECT_THAT(message, HasSubstr("(augur.model.402) [augur.plugin.113]"));
}

/// Random feature sequences for `hmm`: draws from the model, the same pushed far from every mean
/// (some 30 to 10^4 standard deviations: log-space steps), uniform noise over a wide box, and
/// now and then a value so far out that every state's log-density overflows (impossible).
std::vector<FeatureSequence> feature_sequences(const DensityHmm& hmm, std::uint64_t seed,
                                               int count) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const int d = hmm.num_dimensions();
  std::vector<FeatureSequence> sequences;
  for (int k = 0; k < count; ++k) {
    const int length = 1 + static_cast<int>(rng() % 40);
    FeatureSequence o =
        sample(hmm, 1, length, seed * 1000 + static_cast<std::uint64_t>(k))[0].observations;
    for (int t = 0; t < length; ++t) {
      const double u = uniform(rng);
      for (int f = 0; f < d; ++f) {
        const double scale = std::sqrt(hmm.emissions()[0].variances(0, f));
        if (u < 0.15) {
          o(t, f) +=
              (uniform(rng) < 0.5 ? -1.0 : 1.0) * scale * std::pow(10.0, 1.5 + 2.5 * uniform(rng));
        } else if (u < 0.3) {
          o(t, f) = (2.0 * uniform(rng) - 1.0) * 200.0;
        } else if (u < 0.31) {
          o(t, f) = 1e300;
        }
      }
    }
    sequences.push_back(std::move(o));
  }
  return sequences;
}

/// Whether core's forward step on `observation` must run in log space (DensityForwardFilter::add:
/// a state's density below 1e-280 of the best one's rules out the linear step).
bool forces_log_step(const DensityHmm& hmm, const double* observation) {
  std::vector<double> log_b(static_cast<std::size_t>(hmm.num_states()));
  hmm.log_densities(observation, log_b.data());
  const double best = *std::max_element(log_b.begin(), log_b.end());
  if (best == -INFINITY) return false;
  for (double value : log_b) {
    if (value > -INFINITY && value - best < std::log(1e-280)) return true;
  }
  return false;
}

struct StepCounts {
  int steps = 0;
  int log_steps = 0;
  int impossible = 0;
};

/// Feeds `o` to the JSON model's session, the plugin's registry session, the plugin's own
/// callback (with the state distribution) and core's DensityForwardFilter, and expects the same
/// bits from all of them at every step.
void expect_identical_features(const registry::Model& json, const registry::Model& plugin,
                               const RawPlugin& raw, const FeatureSequence& o, StepCounts& counts) {
  const DensityHmm& hmm = json.density_model()->hmm;
  const auto d = static_cast<std::uint32_t>(hmm.num_dimensions());
  auto sj = json.create_session();
  auto sp = plugin.create_session();
  const augur_plugin_descriptor& rd = raw.descriptor();
  augur_plugin_session* rs = rd.create_session();
  ASSERT_NE(rs, nullptr);
  DensityForwardFilter filter(hmm);
  std::vector<double> next(static_cast<std::size_t>(hmm.num_states()));
  for (Eigen::Index t = 0; t < o.rows(); ++t) {
    const double* row = o.row(t).data();
    const auto& x = sj->observe_features(row, d);
    const auto& y = sp->observe_features(row, d);
    augur_plugin_score z{};
    ASSERT_EQ(
        rd.observe_features(rs, row, d, &z, next.data(), static_cast<std::uint32_t>(next.size())),
        AUGUR_PLUGIN_OK);
    filter.add(row);
    ++counts.steps;
    counts.log_steps += forces_log_step(hmm, row) ? 1 : 0;
    counts.impossible += std::isinf(x.log_p) ? 1 : 0;
    ASSERT_EQ(x.log_p, y.log_p) << "t = " << t + 1;  // exact, -inf == -inf
    ASSERT_EQ(x.log_p, z.log_p) << "t = " << t + 1;
    ASSERT_EQ(x.log_p, filter.log_likelihood()) << "t = " << t + 1;
    ASSERT_EQ(x.likelihood, y.likelihood) << "t = " << t + 1;
    ASSERT_EQ(x.likelihood, z.likelihood) << "t = " << t + 1;
    ASSERT_EQ(x.likelihood_exact, y.likelihood_exact) << "t = " << t + 1;
    ASSERT_EQ(x.likelihood_exact, z.likelihood_exact != 0) << "t = " << t + 1;
    ASSERT_EQ(x.fraction, y.fraction);
    ASSERT_EQ(x.fraction, z.fraction);
    ASSERT_EQ(x.occurring, y.occurring);
    ASSERT_EQ(x.length, y.length);
    ASSERT_EQ(x.symbol, y.symbol);
    ASSERT_EQ(z.symbol, AUGUR_PLUGIN_NO_SYMBOL);
    for (std::size_t j = 0; j < next.size(); ++j) {
      ASSERT_EQ(next[j], filter.state_probabilities()(static_cast<Eigen::Index>(j)))
          << "t = " << t + 1 << ", state " << j;
    }
  }
  rd.destroy_session(rs);
}

class ExportedDensityPlugin : public ::testing::TestWithParam<std::pair<std::string, std::string>> {
};

// An exported density plugin gives exactly the JSON model's log P, L and state distribution,
// step by step, through linear and log-space steps, impossible observations and past the end of
// the normaliser table.
TEST_P(ExportedDensityPlugin, MatchesJsonModelBitForBit) {
  const auto& [json_path, so] = GetParam();
  auto json = load_model_file(json_path);
  auto plugin = load_model_file(so);
  ASSERT_EQ(json->name(), plugin->name());
  EXPECT_EQ(json->entry().encoder, plugin->entry().encoder);
  EXPECT_EQ(json->entry().num_states, plugin->entry().num_states);
  EXPECT_TRUE(plugin->consumes_features());
  ASSERT_NE(json->density_model(), nullptr);
  ASSERT_NE(plugin->density_model(), nullptr);
  const auto& nj = json->density_model()->normalizer;
  const auto& np = plugin->density_model()->normalizer;
  ASSERT_EQ(nj.size(), np.size());
  for (std::size_t t = 0; t < nj.size(); ++t) {
    EXPECT_EQ(nj[t].log_upper, np[t].log_upper);
    EXPECT_EQ(nj[t].log_lower, np[t].log_lower);
    EXPECT_EQ(nj[t].exact, np[t].exact);
  }
  const RawPlugin raw(so);
  ASSERT_EQ(raw.descriptor().feature_dimension,
            static_cast<std::uint32_t>(json->density_model()->hmm.num_dimensions()));
  StepCounts counts;
  for (const FeatureSequence& o : feature_sequences(json->density_model()->hmm, 20261214, 300)) {
    expect_identical_features(*json, *plugin, raw, o, counts);
    if (HasFatalFailure()) return;
  }
  // One long sequence: far past the normaliser table (L grows by the model's bound per step).
  const FeatureSequence long_sequence =
      sample(json->density_model()->hmm, 1, 3000, 7)[0].observations;
  expect_identical_features(*json, *plugin, raw, long_sequence, counts);
  // The test is only as good as what it ran through.
  std::cout << "[ steps    ] " << counts.steps << " steps, " << counts.log_steps
            << " forced into log space, " << counts.impossible << " impossible\n";
  EXPECT_GT(counts.log_steps, 100) << "steps " << counts.steps;
  EXPECT_GT(counts.impossible, 0) << "steps " << counts.steps;
}

INSTANTIATE_TEST_SUITE_P(
    Models, ExportedDensityPlugin,
    ::testing::Values(
        std::make_pair(std::string(AUGUR_SOURCE_DIR) +
                           "/plugins/models/track_features/rectangle.json",
                       so_path("density_export_rectangle")),
        std::make_pair(plugin_data("density_extreme.json"), so_path("density_extreme_export")),
        std::make_pair(plugin_data("density_sparse.json"), so_path("density_sparse_export")),
        std::make_pair(plugin_data("density_mix.json"), so_path("density_mix_export"))),
    [](const auto& info) { return std::filesystem::path(info.param.second).stem().string(); });

// The alternating model's densities are some e^1080 apart: every step runs in log space, and
// log P is the closed form of its one possible path (0, 1, 0, ...).
TEST(ExportedDensityPluginReference, LogSpaceStepsMatchTheClosedForm) {
  auto plugin = load_model_file(so_path("density_extreme_export"));
  const DensityHmm& hmm = plugin->density_model()->hmm;
  auto session = plugin->create_session();
  const double zero[3] = {0.0, 0.0, 0.0};
  double expected = 0.0;
  for (int t = 0; t < 6; ++t) {
    expected += hmm.log_density(t % 2, zero);
    EXPECT_TRUE(forces_log_step(hmm, zero));
    const double log_p = session->observe_features(zero, 3).log_p;
    EXPECT_NEAR(log_p, expected, 1e-13 * std::abs(expected)) << "t = " << t + 1;
  }
}

// A host that scores the exported density HMM itself (DensityRecognizerSet) gets the plugin's
// own log P and L.
TEST(ExportedDensityPluginHost, DensityRecognizerSetMatchesPluginSession) {
  auto plugin = load_model_file(so_path("density_mix_export"));
  ASSERT_NE(plugin->density_model(), nullptr);
  DensityRecognizerSet set({plugin->density_model()});
  auto session = plugin->create_session();
  for (const FeatureSequence& o : feature_sequences(plugin->density_model()->hmm, 5, 20)) {
    set.reset();
    session->reset();
    for (Eigen::Index t = 0; t < o.rows(); ++t) {
      set.observe(o.row(t).transpose());
      const auto& score = session->observe_features(o.row(t).data(), 3);
      ASSERT_EQ(set.scores()[0].log_p, score.log_p) << "t = " << t + 1;
      ASSERT_EQ(set.scores()[0].likelihood, score.likelihood) << "t = " << t + 1;
      ASSERT_EQ(set.scores()[0].occurring, score.occurring);
    }
  }
}

// The exported observe_features refuses what it cannot score, and changes nothing then.
TEST(ExportedDensityPluginReference, RejectsBadVectorsAndLeavesTheSessionAsItWas) {
  const RawPlugin raw(so_path("density_export_rectangle"));
  const augur_plugin_descriptor& d = raw.descriptor();
  EXPECT_EQ(d.abi_minor, AUGUR_PLUGIN_ABI_MINOR);
  EXPECT_EQ(d.num_symbols, 0u);
  EXPECT_EQ(d.observe_symbol, nullptr);
  ASSERT_NE(d.density_hmm, nullptr);
  EXPECT_EQ(d.density_hmm->num_dimensions, 2u);
  augur_plugin_session* s = d.create_session();
  augur_plugin_score out{};
  double next[6];
  const double good[2] = {90.0, 0.0};
  const double nan_feature[2] = {90.0, NAN};
  const double infinite[2] = {-INFINITY, 0.0};
  EXPECT_EQ(d.observe_features(s, nan_feature, 2, &out, nullptr, 0), AUGUR_PLUGIN_E_SAMPLE);
  EXPECT_EQ(d.observe_features(s, infinite, 2, &out, nullptr, 0), AUGUR_PLUGIN_E_SAMPLE);
  EXPECT_EQ(d.observe_features(s, good, 3, &out, nullptr, 0), AUGUR_PLUGIN_E_ARGUMENT);
  EXPECT_EQ(d.observe_features(s, good, 1, &out, nullptr, 0), AUGUR_PLUGIN_E_ARGUMENT);
  EXPECT_EQ(d.observe_features(s, nullptr, 2, &out, nullptr, 0), AUGUR_PLUGIN_E_ARGUMENT);
  EXPECT_EQ(d.observe_features(s, good, 2, nullptr, nullptr, 0), AUGUR_PLUGIN_E_ARGUMENT);
  EXPECT_EQ(d.observe_features(s, good, 2, &out, next, 5), AUGUR_PLUGIN_E_ARGUMENT);
  ASSERT_EQ(d.observe_features(s, good, 2, &out, next, 6), AUGUR_PLUGIN_OK);
  EXPECT_EQ(out.length, 1u);  // the first vector that counted
  auto json = load_model_file(std::string(AUGUR_SOURCE_DIR) +
                              "/plugins/models/track_features/rectangle.json");
  auto session = json->create_session();
  EXPECT_EQ(out.log_p, session->observe_features(good, 2).log_p);
  d.destroy_session(s);
}

// Exporting a density model without its normaliser is refused; the project is self-contained.
TEST(PluginExport, DensityModelsExportToSelfContainedProjects) {
  const DensityBehaviorModel model = load_density_behavior_model(plugin_data("density_mix.json"));
  try {
    plugin_export::generate_plugin_project(model);
    FAIL() << "expected augur::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.id(), "augur.plugin.401");
  }
  const auto exported = plugin_export::export_model_file(plugin_data("density_mix.json"));
  EXPECT_EQ(exported.project.source_name, "density_mix_plugin.c");
  EXPECT_THAT(exported.project.source, HasSubstr("#include \"augur/plugin.h\""));
  EXPECT_THAT(exported.project.source, ::testing::Not(HasSubstr("#include <augur/core")));
  EXPECT_THAT(exported.project.source, HasSubstr("#define N_COMPONENTS 3"));
  EXPECT_THAT(exported.project.cmake_lists,
              HasSubstr("augur_add_behavior_plugin(density_mix SOURCES density_mix_plugin.c)"));
  EXPECT_EQ(exported.summary,
            "\"density_mix\" (density: N = 4, K = 3, D = 3, normaliser t = 1..6)");
}

/// Samples of an agent driving a polygon with the given exterior turn (deg) at 0.3 m/s, 10 Hz,
/// 3 s per side, starting along +x, plus a final side so the last corner settles.
std::vector<TrackSample> polygon_track(double turn_deg, int corners) {
  std::vector<TrackSample> samples;
  double heading = 0.0, x = 0.0, y = 0.0, t = 0.0;
  for (int side = 0; side <= corners; ++side) {
    for (int k = 0; k < 30; ++k) {
      const double vx = 0.3 * std::cos(heading), vy = 0.3 * std::sin(heading);
      samples.push_back({t, x, y, vx, vy});
      x += vx * 0.1;
      y += vy * 0.1;
      t += 0.1;
    }
    heading += turn_deg * M_PI / 180.0;
  }
  return samples;
}

/// Feeds a track to a raw-sample session; returns every event's score.
std::vector<registry::Score> drive(registry::ScoringSession& session,
                                   const std::vector<TrackSample>& track) {
  std::vector<registry::Score> events;
  for (const auto& sample : track) {
    if (auto score = session.observe_sample(sample)) events.push_back(*score);
  }
  return events;
}

// The continuous-density example detects its own events from raw samples and recognises the square.
TEST(TurnAngleCdHmm, RecognisesSquareFromRawSamples) {
  auto model = load_model_file(example_so("square_cdhmm"));
  EXPECT_TRUE(model->consumes_raw_samples());
  EXPECT_EQ(model->entry().encoder, "raw");
  EXPECT_FALSE(model->encoder().has_value());
  EXPECT_EQ(model->num_symbols(), 12);
  auto session = model->create_session();
  double sum = 0.0;
  for (double p : session->current().next_symbol) sum += p;
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_GT(session->current().next_symbol[3], 0.5);  // a +90° corner (bin 3) is expected first

  const auto square = drive(*session, polygon_track(90.0, 4));
  ASSERT_EQ(square.size(), 4u);
  for (const auto& e : square) EXPECT_EQ(e.symbol, 3);
  EXPECT_EQ(square.back().fraction, 1.0);
  EXPECT_FALSE(square.back().likelihood_exact);
  EXPECT_TRUE(square.back().occurring) << "L = " << square.back().likelihood;

  // A triangle's 120° corners are far from 90° under σ = 10°: much less likely, not occurring.
  session->reset();
  const auto triangle = drive(*session, polygon_track(120.0, 3));
  ASSERT_EQ(triangle.size(), 3u);
  EXPECT_EQ(triangle.back().symbol, 4);
  EXPECT_LT(triangle.back().log_p, square[2].log_p - 10.0);
  EXPECT_FALSE(triangle.back().occurring);

  // An 85° corner is only a little off: the continuous density degrades gracefully.
  session->reset();
  const auto skewed = drive(*session, polygon_track(85.0, 4));
  ASSERT_EQ(skewed.size(), 4u);
  EXPECT_GT(skewed.back().likelihood, 0.5 * square.back().likelihood);
}

// Raw-sample plugins refuse symbols and bad samples with the documented exceptions.
TEST(TurnAngleCdHmm, RejectsSymbolsAndBackwardTime) {
  auto model = load_model_file(example_so("square_cdhmm"));
  auto session = model->create_session();
  EXPECT_THROW(session->observe(3), std::logic_error);
  EXPECT_FALSE(session->observe_sample({1.0, 0, 0, 0.3, 0}).has_value());
  EXPECT_THROW(session->observe_sample({0.5, 0, 0, 0.3, 0}), std::invalid_argument);
  EXPECT_THROW(session->observe_sample({2.0, NAN, 0, 0.3, 0}), std::invalid_argument);
}

}  // namespace
}  // namespace augur::test
