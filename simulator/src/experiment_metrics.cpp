// experiment_metrics.cpp: L curves, highest-from percents, posterior accuracy, symbol matching.
#include "augur/sim/experiment_metrics.hpp"

#include <algorithm>

namespace augur::sim {

std::vector<std::vector<double>> likelihood_curve(const EpisodeScores& episode, std::size_t models) {
  std::vector<std::vector<double>> curve(101, std::vector<double>(models, 0.0));
  std::size_t next = 0;
  std::vector<double> current(models, 0.0);
  for (int p = 0; p <= 100; ++p) {
    while (next < episode.events.size() && episode.events[next].percent <= p + 1e-9) {
      current = episode.events[next].likelihood;
      ++next;
    }
    curve[static_cast<std::size_t>(p)] = current;
  }
  return curve;
}

std::vector<std::vector<double>> mean_curve(const std::vector<std::vector<std::vector<double>>>& curves) {
  if (curves.empty()) return {};
  std::vector<std::vector<double>> mean(curves[0].size(), std::vector<double>(curves[0][0].size(), 0.0));
  for (const auto& c : curves) {
    for (std::size_t p = 0; p < c.size(); ++p) {
      for (std::size_t m = 0; m < c[p].size(); ++m) mean[p][m] += c[p][m] / static_cast<double>(curves.size());
    }
  }
  return mean;
}

namespace {

bool strictly_highest(const std::vector<double>& values, std::size_t truth) {
  for (std::size_t m = 0; m < values.size(); ++m) {
    if (m != truth && !(values[truth] > values[m])) return false;
  }
  return !values.empty();
}

}  // namespace

std::optional<int> highest_from_percent(const std::vector<std::vector<double>>& curve, std::size_t truth) {
  std::optional<int> from;
  for (int p = static_cast<int>(curve.size()) - 1; p >= 0; --p) {
    if (!strictly_highest(curve[static_cast<std::size_t>(p)], truth)) break;
    from = p;
  }
  return from;
}

bool highest_from_first_observation(const EpisodeScores& episode, std::size_t truth) {
  if (episode.events.empty()) return false;
  return std::all_of(episode.events.begin(), episode.events.end(),
                     [&](const EventScores& e) { return strictly_highest(e.likelihood, truth); });
}

bool highest_from_first_event(const std::vector<std::vector<double>>& curve, std::size_t truth) {
  const auto from = highest_from_percent(curve, truth);
  for (std::size_t p = 0; p < curve.size(); ++p) {
    const bool observed = std::any_of(curve[p].begin(), curve[p].end(), [](double v) { return v > 0.0; });
    if (observed) return from && static_cast<std::size_t>(*from) <= p;
  }
  return false;
}

std::optional<std::size_t> most_likely_at(const EpisodeScores& episode, double percent) {
  const EventScores* latest = nullptr;
  for (const auto& e : episode.events) {
    if (percent < 100.0 && e.percent > percent + 1e-9) break;
    latest = &e;
  }
  if (latest == nullptr || latest->posterior.empty()) return std::nullopt;
  const auto best = std::max_element(latest->posterior.begin(), latest->posterior.end());
  if (!(*best > 0.0) || std::count(latest->posterior.begin(), latest->posterior.end(), *best) > 1) {
    return std::nullopt;
  }
  return static_cast<std::size_t>(best - latest->posterior.begin());
}

SymbolMatch match_symbols(const std::vector<int>& ideal, const std::vector<int>& observed) {
  const std::size_t n = ideal.size(), m = observed.size();
  std::vector<std::vector<std::size_t>> lcs(n + 1, std::vector<std::size_t>(m + 1, 0));
  for (std::size_t i = n; i-- > 0;) {
    for (std::size_t j = m; j-- > 0;) {
      lcs[i][j] = ideal[i] == observed[j] ? lcs[i + 1][j + 1] + 1 : std::max(lcs[i + 1][j], lcs[i][j + 1]);
    }
  }
  SymbolMatch match;
  for (std::size_t i = 0, j = 0; i < n && j < m;) {
    if (ideal[i] == observed[j]) {
      match.pairs.emplace_back(i, j);
      ++i;
      ++j;
    } else if (lcs[i + 1][j] >= lcs[i][j + 1]) {
      ++i;
    } else {
      ++j;
    }
  }
  match.matched = match.pairs.size();
  match.missed = n - match.matched;
  match.spurious = m - match.matched;
  return match;
}

}  // namespace augur::sim
