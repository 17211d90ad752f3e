// model_test.cpp: the behavior-model codec: round trip and every validation error path.
#include "augur/core/model.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

namespace augur {
namespace {

using ::testing::HasSubstr;

nlohmann::json valid_model() {
  nlohmann::json b = nlohmann::json::array();
  for (int i = 0; i < 2; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int k = 0; k < 12; ++k) row.push_back(1.0 / 12);
    b.push_back(row);
  }
  return {{"format", "augur.behavior/1"},
          {"name", "square"},
          {"version", "1.0.0"},
          {"description", "a test model"},
          {"encoder", {{"name", "heading_change"}, {"bin_width_deg", 30}}},
          {"hmm", {{"pi", {0.5, 0.5}}, {"A", {{0.9, 0.1}, {0.2, 0.8}}}, {"B", b}}},
          {"expected_length", 4},
          {"threshold", 0.5}};
}

std::string error_of(const nlohmann::json& json) {
  try {
    behavior_model_from_json(json, "models/square.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

// A valid model parses, and writing then reading it gives the same model.
TEST(ModelCodec, RoundTrip) {
  const BehaviorModel model = behavior_model_from_json(valid_model(), "x.json");
  EXPECT_EQ(model.name, "square");
  EXPECT_EQ(model.encoder.alphabet_size(), 12);
  EXPECT_EQ(model.hmm.num_states(), 2);
  const BehaviorModel again = behavior_model_from_json(behavior_model_to_json(model), "y.json");
  EXPECT_EQ(again.hmm.A(), model.hmm.A());
  EXPECT_EQ(again.encoder.key(), model.encoder.key());
  EXPECT_EQ(again.threshold, 0.5);
}

// Every rule names the file, the JSON pointer and the rule broken.
TEST(ModelCodec, ErrorsNameFilePathAndRule) {
  auto with = [](const std::string& pointer, const nlohmann::json& value) {
    nlohmann::json json = valid_model();
    json[nlohmann::json::json_pointer(pointer)] = value;
    return json;
  };
  nlohmann::json unknown = valid_model();
  unknown["colour"] = "red";
  EXPECT_THAT(
      error_of(unknown),
      HasSubstr(
          "models/square.json: /colour: unknown key \"colour\", expected one of: format, name"));
  nlohmann::json missing = valid_model();
  missing.erase("hmm");
  EXPECT_EQ(error_of(missing),
            "models/square.json: /: missing required key \"hmm\" [augur.model.101]");
  EXPECT_EQ(error_of(with("/format", "augur.behavior/2")),
            "models/square.json: /format: unsupported format \"augur.behavior/2\", expected "
            "\"augur.behavior/1\" [augur.model.105]");
  EXPECT_EQ(error_of(with("/name", "has space")),
            "models/square.json: /name: name \"has space\" must be 1-64 characters of "
            "[A-Za-z0-9_.-] [augur.model.106]");
  // A name with control characters in it: shown escaped, so what() keeps its id.
  EXPECT_EQ(error_of(with("/name", std::string("a\0b\nc", 5))),
            "models/square.json: /name: name \"a\\x00b\\x0ac\" must be 1-64 characters of "
            "[A-Za-z0-9_.-] [augur.model.106]");
  EXPECT_EQ(error_of(with("/hmm/A/1/0", "NaN")),
            "models/square.json: /hmm/A/1/0: expected a number, found a string (\"NaN\") "
            "[augur.model.202]");
  EXPECT_EQ(
      error_of(with("/hmm/A/1", {0.2, 0.9})),
      "models/square.json: /hmm/A/1: A row 1 sums to 1.1, expected 1 ± 1e-6 [augur.model.204]");
  EXPECT_EQ(error_of(with("/hmm/A/0", {1.1, -0.1})),
            "models/square.json: /hmm/A/0/1: A[0][1] = -0.1 is negative, expected a probability >= "
            "0 [augur.model.203]");
  EXPECT_EQ(error_of(with("/hmm/A/1", {1.0})),
            "models/square.json: /hmm/A/1: A row 1 has 1 entries, expected 2 like row 0 "
            "[augur.model.201]");
  EXPECT_EQ(error_of(with("/hmm/pi", "0.5")),
            "models/square.json: /hmm/pi: expected an array of numbers, found a string "
            "[augur.model.201]");
  EXPECT_EQ(error_of(with("/hmm/B", {{0.5, 0.5}, {0.5, 0.5}})),
            "models/square.json: /hmm/B/0: B has M = 2 symbols, but encoder \"heading_change\" "
            "emits 12 [augur.model.303]");
  EXPECT_EQ(error_of(with("/encoder/name", "sonar")),
            "models/square.json: /encoder/name: unknown encoder \"sonar\", expected "
            "\"heading_change\", \"turn_leg_ratio\", \"track_features\" or \"external\" "
            "[augur.model.302]");
  EXPECT_EQ(error_of(with("/encoder/bin_width_deg", 7)),
            "models/square.json: /encoder/bin_width_deg: bin width must divide 360 and lie in (0, "
            "180] [augur.model.301]");
  EXPECT_THAT(error_of(with("/encoder/speed", 1)),
              HasSubstr("/encoder/speed: unknown key \"speed\""));
  EXPECT_EQ(
      error_of(with("/expected_length", 0)),
      "models/square.json: /expected_length: expected_length (T_i) must be > 0 [augur.model.107]");
  EXPECT_EQ(error_of(with("/threshold", 1.5)),
            "models/square.json: /threshold: threshold must lie in (0, 1] [augur.model.108]");
  EXPECT_EQ(error_of(with("/threshold", "high")),
            "models/square.json: /threshold: expected a number, found a string [augur.model.102]");
  EXPECT_EQ(error_of(nlohmann::json::array()),
            "models/square.json: /: expected an object, found an array [augur.model.102]");
}

// The external encoder takes its alphabet size from the spec.
// A normaliser in a file is checked against its HMM: bounds that no sequence can satisfy are
// refused with augur.model.402 at the entry, consistent ones load as written.
TEST(ModelCodec, FileNormalizerIsCheckedAgainstTheHmm) {
  nlohmann::json json =
      read_json_file(std::string(AUGUR_TEST_DATA_DIR) + "/models/valid/gesture.json");
  // t = 1: max_o P(o) = max(0.4, 0.25, 0.35) = 0.4 for this HMM.
  const double best = std::log(0.4);
  json["normalizer"] = {{{"log_lower", best}, {"log_upper", best}, {"exact", true}}};
  EXPECT_EQ(behavior_model_from_json(json, "g.json").normalizer.size(), 1u);
  auto refused = [&](double lower, double upper, bool exact) {
    json["normalizer"] = {{{"log_lower", best}, {"log_upper", best}, {"exact", true}},
                          {{"log_lower", lower}, {"log_upper", upper}, {"exact", exact}}};
    try {
      behavior_model_from_json(json, "g.json");
      return std::string("accepted");
    } catch (const Error& e) {
      EXPECT_EQ(e.location(), "/normalizer/1");
      return e.id();
    }
  };
  // t = 2: the best pair is (0, 0) with P = 0.18; an upper bound of log 0.01 is too low.
  EXPECT_EQ(refused(std::log(0.005), std::log(0.01), false), "augur.model.402");
  EXPECT_EQ(refused(std::log(0.9), std::log(0.95), false), "augur.model.402");  // lower too high
  EXPECT_EQ(refused(std::log(0.1), std::log(0.2), true), "augur.model.402");    // "exact" apart
  EXPECT_EQ(refused(std::log(0.1), std::log(0.2), false), "accepted");
}

// A T_i so large that ceil(2 T_i) is beyond std::size_t (a fuzzed plugin descriptor had
// 5.4e154) saturates instead of converting out of range (undefined; UBSan in the asan preset).
TEST(ModelCodec, NormalizerHorizonSaturatesForAHugeExpectedLength) {
  BehaviorModel model = behavior_model_from_json(valid_model(), "x.json");
  model.expected_length = 2.5;
  EXPECT_EQ(normalizer_horizon(model), 5u);
  model.expected_length = 0.1;
  EXPECT_EQ(normalizer_horizon(model), 1u);
  for (const double huge : {5.36312e154, 1e19, std::numeric_limits<double>::infinity()}) {
    model.expected_length = huge;
    EXPECT_EQ(normalizer_horizon(model), std::numeric_limits<std::size_t>::max()) << huge;
  }
  model.expected_length = 1e18;
  EXPECT_EQ(normalizer_horizon(model), std::size_t{2000000000000000000});
}

TEST(ModelCodec, ExternalEncoder) {
  nlohmann::json json = valid_model();
  json["encoder"] = {{"name", "external"}, {"channel", "gestures"}, {"alphabet_size", 12}};
  const BehaviorModel model = behavior_model_from_json(json, "x.json");
  EXPECT_EQ(model.encoder.observation_channel(), "gestures");
  json["encoder"]["alphabet_size"] = 0;
  EXPECT_THAT(error_of(json), HasSubstr("/encoder/alphabet_size: must be >= 1"));
}

class JsonFiles : public ::testing::Test {
 protected:
  std::string write(const std::string& text) {
    std::ofstream(path_, std::ios::binary) << text;
    return path_;
  }
  void TearDown() override { std::remove(path_.c_str()); }
  std::string path_ = ::testing::TempDir() + "/augur_model_test.json";
};

// Malformed, truncated and empty files, deep nesting and huge files each get their own error.
TEST_F(JsonFiles, BadTextIsRejectedWithLocation) {
  auto error_of_file = [&](const std::string& text) {
    try {
      load_behavior_model(write(text));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of_file(""),
            path_ + ": line 1, column 1: file is empty, expected a JSON object [augur.json.101]");
  EXPECT_THAT(error_of_file("{\"format\": \"augur.behavior/1\",\n \"name\": }"),
              HasSubstr(path_ + ": line 2, column 10: malformed JSON: "));
  EXPECT_THAT(error_of_file("{\"format\": \"augur"), HasSubstr("truncated JSON"));
  EXPECT_EQ(error_of_file(std::string(100000, '[') + std::string(100000, ']')),
            path_ + ": line 1, column 65: JSON nested deeper than 64 levels [augur.json.103]");
  std::string big(kMaxModelFileBytes + 1, ' ');
  EXPECT_EQ(error_of_file(big), path_ + ": file is " + std::to_string(big.size()) +
                                    " bytes, larger than the limit of " +
                                    std::to_string(kMaxModelFileBytes) + " bytes [augur.json.106]");
  EXPECT_THAT(error_of_file("{}"), HasSubstr("missing required key \"format\""));
}

// A binary file, or text that is not UTF-8, is named for what it is: not "truncated JSON".
// (Its own file: ctest runs the tests of one fixture in parallel processes.)
TEST(JsonText, BinaryFileIsNotUtf8Text) {
  const std::string path = ::testing::TempDir() + "/augur_binary_model_test.json";
  auto error_of_file = [&](const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
    try {
      load_behavior_model(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const char kSuffix[] = " (a binary file, or text in another encoding?) [augur.json.108]";
  EXPECT_EQ(error_of_file(std::string("\0\x7f"
                                      "ELF\x02\x01",
                                      7)),
            path + ": line 1, column 1: not UTF-8 text: byte 0x00 at offset 0" + kSuffix);
  // Latin-1 text: the byte is named where it stands.
  EXPECT_EQ(error_of_file("{\"format\": \"augur.behavior/1\",\n \"name\": \"caf\xe9\"}"),
            path + ": line 2, column 14: not UTF-8 text: byte 0xe9 at offset 44" + kSuffix);
  // Overlong forms and surrogates are not UTF-8 either; a sequence cut short at the end is named.
  EXPECT_THAT(error_of_file("{\"a\": \"\xc0\xaf\"}"), HasSubstr("byte 0xc0 at offset 7"));
  EXPECT_THAT(error_of_file("{\"a\": \"\xed\xa0\x80\"}"), HasSubstr("byte 0xed at offset 7"));
  EXPECT_THAT(error_of_file("{\"a\": \"\xe2\x82"),
              HasSubstr("not UTF-8 text: the text ends at offset 9 inside a UTF-8 sequence"));
  // Well-formed UTF-8 (2, 3 and 4 bytes) is text: the file is judged as a model.
  EXPECT_THAT(error_of_file("{\"\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80\": 1}"),
              HasSubstr("unknown key \"\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80\""));
  std::remove(path.c_str());
}

// read_model_file stays discrete; any_model_file_from_json tells the two kinds (and the two forms,
// behavior model and bare HMM) apart by their content, and takes the extra keys it is given.
TEST(DensityModelCodec, AnyModelFileTellsDiscreteAndDensityFilesApart) {
  const std::string dir = std::string(AUGUR_TEST_DATA_DIR) + "/models/";
  const nlohmann::json density = read_json_file(dir + "valid/square_corners.json");
  const AnyModelFile behavior = any_model_file_from_json(density, "d.json");
  ASSERT_TRUE(std::holds_alternative<DensityModelFile>(behavior));
  ASSERT_TRUE(std::get<DensityModelFile>(behavior).behavior.has_value());
  EXPECT_EQ(std::get<DensityModelFile>(behavior).behavior->name, density["name"]);
  EXPECT_EQ(std::get<DensityModelFile>(behavior).hmm.num_dimensions(), 2);
  const AnyModelFile bare = any_model_file_from_json(density["hmm"], "bare.json");
  ASSERT_TRUE(std::holds_alternative<DensityModelFile>(bare));
  EXPECT_FALSE(std::get<DensityModelFile>(bare).behavior.has_value());
  EXPECT_EQ(std::get<DensityModelFile>(bare).hmm.A(), std::get<DensityModelFile>(behavior).hmm.A());
  const AnyModelFile discrete = any_model_file_from_json(valid_model(), "m.json");
  ASSERT_TRUE(std::holds_alternative<ModelFile>(discrete));
  EXPECT_EQ(std::get<ModelFile>(discrete).hmm.num_symbols(), 12);
  nlohmann::json with_history = valid_model()["hmm"];
  with_history["loglik_history"] = {-3.0, -2.0};
  EXPECT_THROW(any_model_file_from_json(with_history, "h.json"), Error);
  EXPECT_TRUE(std::holds_alternative<ModelFile>(
      any_model_file_from_json(with_history, "h.json", {"loglik_history"})));
  try {
    read_model_file(dir + "valid/square_corners.json");
    FAIL() << "a density file read as a discrete one";
  } catch (const Error& e) {
    EXPECT_EQ(e.id(), "augur.model.303");
  }
  EXPECT_TRUE(std::holds_alternative<DensityModelFile>(
      read_any_model_file(dir + "valid/square_corners.json")));
}

// A density behavior model: loads from its file, round-trips, and every rule that ties the HMM to
// its encoder (kind, D, mirror twins) is checked at the cell, as are the schema's rules.
TEST(DensityModelCodec, LoadsRoundTripsAndChecksTheEncoderAndTwins) {
  const std::string dir = std::string(AUGUR_TEST_DATA_DIR) + "/models/";
  const nlohmann::json json = read_json_file(dir + "valid/square_corners.json");
  ASSERT_TRUE(is_density_model_json(json));
  EXPECT_FALSE(is_density_model_json(valid_model()));
  const DensityBehaviorModel model = load_density_behavior_model(dir + "valid/square_corners.json");
  EXPECT_EQ(model.hmm.num_dimensions(), 2);
  EXPECT_EQ(model.hmm.num_components(), 2);
  EXPECT_TRUE(model.mirror_symmetric);
  const nlohmann::json written = behavior_model_to_json(model);
  EXPECT_EQ(written["hmm"], json["hmm"]);
  EXPECT_EQ(behavior_model_to_json(density_behavior_model_from_json(written, "w.json")), written);
  auto density_error = [&](const nlohmann::json& changed) {
    try {
      density_behavior_model_from_json(changed, "c.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  nlohmann::json changed = json;
  changed["encoder"]["features"] = {"turn_deg"};
  EXPECT_EQ(density_error(changed),
            "c.json: /hmm/emissions/0/means/0: the means have D = 2 features, but encoder "
            "\"track_features\" lists 1 [augur.model.303]");
  changed = json;
  changed["encoder"] = {{"name", "heading_change"}};
  EXPECT_EQ(density_error(changed),
            "c.json: /hmm: encoder \"heading_change\" emits symbols: a density HMM needs a "
            "feature encoder (\"track_features\") [augur.model.303]");
  EXPECT_EQ(error_of(json),
            "models/square.json: /hmm/emissions: a density model (its HMM has \"emissions\") "
            "where a discrete one is expected: this reads models over symbols only "
            "[augur.model.303]");
  changed = json;
  changed["encoder"] = {{"name", "heading_change"}};
  EXPECT_THAT(error_of(changed), HasSubstr("/hmm/emissions: a density HMM"));
  changed = valid_model();
  changed["encoder"] = json["encoder"];
  EXPECT_THAT(error_of(changed),
              HasSubstr("/hmm: encoder \"track_features\" emits feature vectors"));
  changed = json;
  changed["hmm"]["emissions"][1]["means"][1][0] = 80.0;  // the twin no longer mirrors state 0
  EXPECT_EQ(density_error(changed),
            "c.json: /hmm/emissions/1/means/1/0: the mean differs from its twin's mirror image, "
            "state 0 (\"symmetry\": \"mirror\" needs mirror-tied states: docs/model-format.md) "
            "[augur.model.304]");
  for (const char* file :
       {"density_negative_variance", "density_unknown_feature", "density_unknown_key"}) {
    EXPECT_THROW(load_density_behavior_model(dir + "invalid/" + file + ".json"), Error) << file;
  }
  // A density's normaliser may exceed 1 (log_upper > 0), a probability's may not; a table in
  // the file is checked against the HMM (augur.model.402) as a discrete one is.
  changed = json;
  for (auto& state : changed["hmm"]["emissions"]) {
    for (auto& row : state["variances"]) {
      for (auto& variance : row) variance = variance.get<double>() * 1e-4;
    }
  }
  const DensityBehaviorModel sharp = density_behavior_model_from_json(changed, "c.json");
  const auto bounds = compute_density_normalizer(sharp.hmm, 2);
  ASSERT_GT(bounds[0].log_upper, 0.0);
  changed["normalizer"] = nlohmann::json::array();
  for (const auto& bound : bounds) {
    changed["normalizer"].push_back(
        {{"log_lower", bound.log_lower}, {"log_upper", bound.log_upper}, {"exact", bound.exact}});
  }
  EXPECT_EQ(density_behavior_model_from_json(changed, "c.json").normalizer.size(), 2u);
  changed["normalizer"][1]["log_upper"] = bounds[1].log_upper - 5.0;  // below a real sequence
  changed["normalizer"][1]["log_lower"] = bounds[1].log_upper - 6.0;
  changed["normalizer"][1]["exact"] = false;
  try {
    density_behavior_model_from_json(changed, "c.json");
    FAIL() << "an upper bound below a real sequence was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.id(), "augur.model.402");
    EXPECT_EQ(e.location(), "/normalizer/1");
  }
}

}  // namespace
}  // namespace augur
