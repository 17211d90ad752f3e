// encoder.cpp: encoder specs as written in model files: parsing, validation, canonical form.
#include <cmath>

#include "augur/core/encoder.hpp"
#include "json_fields.hpp"

namespace augur {

int EncoderSpec::alphabet_size() const {
  if (name == "heading_change") {
    return static_cast<int>(std::lround(360.0 / heading_change.bin_width_deg));
  }
  return external_alphabet_size;
}

std::string EncoderSpec::observation_channel() const {
  return name == "heading_change" ? name : channel;
}

nlohmann::json EncoderSpec::to_json() const {
  if (name == "heading_change") {
    return {{"name", name},
            {"bin_width_deg", heading_change.bin_width_deg},
            {"min_speed", heading_change.min_speed},
            {"min_turn_deg", heading_change.min_turn_deg},
            {"settle_time", heading_change.settle_time},
            {"settle_tolerance_deg", heading_change.settle_tolerance_deg}};
  }
  return {{"name", name}, {"channel", channel}, {"alphabet_size", external_alphabet_size}};
}

std::string EncoderSpec::key() const { return to_json().dump(); }

EncoderSpec parse_encoder_spec(const nlohmann::json& json, const std::string& path) {
  const detail::JsonFields fields(json, path, "<input>");
  EncoderSpec spec;
  spec.name = fields.string("name");
  if (spec.name == "heading_change") {
    fields.reject_unknown_keys({"name", "bin_width_deg", "min_speed", "min_turn_deg", "settle_time",
                                "settle_tolerance_deg"});
    HeadingChangeParams& p = spec.heading_change;
    p.bin_width_deg = fields.number_or("bin_width_deg", p.bin_width_deg);
    p.min_speed = fields.number_or("min_speed", p.min_speed);
    p.min_turn_deg = fields.number_or("min_turn_deg", p.min_turn_deg);
    p.settle_time = fields.number_or("settle_time", p.settle_time);
    p.settle_tolerance_deg = fields.number_or("settle_tolerance_deg", p.settle_tolerance_deg);
    const double bins = 360.0 / p.bin_width_deg;
    if (!(p.bin_width_deg > 0.0) || p.bin_width_deg > 180.0 ||
        std::abs(bins - std::round(bins)) > 1e-9) {
      throw fields.error("augur.model.301", "bin_width_deg",
                         "bin width must divide 360 and lie in (0, 180]");
    }
    if (p.min_speed < 0.0) throw fields.error("augur.model.301", "min_speed", "must be >= 0");
    if (p.min_turn_deg < 0.0 || p.min_turn_deg >= 180.0) {
      throw fields.error("augur.model.301", "min_turn_deg", "must lie in [0, 180)");
    }
    if (p.settle_time < 0.0) throw fields.error("augur.model.301", "settle_time", "must be >= 0");
    if (!(p.settle_tolerance_deg > 0.0)) {
      throw fields.error("augur.model.301", "settle_tolerance_deg", "must be > 0");
    }
  } else if (spec.name == "external") {
    fields.reject_unknown_keys({"name", "channel", "alphabet_size"});
    spec.channel = fields.string("channel");
    if (spec.channel.empty() || spec.channel == "heading_change") {
      throw fields.error("augur.model.301", "channel",
                         "channel must be a non-empty name other than \"heading_change\"");
    }
    spec.external_alphabet_size = fields.integer("alphabet_size");
    if (spec.external_alphabet_size < 1) {
      throw fields.error("augur.model.301", "alphabet_size", "must be >= 1");
    }
  } else {
    throw fields.error("augur.model.302", "name",
                       "unknown encoder \"" + spec.name +
                           "\", expected \"heading_change\" or \"external\"");
  }
  return spec;
}

}  // namespace augur
