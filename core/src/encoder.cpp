// encoder.cpp: encoder specs as written in model files: parsing, validation, canonical form.
#include <algorithm>
#include <cmath>

#include "augur/core/encoder.hpp"
#include "json_fields.hpp"

namespace augur {
namespace {

// "leg_ratio_edges" / "leg_progress_edges": 1 to 8 finite, positive, strictly increasing numbers.
std::vector<double> parse_edges(const nlohmann::json& encoder, const std::string& path,
                                const std::string& key) {
  const std::string where = path + "/" + key;
  const auto fail = [&](const std::string& at, const std::string& rule) {
    return Error("augur.model.301", "<input>", at, rule);
  };
  const auto it = encoder.find(key);
  if (it == encoder.end()) throw Error("augur.model.101", "<input>", where, "required key is missing");
  if (!it->is_array() || it->empty() || it->size() > 8) {
    throw fail(where, "must be an array of 1 to 8 increasing positive numbers");
  }
  std::vector<double> edges;
  for (std::size_t i = 0; i < it->size(); ++i) {
    const nlohmann::json& value = (*it)[i];
    const std::string at = where + "/" + std::to_string(i);
    if (!value.is_number() || !std::isfinite(value.get<double>()) || !(value.get<double>() > 0.0)) {
      throw fail(at, "must be a finite number > 0");
    }
    if (!edges.empty() && !(value.get<double>() > edges.back())) {
      throw fail(at, "edges must increase strictly");
    }
    edges.push_back(value.get<double>());
  }
  return edges;
}

// "features": 1 to 4 distinct names from kTrackFeatures.
std::vector<std::string> parse_features(const nlohmann::json& json, const std::string& where) {
  if (!json.is_array() || json.empty() || json.size() > kTrackFeatures.size()) {
    throw Error("augur.model.301", "<input>", where,
                "must be an array of 1 to 4 distinct feature names (turn_deg, log_leg_ratio, "
                "leg_length_m, leg_duration_s)");
  }
  std::vector<std::string> features;
  for (std::size_t i = 0; i < json.size(); ++i) {
    const std::string at = where + "/" + std::to_string(i);
    const std::string name = json[i].is_string() ? json[i].get<std::string>() : json[i].dump();
    if (std::find(kTrackFeatures.begin(), kTrackFeatures.end(), name) == kTrackFeatures.end()) {
      throw Error("augur.model.301", "<input>", at,
                  "unknown feature " + json[i].dump() +
                      ", expected turn_deg, log_leg_ratio, leg_length_m or leg_duration_s");
    }
    if (std::find(features.begin(), features.end(), name) != features.end()) {
      throw Error("augur.model.301", "<input>", at, "feature \"" + name + "\" is listed twice");
    }
    features.push_back(name);
  }
  return features;
}

}  // namespace

std::optional<std::pair<std::string, std::string>> invalid_parameter(const TrackEncoderParams& p) {
  const double bins = 360.0 / p.bin_width_deg;
  if (!(p.bin_width_deg > 0.0) || p.bin_width_deg > 180.0 || std::abs(bins - std::round(bins)) > 1e-9) {
    return std::make_pair("bin_width_deg", "bin width must divide 360 and lie in (0, 180]");
  }
  if (!(p.min_speed >= 0.0)) return std::make_pair("min_speed", "must be >= 0");
  if (!(p.min_turn_deg >= 0.0 && p.min_turn_deg < 180.0)) return std::make_pair("min_turn_deg", "must lie in [0, 180)");
  if (!(p.settle_time >= 0.0)) return std::make_pair("settle_time", "must be >= 0");
  if (!(p.settle_tolerance_deg > 0.0)) return std::make_pair("settle_tolerance_deg", "must be > 0");
  if (!(p.stop_time >= 0.0)) return std::make_pair("stop_time", "must be >= 0 (0: no stop symbol)");
  for (const auto* edges : {&p.leg_ratio_edges, &p.leg_progress_edges}) {
    for (std::size_t i = 0; i < edges->size(); ++i) {
      if (!((*edges)[i] > 0.0) || (i > 0 && !((*edges)[i] > (*edges)[i - 1]))) {
        return std::make_pair(edges == &p.leg_ratio_edges ? "leg_ratio_edges" : "leg_progress_edges",
                              "edges must be positive and increase strictly");
      }
    }
  }
  return std::nullopt;
}

bool EncoderSpec::tracks_based() const { return name == "heading_change" || name == "turn_leg_ratio"; }

int EncoderSpec::alphabet_size() const {
  if (feature_based()) return 0;
  return tracks_based() ? track.alphabet_size() : external_alphabet_size;
}

std::string EncoderSpec::observation_channel() const {
  return tracks_based() || feature_based() ? name : channel;
}

std::vector<double> EncoderSpec::mirror_feature_signs() const {
  std::vector<double> signs;
  for (const std::string& feature : features) signs.push_back(feature == "turn_deg" ? -1.0 : 1.0);
  return signs;
}

nlohmann::json EncoderSpec::to_json() const {
  if (tracks_based()) {
    nlohmann::json json = {{"name", name},
                           {"bin_width_deg", track.bin_width_deg},
                           {"min_speed", track.min_speed},
                           {"min_turn_deg", track.min_turn_deg},
                           {"settle_time", track.settle_time},
                           {"settle_tolerance_deg", track.settle_tolerance_deg}};
    // Written only when used, so files and keys of encoders without them stay as they were.
    if (track.stop_time > 0.0) json["stop_time"] = track.stop_time;
    if (name == "turn_leg_ratio") json["leg_ratio_edges"] = track.leg_ratio_edges;
    if (!track.leg_progress_edges.empty())
      json["leg_progress_edges"] = track.leg_progress_edges;
    return json;
  }
  if (feature_based()) {
    return {{"name", name},
            {"min_speed", track.min_speed},
            {"min_turn_deg", track.min_turn_deg},
            {"settle_time", track.settle_time},
            {"settle_tolerance_deg", track.settle_tolerance_deg},
            {"features", features}};
  }
  return {{"name", name}, {"channel", channel}, {"alphabet_size", external_alphabet_size}};
}

std::vector<int> EncoderSpec::mirror_symbols() const {
  std::vector<int> mirror;
  if (!tracks_based()) return mirror;
  for (int k = 0; k < alphabet_size(); ++k) mirror.push_back(track.mirror_symbol(k));
  return mirror;
}

std::string EncoderSpec::key() const { return to_json().dump(); }

EncoderSpec parse_encoder_spec(const nlohmann::json& json, const std::string& path) {
  const detail::JsonFields fields(json, path, "<input>");
  EncoderSpec spec;
  spec.name = fields.string("name");
  if (spec.tracks_based() || spec.feature_based()) {
    std::vector<std::string> keys{"name", "min_speed", "min_turn_deg", "settle_time",
                                  "settle_tolerance_deg"};
    if (spec.tracks_based()) keys.insert(keys.end(), {"bin_width_deg", "stop_time"});
    if (spec.name == "turn_leg_ratio")
      keys.insert(keys.end(), {"leg_ratio_edges", "leg_progress_edges"});
    if (spec.feature_based()) keys.push_back("features");
    fields.reject_unknown_keys(keys);
    TrackEncoderParams& p = spec.track;
    p.bin_width_deg = fields.number_or("bin_width_deg", p.bin_width_deg);
    p.min_speed = fields.number_or("min_speed", p.min_speed);
    p.min_turn_deg = fields.number_or("min_turn_deg", p.min_turn_deg);
    p.settle_time = fields.number_or("settle_time", p.settle_time);
    p.settle_tolerance_deg = fields.number_or("settle_tolerance_deg", p.settle_tolerance_deg);
    p.stop_time = fields.number_or("stop_time", p.stop_time);
    if (const auto invalid = invalid_parameter(p)) {
      throw fields.error("augur.model.301", invalid->first, invalid->second);
    }
    if (spec.name == "turn_leg_ratio") {
      p.leg_ratio_edges = parse_edges(json, path, "leg_ratio_edges");
      if (json.contains("leg_progress_edges"))
        p.leg_progress_edges = parse_edges(json, path, "leg_progress_edges");
    }
    if (spec.feature_based()) spec.features = parse_features(fields.at("features"), path + "/features");
  } else if (spec.name == "external") {
    fields.reject_unknown_keys({"name", "channel", "alphabet_size"});
    spec.channel = fields.string("channel");
    if (spec.channel.empty() || spec.channel == "heading_change" ||
        spec.channel == "turn_leg_ratio" || spec.channel == "track_features") {
      throw fields.error("augur.model.301", "channel",
                         "channel must be a non-empty name other than a track encoder's "
                         "(\"heading_change\", \"turn_leg_ratio\", \"track_features\")");
    }
    spec.external_alphabet_size = fields.integer("alphabet_size");
    if (spec.external_alphabet_size < 1) {
      throw fields.error("augur.model.301", "alphabet_size", "must be >= 1");
    }
  } else {
    throw fields.error("augur.model.302", "name",
                       "unknown encoder \"" + spec.name +
                           "\", expected \"heading_change\", \"turn_leg_ratio\", \"track_features\" or "
                           "\"external\"");
  }
  return spec;
}

}  // namespace augur
