// offline_io.hpp: what the offline commands read and write: model files of either kind (discrete
// or density), symbol and feature sequence files, output files, and a progress bar.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/density_hmm.hpp"
#include "augur/core/model.hpp"

namespace augur::cli {

/// A MODEL argument: a discrete model (ModelFile) or a density one (DensityModelFile), told
/// apart by content (core's augur::AnyModelFile).
using augur::AnyModelFile;
using augur::DensityModelFile;

/// augur::any_model_file_from_json, where a bare HMM may carry the "loglik_history" that
/// `augur train --init` writes beside it.
/// @throws augur::Error naming `source`, the JSON pointer and the rule.
AnyModelFile any_model_file_from_json(const nlohmann::json& json, const std::string& source);
/// Reads and validates a model file of either kind.
/// @throws augur::Error naming the file.
AnyModelFile read_any_model_file(const std::string& path);

/// The largest sequence file the commands read.
inline constexpr std::size_t kMaxSequenceFileBytes = 1024u * 1024u * 1024u;

/// True when a sequence file's JSON holds feature vectors: the first entry of its first
/// non-empty sequence is an array (symbols are ints). False for anything else, malformed included.
bool holds_feature_vectors(const nlohmann::json& json);

/// A symbol sequence file: a JSON array of arrays of 0-based symbol ints.
/// @throws augur::Error [augur.cli.601] (not an array of arrays), [augur.cli.602] (an entry that
///         is not a symbol int; a feature vector is named as such) naming `path` and the pointer.
std::vector<Sequence> symbol_sequences_from_json(const nlohmann::json& json,
                                                 const std::string& path);
/// @throws augur::Error [augur.cli.603] at the first symbol >= `num_symbols`.
void check_symbols(const std::vector<Sequence>& sequences, int num_symbols,
                   const std::string& path);

/// A feature sequence file: a JSON array of sequences, each an array of T rows of D finite
/// numbers (T may be 0). `dimensions` > 0 is the D every row must have, and `dimensions_source`
/// says where it comes from in messages ("the model's"); 0 takes D from the file's first row.
/// @throws augur::Error [augur.cli.601] (not an array of arrays), [augur.cli.608] (a row that is
///         not an array of numbers, or a value that is not a finite number), [augur.cli.609] (a row
///         of another length than D), naming `path` and the pointer /sequence/step(/feature).
std::vector<FeatureSequence> feature_sequences_from_json(
    const nlohmann::json& json, const std::string& path, int dimensions,
    const std::string& dimensions_source = "the model's");
/// The feature sequence file format: rows of full-precision numbers.
nlohmann::json feature_sequences_to_json(const std::vector<FeatureSequence>& sequences);

/// The sequences of a SEQS file for `hmm`, checked against it (symbols < M, or D features each).
std::vector<Sequence> load_observations(const Hmm& hmm, const std::string& path);
std::vector<FeatureSequence> load_observations(const DensityHmm& hmm, const std::string& path);

/// The number of observations of a sequence (symbols, or rows of feature vectors).
inline std::size_t observation_count(const Sequence& sequence) {
  return sequence.size();
}
inline std::size_t observation_count(const FeatureSequence& sequence) {
  return static_cast<std::size_t>(sequence.rows());
}

/// Writes `json` to `out_path` (indented), or to stdout (compact) when it is empty.
/// @throws augur::Error [augur.cli.604] when the file cannot be written.
void write_output(const nlohmann::json& json, const std::string& out_path);

/// A one-line progress bar on stderr, only when stderr is a terminal.
class ProgressBar {
 public:
  explicit ProgressBar(int total);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  void update(int done, const std::string& note);

 private:
  int total_;
  bool enabled_;
  bool drawn_ = false;
};

}  // namespace augur::cli
