// offline_io.cpp: model files of either kind, sequence files, output files (see offline_io.hpp).
#include "offline_io.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <utility>

#include "augur/core/error.hpp"
#include "augur/core/json_numbers.hpp"

namespace augur::cli {
namespace {

// A value as the messages quote it: its JSON text, cut short when long.
std::string quoted(const nlohmann::json& value) {
  std::string text = value.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return text;
}

std::string pointer(std::size_t s, std::size_t t) {
  return "/" + std::to_string(s) + "/" + std::to_string(t);
}

}  // namespace

AnyModelFile any_model_file_from_json(const nlohmann::json& json, const std::string& source) {
  // `augur train --init` writes a bare model's log-likelihoods beside it; read it back.
  return augur::any_model_file_from_json(json, source, {"loglik_history"});
}

AnyModelFile read_any_model_file(const std::string& path) {
  return any_model_file_from_json(read_json_file(path), path);
}

bool holds_feature_vectors(const nlohmann::json& json) {
  if (!json.is_array()) return false;
  for (const auto& sequence : json) {
    if (!sequence.is_array()) return false;
    if (!sequence.empty()) return sequence[0].is_array();
  }
  return false;
}

std::vector<Sequence> symbol_sequences_from_json(const nlohmann::json& json,
                                                 const std::string& path) {
  if (!json.is_array()) {
    throw Error("augur.cli.601", path, "/",
                "expected an array of sequences (arrays of symbol ints)");
  }
  std::vector<Sequence> sequences;
  sequences.reserve(json.size());
  for (std::size_t s = 0; s < json.size(); ++s) {
    if (!json[s].is_array()) {
      throw Error("augur.cli.601", path, "/" + std::to_string(s),
                  "expected an array of symbol ints");
    }
    Sequence sequence;
    sequence.reserve(json[s].size());
    for (std::size_t t = 0; t < json[s].size(); ++t) {
      const auto& symbol = json[s][t];
      if (symbol.is_array()) {
        throw Error("augur.cli.602", path, pointer(s, t),
                    "expected a symbol int >= 0, found a feature vector " + quoted(symbol) +
                        " (feature sequences are for density models)");
      }
      if (!symbol.is_number_integer() || symbol.get<long long>() < 0 ||
          symbol.get<long long>() > 1000000) {
        throw Error("augur.cli.602", path, pointer(s, t),
                    "expected a symbol int >= 0, found " + symbol.dump());
      }
      sequence.push_back(symbol.get<int>());
    }
    sequences.push_back(std::move(sequence));
  }
  return sequences;
}

void check_symbols(const std::vector<Sequence>& sequences, int num_symbols,
                   const std::string& path) {
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    for (std::size_t t = 0; t < sequences[s].size(); ++t) {
      if (sequences[s][t] >= num_symbols) {
        throw Error("augur.cli.603", path, pointer(s, t),
                    "symbol " + std::to_string(sequences[s][t]) + " is out of range, expected 0.." +
                        std::to_string(num_symbols - 1) + " (M = " + std::to_string(num_symbols) +
                        ")");
      }
    }
  }
}

std::vector<FeatureSequence> feature_sequences_from_json(const nlohmann::json& json,
                                                         const std::string& path, int dimensions,
                                                         const std::string& dimensions_source) {
  if (!json.is_array()) {
    throw Error("augur.cli.601", path, "/",
                "expected an array of sequences (arrays of feature vectors)");
  }
  std::string source = dimensions_source;  // where D comes from
  std::vector<FeatureSequence> sequences;
  sequences.reserve(json.size());
  for (std::size_t s = 0; s < json.size(); ++s) {
    const auto& rows = json[s];
    if (!rows.is_array()) {
      throw Error("augur.cli.601", path, "/" + std::to_string(s),
                  "expected an array of feature vectors (arrays of numbers)");
    }
    for (std::size_t t = 0; t < rows.size(); ++t) {
      const auto& row = rows[t];
      if (!row.is_array() || row.empty()) {
        throw Error(
            "augur.cli.608", path, pointer(s, t),
            "expected a feature vector (an array of " +
                (dimensions > 0 ? std::to_string(dimensions) + " numbers"
                                : std::string("numbers")) +
                "), found " + quoted(row) +
                (row.is_number_integer() ? " (symbol sequences are for discrete models)" : ""));
      }
      if (dimensions == 0) {
        dimensions = static_cast<int>(row.size());
        source = "as the file's first, " + pointer(s, t);
      }
      if (row.size() != static_cast<std::size_t>(dimensions)) {
        throw Error("augur.cli.609", path, pointer(s, t),
                    "a feature vector of " + std::to_string(row.size()) + " values, expected D = " +
                        std::to_string(dimensions) + " (" + source + ")");
      }
    }
    FeatureSequence sequence(static_cast<Eigen::Index>(rows.size()), std::max(dimensions, 0));
    for (std::size_t t = 0; t < rows.size(); ++t) {
      for (std::size_t d = 0; d < rows[t].size(); ++d) {
        const auto& value = rows[t][d];
        if (!value.is_number() || !std::isfinite(value.get<double>())) {
          throw Error("augur.cli.608", path, pointer(s, t) + "/" + std::to_string(d),
                      "expected a finite number, found " + quoted(value));
        }
        sequence(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(d)) = value.get<double>();
      }
    }
    sequences.push_back(std::move(sequence));
  }
  // Empty sequences read before the first row have D columns too.
  for (FeatureSequence& sequence : sequences) {
    if (sequence.rows() == 0) sequence.resize(0, std::max(dimensions, 0));
  }
  return sequences;
}

nlohmann::json feature_sequences_to_json(const std::vector<FeatureSequence>& sequences) {
  nlohmann::json out = nlohmann::json::array();
  for (const FeatureSequence& sequence : sequences) {
    nlohmann::json rows = nlohmann::json::array();
    for (Eigen::Index t = 0; t < sequence.rows(); ++t) {
      nlohmann::json row = nlohmann::json::array();
      for (Eigen::Index d = 0; d < sequence.cols(); ++d) row.push_back(json_number(sequence(t, d)));
      rows.push_back(std::move(row));
    }
    out.push_back(std::move(rows));
  }
  return out;
}

std::vector<Sequence> load_observations(const Hmm& hmm, const std::string& path) {
  auto sequences = symbol_sequences_from_json(read_json_file(path, kMaxSequenceFileBytes), path);
  check_symbols(sequences, hmm.num_symbols(), path);
  return sequences;
}

std::vector<FeatureSequence> load_observations(const DensityHmm& hmm, const std::string& path) {
  return feature_sequences_from_json(read_json_file(path, kMaxSequenceFileBytes), path,
                                     hmm.num_dimensions());
}

void write_output(const nlohmann::json& json, const std::string& out_path) {
  const std::string text = dump_json(json, out_path.empty() ? -1 : 1) + "\n";
  if (out_path.empty()) {
    std::cout << text;
    return;
  }
  std::ofstream out(out_path, std::ios::binary);
  if (!out) throw Error("augur.cli.604", out_path, "", "cannot open for writing");
  out << text;
  if (!out) throw Error("augur.cli.604", out_path, "", "write failed");
}

ProgressBar::ProgressBar(int total) : total_(total), enabled_(isatty(STDERR_FILENO) == 1) {}

ProgressBar::~ProgressBar() {
  if (enabled_ && drawn_) std::fputs("\n", stderr);
}

void ProgressBar::update(int done, const std::string& note) {
  if (!enabled_) return;
  const int width = 30;
  const int filled = total_ > 0 ? width * done / total_ : width;
  std::fprintf(stderr, "\r[%-*s] %d/%d %s\x1b[K", width, std::string(filled, '#').c_str(), done,
               total_, note.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

}  // namespace augur::cli
