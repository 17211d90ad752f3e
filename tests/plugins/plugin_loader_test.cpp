// plugin_loader_test.cpp: real dlopen of good and defective .so plugins, exported-plugin equality,
// the CD-HMM example.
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
                "1.x (up to 1.0); rebuild the plugin against this plugin.h [augur.plugin.106]");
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
                      std::make_pair(plugin_data("rand_export.json"), so_path("rand_export"))),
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
