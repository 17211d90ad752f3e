// experiment_metrics.hpp: the paper's measures over scored episodes (pure functions, no I/O).
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace augur::sim {

/// One event of an episode as augurd scored it: per model (in a fixed order) L, log P, posterior.
struct EventScores {
  double time = 0.0;     ///< s, the stamp of the track sample that triggered it
  double percent = 0.0;  ///< of the lap executed, by distance, capped at 100
  int symbol = 0;
  std::vector<double> likelihood, log_p, posterior;
};

struct EpisodeScores {
  std::string behavior;  ///< the truth
  std::vector<EventScores> events;
};

/// Each model's L against percent executed in 1 % bins (101 values, bin p = L after the latest
/// event at or before p percent; 0 before the first event): curve[p][model].
std::vector<std::vector<double>> likelihood_curve(const EpisodeScores& episode, std::size_t models);

/// The element-wise mean of curves of the same shape.
std::vector<std::vector<double>> mean_curve(const std::vector<std::vector<std::vector<double>>>& curves);

/// The smallest percent p from which `curve[q][truth]` is strictly the highest for every q >= p;
/// nullopt when it is not highest at 100 %.
std::optional<int> highest_from_percent(const std::vector<std::vector<double>>& curve, std::size_t truth);

/// True when the true model's L is strictly the highest at every event, from the first.
bool highest_from_first_observation(const EpisodeScores& episode, std::size_t truth);

/// True when `curve[p][truth]` is strictly the highest from the first percent at which any
/// model's L is above 0 (the first observation, on a mean curve) to 100.
bool highest_from_first_event(const std::vector<std::vector<double>>& curve, std::size_t truth);

/// The model with the highest exclusive posterior after the latest event at or before
/// `percent` (all events for 100); nullopt when no event happened by then, or when the highest
/// posterior is 0 or shared (a tie is no answer, as in augurd).
std::optional<std::size_t> most_likely_at(const EpisodeScores& episode, double percent);

/// Matches observed symbols to ideal ones (longest common subsequence).
struct SymbolMatch {
  std::size_t matched = 0, missed = 0, spurious = 0;
  std::vector<std::pair<std::size_t, std::size_t>> pairs;  ///< (ideal index, observed index)
};
SymbolMatch match_symbols(const std::vector<int>& ideal, const std::vector<int>& observed);

}  // namespace augur::sim
