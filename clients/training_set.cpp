// training_set.cpp: the pure parts of `augur train-set` (see training_set.hpp).
#include "training_set.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "augur/core/error.hpp"
#include "augur/core/feature_encoder.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/model.hpp"

namespace augur::cli {

TrainingSet parse_training_set(const nlohmann::json& json, const std::string& path,
                               const std::string& directory) {
  auto fail = [&](const std::string& where, const std::string& rule) {
    return Error("augur.cli.610", path, where, rule);
  };
  if (!json.is_object() || !json.contains("behaviors") || !json["behaviors"].is_object() ||
      json["behaviors"].empty()) {
    throw fail("/behaviors", "expected an object of behaviors, {\"name\": {...}, ...}");
  }
  TrainingSet set;
  if (json.contains("mirror_invariant")) {
    if (!json["mirror_invariant"].is_boolean()) {
      throw fail("/mirror_invariant", "expected true or false");
    }
    set.mirror_invariant = json["mirror_invariant"].get<bool>();
  }
  for (const auto& [name, entry] : json["behaviors"].items()) {
    const std::string where = "/behaviors/" + name;
    if (!is_valid_model_name(name)) {
      throw fail(where, "a behavior name is 1-64 characters of [A-Za-z0-9_.-] (it names a model)");
    }
    if (!entry.is_object()) throw fail(where, "expected an object");
    BehaviorSource source;
    source.name = name;
    source.simulated = entry.contains("vertices");
    if (entry.contains("recordings")) {
      const auto& files = entry["recordings"];
      if (!files.is_array() || files.empty()) {
        throw fail(where + "/recordings", "expected a non-empty array of file names");
      }
      for (std::size_t k = 0; k < files.size(); ++k) {
        if (!files[k].is_string() || files[k].get<std::string>().empty()) {
          throw fail(where + "/recordings/" + std::to_string(k), "expected a file name");
        }
        const std::string file = files[k].get<std::string>();
        source.recordings.push_back(
            file.front() == '/' || directory.empty() ? file : directory + "/" + file);
      }
    }
    if (!source.simulated && source.recordings.empty()) {
      throw fail(where,
                 "give \"vertices\" (a polygon augur-sim drives) or \"recordings\" "
                 "(augur-sim JSON Lines of labelled tracks)");
    }
    set.behaviors.push_back(std::move(source));
  }
  std::sort(set.behaviors.begin(), set.behaviors.end(),
            [](const BehaviorSource& a, const BehaviorSource& b) { return a.name < b.name; });
  return set;
}

namespace {

// Calls encode(track) for each track of `recording` labelled `behavior` (every track when
// empty) whose episode completed, and counts the others in `incomplete`.
template <class Encode>
void for_each_completed_track(const SimRecording& recording, const std::string& behavior,
                              std::size_t& incomplete, Encode&& encode) {
  for (const auto& [key, track] : recording.tracks) {
    if (!behavior.empty() && track.behavior != behavior) continue;
    if (recording.completed.count(track.episode) == 0) {
      ++incomplete;
      continue;
    }
    encode(track);
  }
}

}  // namespace

void encode_recording(const SimRecording& recording, const TrackEncoderParams& params,
                      const std::string& behavior, EncodedTracks& out) {
  for_each_completed_track(recording, behavior, out.incomplete, [&](const EpisodeTrack& track) {
    TrackEncoder encoder(params);
    Sequence symbols;
    std::vector<TurnMeasurement> turns;
    for (const auto& sample : track.samples) {
      const auto symbol = encoder.observe(sample);
      if (!symbol) continue;
      symbols.push_back(*symbol);
      if (params.is_turn_symbol(*symbol)) turns.push_back(encoder.last_turn());
    }
    if (symbols.empty()) return;
    out.sequences.push_back(std::move(symbols));
    out.turns.insert(out.turns.end(), turns.begin(), turns.end());
  });
}

void encode_recording(const SimRecording& recording, const EncoderSpec& spec,
                      const std::string& behavior, EncodedFeatures& out) {
  for_each_completed_track(recording, behavior, out.incomplete, [&](const EpisodeTrack& track) {
    FeatureEncoder encoder(spec);
    std::vector<Eigen::VectorXd> rows;
    for (const auto& sample : track.samples) {
      if (auto features = encoder.observe(sample)) rows.push_back(std::move(*features));
    }
    if (rows.empty()) return;
    FeatureSequence sequence(static_cast<Eigen::Index>(rows.size()), encoder.dimensions());
    for (std::size_t t = 0; t < rows.size(); ++t) {
      sequence.row(static_cast<Eigen::Index>(t)) = rows[t].transpose();
    }
    out.sequences.push_back(std::move(sequence));
  });
}

namespace {

// Silverman's rule of thumb: 0.9 · min(σ, IQR / 1.34) · n^(-1/5), on sorted values.
double silverman_bandwidth(const std::vector<double>& sorted) {
  const double n = static_cast<double>(sorted.size());
  double mean = 0.0;
  for (double v : sorted) mean += v;
  mean /= n;
  double variance = 0.0;
  for (double v : sorted) variance += (v - mean) * (v - mean);
  const double sigma = std::sqrt(variance / std::max(1.0, n - 1.0));
  auto quantile = [&](double q) { return sorted[static_cast<std::size_t>(q * (n - 1.0) + 0.5)]; };
  const double iqr = quantile(0.75) - quantile(0.25);
  double spread = iqr > 0.0 ? std::min(sigma, iqr / 1.34) : sigma;
  if (!(spread > 0.0)) spread = 1e-3;
  return 0.9 * spread * std::pow(n, -0.2);
}

// The bandwidth that maximises the leave-one-out log-likelihood of the data, among Silverman's
// and 24 smaller ones (down to 1/16 of it, in steps of 2^(1/6)). Silverman's rule assumes one
// mode and oversmooths several; cross-validation follows the spread within each. At most 4,000
// of the sorted values (evenly strided) are used.
double cross_validated_bandwidth(const std::vector<double>& sorted) {
  const double rule_of_thumb = silverman_bandwidth(sorted);
  const std::size_t stride = (sorted.size() + 3999) / 4000;
  std::vector<double> sample;
  for (std::size_t k = 0; k < sorted.size(); k += stride) sample.push_back(sorted[k]);
  double best_h = rule_of_thumb;
  double best_score = -std::numeric_limits<double>::infinity();
  for (int k = 0; k <= 24; ++k) {
    const double h = rule_of_thumb * std::pow(2.0, -k / 6.0);
    double score = 0.0;
    for (std::size_t i = 0; i < sample.size() && std::isfinite(score); ++i) {
      double sum = 0.0;
      const auto first = std::lower_bound(sample.begin(), sample.end(), sample[i] - 8.0 * h);
      const auto last = std::upper_bound(sample.begin(), sample.end(), sample[i] + 8.0 * h);
      for (auto it = first; it != last; ++it) {
        if (it - sample.begin() == static_cast<std::ptrdiff_t>(i)) continue;
        const double z = (sample[i] - *it) / h;
        sum += std::exp(-0.5 * z * z);
      }
      score += std::log(sum / h);  // -inf once a value has no neighbour: h is too small
    }
    if (score > best_score) {
      best_score = score;
      best_h = h;
    }
  }
  return best_h;
}

}  // namespace

std::vector<double> density_valley_edges(const std::vector<double>& values, int bins) {
  std::vector<double> sorted;
  for (double v : values) {
    if (std::isfinite(v)) sorted.push_back(v);
  }
  if (sorted.size() < 2 || bins < 2) return {};
  std::sort(sorted.begin(), sorted.end());
  const double h = cross_validated_bandwidth(sorted);
  // The density on a fine grid over the data (with a bandwidth's margin each side).
  const int points = 4096;
  const double low = sorted.front() - h;
  const double step = (sorted.back() + h - low) / (points - 1);
  std::vector<double> density(points, 0.0);
  for (int g = 0; g < points; ++g) {
    const double x = low + step * g;
    // Only values within 6 bandwidths matter (the rest contribute below 1e-8 each).
    auto first = std::lower_bound(sorted.begin(), sorted.end(), x - 6.0 * h);
    auto last = std::upper_bound(sorted.begin(), sorted.end(), x + 6.0 * h);
    for (auto it = first; it != last; ++it) {
      const double z = (x - *it) / h;
      density[g] += std::exp(-0.5 * z * z);
    }
  }
  // Modes (local maxima, plateaus once) and the minimum between each adjacent pair.
  std::vector<int> modes;
  for (int g = 0; g < points; ++g) {
    const double left = g > 0 ? density[g - 1] : -1.0;
    int plateau_end = g;
    while (plateau_end + 1 < points && density[plateau_end + 1] == density[g]) ++plateau_end;
    const double right = plateau_end + 1 < points ? density[plateau_end + 1] : -1.0;
    if (density[g] > left && density[g] > right) modes.push_back((g + plateau_end) / 2);
    g = plateau_end;
  }
  std::vector<int> valleys;  // valleys[i] lies between modes[i] and modes[i + 1]
  for (std::size_t i = 0; i + 1 < modes.size(); ++i) {
    // Between two adjacent modes the density falls, then rises: its minimum is one run of grid
    // points (long where no value falls at all), and the valley is that run's middle.
    double lowest = density[modes[i]];
    for (int g = modes[i]; g <= modes[i + 1]; ++g) lowest = std::min(lowest, density[g]);
    const double level = lowest + 1e-9 * density[modes[i]];
    int first = modes[i];
    while (density[first] > level) ++first;
    int last = modes[i + 1];
    while (density[last] > level) --last;
    valleys.push_back((first + last) / 2);
  }
  // Merge the least persistent mode (the smallest drop from the lower of two neighbours to their
  // valley) until `bins` modes remain; the lower mode goes, with the higher of its two valleys.
  // Modes that stand less than 5 % of the highest density above their valley are noise, merged
  // whatever `bins` allows.
  const double highest = *std::max_element(density.begin(), density.end());
  while (!valleys.empty()) {
    std::size_t weakest = 0;
    double weakest_drop = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < valleys.size(); ++i) {
      const double drop = std::min(density[modes[i]], density[modes[i + 1]]) - density[valleys[i]];
      if (drop < weakest_drop) {
        weakest_drop = drop;
        weakest = i;
      }
    }
    if (static_cast<int>(modes.size()) <= bins && weakest_drop >= 0.05 * highest) break;
    const std::size_t lower_mode =
        density[modes[weakest]] < density[modes[weakest + 1]] ? weakest : weakest + 1;
    modes.erase(modes.begin() + static_cast<std::ptrdiff_t>(lower_mode));
    // The valley kept beside the removed mode is the deeper of its two.
    std::size_t removed_valley = weakest;
    if (lower_mode == weakest && weakest > 0 &&
        density[valleys[weakest - 1]] > density[valleys[weakest]]) {
      removed_valley = weakest - 1;
    } else if (lower_mode == weakest + 1 && weakest + 1 < valleys.size() &&
               density[valleys[weakest + 1]] > density[valleys[weakest]]) {
      removed_valley = weakest + 1;
    }
    valleys.erase(valleys.begin() + static_cast<std::ptrdiff_t>(removed_valley));
  }
  std::vector<double> edges;
  for (int g : valleys) edges.push_back(low + step * g);
  return edges;
}

std::vector<double> derive_leg_ratio_edges(const std::vector<TurnMeasurement>& turns, int bins,
                                           bool mirror_invariant) {
  std::vector<double> logs;
  for (const TurnMeasurement& turn : turns) {
    if (!(turn.leg_ratio > 0.0) || !std::isfinite(turn.leg_ratio)) continue;
    logs.push_back(std::log(turn.leg_ratio));
    // Driven the other way round, the same legs come in reverse order: ratio r becomes 1/r.
    if (mirror_invariant) logs.push_back(-std::log(turn.leg_ratio));
  }
  std::vector<double> edges;
  for (double edge : density_valley_edges(logs, bins)) {
    const double ratio = std::exp(edge);
    const double scale = std::pow(10.0, 3 - static_cast<int>(std::floor(std::log10(ratio))));
    const double rounded = std::round(ratio * scale) / scale;
    if (edges.empty() || rounded > edges.back()) edges.push_back(rounded);
  }
  return edges;
}

int state_ceiling(std::size_t observations, int used_symbols, int limit) {
  const long long available = static_cast<long long>(observations);
  const long long m = std::max(1, used_symbols);
  int best = 1;
  for (long long n = 1; n <= limit; ++n) {
    const long long parameters = n * (n - 1) + n * (m - 1) + (n - 1);
    if (parameters > available) break;
    best = static_cast<int>(n);
  }
  return best;
}

int density_state_ceiling(std::size_t observations, int components, int dimensions, int limit) {
  const long long available = static_cast<long long>(observations);
  const long long k = std::max(1, components);
  const long long per_state = k - 1 + 2 * k * std::max(0, dimensions);
  int best = 1;
  for (long long n = 1; n <= limit; ++n) {
    const long long parameters = n * (n - 1) + (n - 1) + n * per_state;
    if (parameters > available) break;
    best = static_cast<int>(n);
  }
  return best;
}

double choose_threshold(const std::vector<double>& own, const std::vector<double>& others,
                        double floor) {
  std::vector<double> values(own);
  values.insert(values.end(), others.begin(), others.end());
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end()), values.end());
  std::vector<double> candidates;
  for (std::size_t k = 0; k + 1 < values.size(); ++k) {
    candidates.push_back(std::sqrt(std::max(values[k], floor) * std::max(values[k + 1], floor)));
  }
  if (candidates.empty()) candidates.push_back(0.5);
  auto accuracy = [&](double t) {
    double hits = 0.0, rejections = 0.0;
    for (double v : own) hits += v >= t ? 1.0 : 0.0;
    for (double v : others) rejections += v < t ? 1.0 : 0.0;
    return hits / std::max<double>(1.0, static_cast<double>(own.size())) +
           rejections / std::max<double>(1.0, static_cast<double>(others.size()));
  };
  double best = candidates.front();
  double best_accuracy = accuracy(best);
  for (double t : candidates) {
    const double a = accuracy(t);
    if (a > best_accuracy + 1e-9 ||
        (std::abs(a - best_accuracy) <= 1e-9 && std::abs(std::log(t)) < std::abs(std::log(best)))) {
      best = t;
      best_accuracy = a;
    }
  }
  // Four significant digits.
  const double kept = std::clamp(best, floor, 1.0);
  const double unit = std::pow(10.0, std::floor(std::log10(kept)) - 3.0);
  return std::clamp(std::round(kept / unit) * unit, floor, 1.0);
}

nlohmann::json selection_candidates_json(const SelectionResult& selected, bool heldout) {
  nlohmann::json candidates = nlohmann::json::array();
  for (const SelectionCandidate& candidate : selected.candidates) {
    nlohmann::json entry = {{"states", candidate.states},
                            {"parameters", candidate.parameters},
                            {"loglik", json_number(candidate.loglik)},
                            {"bic", json_number(candidate.bic)}};
    if (heldout) entry["heldout_loglik"] = json_number(candidate.heldout_loglik);
    candidates.push_back(entry);
  }
  return candidates;
}

nlohmann::json selection_candidates_json(const DensitySelectionResult& selected, bool heldout) {
  nlohmann::json candidates = nlohmann::json::array();
  for (const DensitySelectionCandidate& candidate : selected.candidates) {
    nlohmann::json entry = {{"states", candidate.states},
                            {"components", candidate.components},
                            {"parameters", candidate.parameters},
                            {"loglik", json_number(candidate.loglik)},
                            {"bic", json_number(candidate.bic)}};
    if (heldout) entry["heldout_loglik"] = json_number(candidate.heldout_loglik);
    candidates.push_back(entry);
  }
  return candidates;
}

void describe_variance_floor(const DensityBaumWelchOptions& options, nlohmann::json& training) {
  nlohmann::json& floor = training["variance_floor"];
  floor["absolute"] = options.variance_floor.absolute;
  floor["relative"] = options.variance_floor.relative;
  if (!options.variance_floor.per_feature.empty()) {
    floor["per_feature"] = options.variance_floor.per_feature;
  }
}

DensityHmm apply_heavy_tails(const DensityHmm& hmm, const HeavyTails& tails,
                             nlohmann::json& training) {
  if (tails.weight == 0.0) return hmm;
  training["heavy_tails"] = {
      {"weight", tails.weight},
      {"scale", tails.scale},
      {"rule", "after Baum-Welch, every component (w, mean, var) split into (1 - weight) w at "
               "var and weight w at scale^2 var"}};
  return with_heavy_tails(hmm, tails);
}

void check_heavy_tails_options(const HeavyTails& tails) {
  if (auto error = check_heavy_tails(tails)) {
    const bool weight = error->location() == "tail_weight";
    throw Error(error->id(), weight ? "--tail-weight" : "--tail-scale", "", error->rule());
  }
}

nlohmann::json mirror_provenance(int base_states) {
  return {{"rule", "trained on sequences of canonical handedness, then mirror-tied states"},
          {"base_states", base_states}};
}

}  // namespace augur::cli
