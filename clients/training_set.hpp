// training_set.hpp: the pure parts of `augur train-set`: reading a behavior set, encoding its
// labelled tracks, deriving leg ratio bin edges from the data, the ceiling on the number of
// states, and the threshold on L. No processes, no files beyond what the caller reads.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "augur/core/density_hmm.hpp"
#include "augur/core/density_training.hpp"
#include "augur/core/encoder.hpp"
#include "recording_lines.hpp"

namespace augur::cli {

/// One behavior of a behavior set (docs/training.md): simulated from its polygon (`vertices`,
/// recorded with augur-sim), or given as labelled tracks (`recordings`, augur-sim JSON Lines).
struct BehaviorSource {
  std::string name;
  bool simulated = false;               ///< it has "vertices"
  std::vector<std::string> recordings;  ///< paths, resolved against the set file's directory
};

/// A behavior set file, as train-set reads it (augur-sim reads the same file for the polygons).
struct TrainingSet {
  std::vector<BehaviorSource> behaviors;  ///< sorted by name
  bool mirror_invariant = true;           ///< "mirror_invariant": a lap and its mirror are one
};

/// Parses a behavior set; `directory` resolves relative recording paths.
/// @throws augur::Error [augur.cli.610] naming `path` and the JSON pointer at fault.
TrainingSet parse_training_set(const nlohmann::json& json, const std::string& path,
                               const std::string& directory);

/// Symbol sequences of a recording's completed episodes, one per episode and agent, and what the
/// encoder measured at each turn.
struct EncodedTracks {
  std::vector<Sequence> sequences;
  std::vector<TurnMeasurement> turns;  ///< every turn symbol's measurements, all sequences
  std::size_t incomplete = 0;          ///< tracks left out: their episode did not complete
};

/// Encodes the tracks of `recording` labelled `behavior` (every track when empty) with a fresh
/// encoder per track; tracks that emit nothing are left out.
void encode_recording(const SimRecording& recording, const TrackEncoderParams& params,
                      const std::string& behavior, EncodedTracks& out);

/// Feature sequences of a recording's completed episodes, one per episode and agent.
struct EncodedFeatures {
  std::vector<FeatureSequence> sequences;  ///< T × D each
  std::size_t incomplete = 0;              ///< tracks left out: their episode did not complete
};

/// The same with a feature encoder (`spec.feature_based()`, FeatureEncoder): a feature vector at
/// each settled turn.
void encode_recording(const SimRecording& recording, const EncoderSpec& spec,
                      const std::string& behavior, EncodedFeatures& out);

/// Bin edges where the data is thinnest: the valleys of a Gaussian kernel density estimate of
/// `values` that separate its `bins` most persistent modes. The bandwidth maximises the
/// leave-one-out likelihood among Silverman's rule of thumb and 24 smaller ones. The least
/// prominent mode is merged into its neighbour until `bins` remain (and any that stands less
/// than 5 % of the highest density above its valley); each edge is the density
/// minimum between two surviving modes. Fewer modes give fewer edges. Deterministic.
/// @pre bins >= 1
std::vector<double> density_valley_edges(const std::vector<double>& values, int bins);

/// Leg ratio edges for turn_leg_ratio from measured ratios: density_valley_edges() of the log
/// ratios (ratios are scale-free, so their logs are what noise spreads evenly), back as ratios,
/// rounded to 4 significant digits. Ratios <= 0 (first turns) are ignored. For a mirror-invariant
/// set each ratio r also counts as 1/r (a lap driven the other way round meets the same legs in
/// reverse order), so the edges come in reciprocal pairs.
std::vector<double> derive_leg_ratio_edges(const std::vector<TurnMeasurement>& turns, int bins,
                                           bool mirror_invariant);

/// The largest N in [1, limit] whose discrete HMM has no more free parameters than there are
/// observations, counting only the symbols the data uses: N(N-1) + N(used-1) + (N-1) <=
/// observations.
int state_ceiling(std::size_t observations, int used_symbols, int limit);

/// The same for a density model of `components` Gaussians per state over `dimensions` features:
/// the largest N in [1, limit] with N(N-1) + (N-1) + N(K-1 + 2KD) <= observations (feature
/// vectors), the free parameters of free_parameters() with every weight positive.
int density_state_ceiling(std::size_t observations, int components, int dimensions, int limit);

/// The threshold on final L with the best balanced accuracy (own >= t, others < t); among equals
/// the one nearest 1 in log terms, placed at the geometric middle of its gap; kept in [floor, 1]
/// and rounded to 4 significant digits. A density model's L is far smaller than a discrete
/// one's (its normaliser is the peak density of every step), so it takes a lower floor
/// (kDensityThresholdFloor).
inline constexpr double kThresholdFloor = 0.001;
inline constexpr double kDensityThresholdFloor = 1e-12;
double choose_threshold(const std::vector<double>& own, const std::vector<double>& others,
                        double floor = kThresholdFloor);

/// The "candidates" of a model's training.selection: states, parameters, log-likelihood, BIC and,
/// with held-out selection, the held-out log-likelihood of each size tried.
nlohmann::json selection_candidates_json(const SelectionResult& selected, bool heldout);
/// The same for a density model, with each candidate's components K.
nlohmann::json selection_candidates_json(const DensitySelectionResult& selected, bool heldout);

/// The variance floor asked for (absolute, relative, per_feature) into training["variance_floor"],
/// beside any "applied" floor already there.
void describe_variance_floor(const DensityBaumWelchOptions& options, nlohmann::json& training);

/// `hmm` with heavy tails (with_heavy_tails(), docs/training.md "Heavy tails"), recorded in
/// training["heavy_tails"]; `hmm` itself when tails.weight is 0.
DensityHmm apply_heavy_tails(const DensityHmm& hmm, const HeavyTails& tails,
                             nlohmann::json& training);

/// --tail-weight and --tail-scale, checked: an Error [augur.train.302] naming the option.
void check_heavy_tails_options(const HeavyTails& tails);

/// The "mirror" entry of a mirror-tied model's training section.
nlohmann::json mirror_provenance(int base_states);

}  // namespace augur::cli
