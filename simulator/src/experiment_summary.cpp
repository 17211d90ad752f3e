// experiment_summary.cpp: figures over seeds, the paper's claims on the mean curves, and the
// summary files (see experiment_summary.hpp).
#include "augur/sim/experiment_summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "augur/sim/experiment_metrics.hpp"
#include "json_optional.hpp"

namespace augur::sim {
namespace {

// t(0.975, df) for df = 1..30; 1.96 beyond.
double student_t_975(std::size_t df) {
  static const double table[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306,
                                 2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
                                 2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
                                 2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
  return df >= 1 && df <= 30 ? table[df - 1] : 1.96;
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, static_cast<std::size_t>(q * static_cast<double>(values.size())))];
}

std::string format(const char* pattern, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, pattern, value);
  return buffer;
}

std::string percent_text(const std::optional<int>& v) { return v ? format("%.0f %%", *v) : "never"; }
std::string percent_text(const std::optional<double>& v) { return v ? format("%.0f %%", *v) : "never"; }

struct Claim {
  std::string text;
  int measured = 0, oracle_allows = 0, behaviors = 0;
  bool met = false;
};

std::vector<Claim> claims(const ExperimentSummary& s) {
  Claim by40{"the true behavior's mean L is highest by 40 % executed, for every behavior", 0, 0, 0, false};
  Claim by25{"... by 25 %, for all but one", 0, 0, 0, false};
  Claim first{"... from the first observation, for half of them", 0, 0, 0, false};
  for (const auto& [name, b] : s.behaviors) {
    const auto& from = b.mean_curve_highest_from;
    by40.measured += from && *from <= 40 ? 1 : 0;
    by25.measured += from && *from <= 25 ? 1 : 0;
    first.measured += b.mean_curve_highest_from_first_event ? 1 : 0;
    by40.oracle_allows += b.oracle_percent && *b.oracle_percent <= 40 ? 1 : 0;
    by25.oracle_allows += b.oracle_percent && *b.oracle_percent <= 25 ? 1 : 0;
  }
  const int n = static_cast<int>(s.behaviors.size());
  by40.behaviors = by25.behaviors = first.behaviors = n;
  by40.met = by40.measured == n;
  by25.met = by25.measured >= n - 1;
  first.met = 2 * first.measured >= n;
  first.oracle_allows = -1;  // the oracle says nothing about the first observation's ranking
  return {by40, by25, first};
}

}  // namespace

Interval mean_interval(const std::vector<double>& values, double low_limit, double high_limit) {
  Interval interval;
  interval.n = values.size();
  if (values.empty()) return interval;
  double sum = 0.0;
  for (const double v : values) sum += v;
  interval.mean = sum / static_cast<double>(values.size());
  if (values.size() < 2) return interval;
  double squares = 0.0;
  for (const double v : values) squares += (v - interval.mean) * (v - interval.mean);
  const double n = static_cast<double>(values.size());
  const double half = student_t_975(values.size() - 1) * std::sqrt(squares / (n - 1.0)) / std::sqrt(n);
  interval.low = std::max(low_limit, interval.mean - half);
  interval.high = std::min(high_limit, interval.mean + half);
  return interval;
}

nlohmann::json interval_json(const Interval& i) {
  nlohmann::json ci = i.low && i.high ? nlohmann::json::array({*i.low, *i.high}) : nlohmann::json();
  return {{"mean", i.mean}, {"ci95", ci}, {"seeds", i.n}};
}

std::string interval_text(const Interval& i, const char* pattern) {
  std::string text = format(pattern, i.mean);
  if (i.low && i.high) text += " [" + format(pattern, *i.low) + ", " + format(pattern, *i.high) + "]";
  return text;
}

ExperimentSummary summarize(const ExperimentDescription& description, const std::vector<SeedFigures>& seeds) {
  ExperimentSummary s;
  s.description = description;
  const std::size_t models = description.models.size();
  s.confusion.assign(models, std::vector<int>(models + 1, 0));
  std::vector<double> latencies, accuracy_all;
  std::size_t laps = 0, spurious = 0, missed = 0;
  for (const SeedFigures& seed : seeds) {
    s.seeds.push_back(seed.seed);
    for (std::size_t i = 0; i < seed.confusion.size() && i < models; ++i) {
      for (std::size_t j = 0; j < seed.confusion[i].size() && j <= models; ++j) s.confusion[i][j] += seed.confusion[i][j];
    }
    laps += seed.laps;
    spurious += seed.spurious;
    missed += seed.missed;
    latencies.insert(latencies.end(), seed.latencies.begin(), seed.latencies.end());
    s.estimates_received += seed.estimates_received;
    s.estimates_unmatched_agent += seed.estimates_unmatched_agent;
    s.estimates_unmatched_frame += seed.estimates_unmatched_frame;
    double right = 0.0, episodes = 0.0;
    for (const auto& [name, b] : seed.behaviors) {
      right += b.accuracy.count(100) ? b.accuracy.at(100) * static_cast<double>(b.episodes) : 0.0;
      episodes += static_cast<double>(b.episodes);
    }
    if (episodes > 0) accuracy_all.push_back(right / episodes);
  }
  s.accuracy_100 = mean_interval(accuracy_all, 0.0, 1.0);
  const double lap_count = std::max<double>(1.0, static_cast<double>(laps));
  s.spurious_per_lap = static_cast<double>(spurious) / lap_count;
  s.missed_per_lap = static_cast<double>(missed) / lap_count;
  s.latency_median_s = quantile(latencies, 0.5);
  s.latency_p95_s = quantile(latencies, 0.95);

  for (std::size_t truth = 0; truth < models; ++truth) {
    const std::string& name = description.models[truth];
    BehaviorSummary b;
    const auto oracle = description.oracle_percent.find(name);
    if (oracle != description.oracle_percent.end()) b.oracle_percent = oracle->second;
    std::vector<std::vector<std::vector<double>>> weighted;  // every episode's curve, by seed means
    std::vector<double> highest_from;
    std::map<int, std::vector<double>> accuracy;
    bool seen = false;
    for (const SeedFigures& seed : seeds) {
      const auto it = seed.behaviors.find(name);
      if (it == seed.behaviors.end() || it->second.episodes == 0) continue;
      seen = true;
      const BehaviorSeedFigures& f = it->second;
      for (std::size_t k = 0; k < f.episodes; ++k) weighted.push_back(f.mean_curve);
      const auto from = highest_from_percent(f.mean_curve, truth);
      highest_from.push_back(from ? *from : 100.0);
      b.seeds_never_highest += from ? 0 : 1;
      for (const auto& [percent, value] : f.accuracy) accuracy[percent].push_back(value);
      b.episodes += f.episodes;
      b.laps_split += f.laps_split;
      b.episodes_highest_from_first += f.episodes_highest_from_first;
    }
    if (!seen) continue;  // a model without a behavior in the library
    b.mean_curve = mean_curve(weighted);
    b.mean_curve_highest_from = highest_from_percent(b.mean_curve, truth);
    b.mean_curve_highest_from_first_event = highest_from_first_event(b.mean_curve, truth);
    // Bin p holds the L of [p, p + 1) %: it leads before the oracle only when the whole bin does.
    b.leads_before_oracle = b.mean_curve_highest_from &&
                            (!b.oracle_percent || *b.mean_curve_highest_from + 1 <= *b.oracle_percent);
    b.highest_from = mean_interval(highest_from, 0.0, 100.0);
    for (const auto& [percent, values] : accuracy) b.accuracy[percent] = mean_interval(values, 0.0, 1.0);
    s.behaviors[name] = std::move(b);
  }
  return s;
}

nlohmann::json summary_json(const ExperimentSummary& s) {
  nlohmann::json behaviors = nlohmann::json::object();
  for (const auto& [name, b] : s.behaviors) {
    nlohmann::json accuracy = nlohmann::json::object();
    for (const auto& [percent, interval] : b.accuracy) accuracy[std::to_string(percent)] = interval_json(interval);
    behaviors[name] = {{"mean_curve_highest_from_percent", optional_json(b.mean_curve_highest_from)},
                       {"mean_curve_highest_from_first_event", b.mean_curve_highest_from_first_event},
                       {"oracle_percent", optional_json(b.oracle_percent)},
                       {"leads_before_oracle", b.leads_before_oracle},
                       {"seed_highest_from_percent", interval_json(b.highest_from)},
                       {"seeds_never_highest", b.seeds_never_highest},
                       {"posterior_accuracy", accuracy},
                       {"episodes", b.episodes},
                       {"laps_split", b.laps_split},
                       {"episodes_highest_from_first_observation", b.episodes_highest_from_first}};
  }
  nlohmann::json claim_list = nlohmann::json::array();
  for (const Claim& c : claims(s)) {
    claim_list.push_back({{"claim", c.text},
                          {"behaviors_meeting", c.measured},
                          {"behaviors", c.behaviors},
                          {"oracle_allows", c.oracle_allows < 0 ? nlohmann::json() : nlohmann::json(c.oracle_allows)},
                          {"met", c.met}});
  }
  return {{"setting", s.description.setting},
          {"encoder", s.description.encoder},
          {"noise_scale", s.description.noise_scale},
          {"episodes_per_behavior", s.description.episodes_per_behavior},
          {"seeds", s.seeds},
          {"accuracy_100", interval_json(s.accuracy_100)},
          {"behaviors", behaviors},
          {"claims", claim_list}};
}

nlohmann::json curves_json(const ExperimentSummary& s) {
  nlohmann::json curves = {{"models", s.description.models}, {"behaviors", nlohmann::json::object()}};
  for (const auto& [name, b] : s.behaviors) curves["behaviors"][name] = {{"mean_curve", b.mean_curve}};
  curves["confusion"] = {{"labels", s.description.models}, {"counts", s.confusion}};
  return curves;
}

nlohmann::json encoder_json(const ExperimentSummary& s) {
  return {{"encoder", s.description.encoder},
          {"seeds", s.seeds},
          {"spurious_per_lap", s.spurious_per_lap},
          {"missed_per_lap", s.missed_per_lap},
          {"latency_median_s", s.latency_median_s},
          {"latency_p95_s", s.latency_p95_s},
          {"estimates_received", s.estimates_received},
          {"estimates_unmatched_agent", s.estimates_unmatched_agent},
          {"estimates_unmatched_frame", s.estimates_unmatched_frame}};
}

std::string summary_markdown(const ExperimentSummary& s) {
  const ExperimentDescription& d = s.description;
  std::string seeds;
  for (const auto seed : s.seeds) seeds += (seeds.empty() ? "" : ", ") + std::to_string(seed);
  std::string md = "# Recognition experiment: " + d.setting + " setting, " + d.encoder + " encoder, noise ×" +
                   format("%g", d.noise_scale) + "\n\n";
  md += std::to_string(d.episodes_per_behavior) + " episodes per behavior on each of " +
        std::to_string(s.seeds.size()) + (s.seeds.size() == 1 ? " seed (" : " seeds (") + seeds + ")" +
        (s.seeds.size() > 1 ? "; intervals are 95 % confidence intervals over the seeds (Student's t)"
                            : "; one seed gives no interval") +
        ".\n\n";
  md += "| behavior | mean L highest from | per seed | oracle | L leads through | right at 25 % | 40 % | 100 % |\n";
  md += "|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, b] : s.behaviors) {
    const std::string through = !b.mean_curve_highest_from ? "—" : b.leads_before_oracle ? "t/T_i" : "evidence";
    std::string per_seed = interval_text(b.highest_from, "%.0f");
    if (b.seeds_never_highest > 0) per_seed += " (never on " + std::to_string(b.seeds_never_highest) + ")";
    md += "| " + name + " | " + percent_text(b.mean_curve_highest_from) + " | " + per_seed + " | " +
          percent_text(b.oracle_percent) + " | " + through;
    for (const int percent : {25, 40, 100}) {
      const auto it = b.accuracy.find(percent);
      md += " | " + (it == b.accuracy.end() ? std::string("—") : interval_text(it->second, "%.2f"));
    }
    md += " |\n";
  }
  md += "\nRight at 100 %, all behaviors: " + interval_text(s.accuracy_100, "%.3f") + ".\n";
  md += "\n## The paper's claims, on the mean curves\n\n| claim | measured | verdict | oracle |\n|---|---|---|---|\n";
  for (const Claim& c : claims(s)) {
    md += "| " + c.text + " | " + std::to_string(c.measured) + " of " + std::to_string(c.behaviors) + " | " +
          (c.met ? "**met**" : "not met") + " | " +
          (c.oracle_allows < 0 ? std::string("—")
                               : std::to_string(c.oracle_allows) + " of " + std::to_string(c.behaviors) +
                                     " are told apart by their symbols by then") +
          " |\n";
  }
  std::size_t split = 0;
  for (const auto& [name, b] : s.behaviors) split += b.laps_split;
  char line[512];
  std::snprintf(line, sizeof line,
                "\n## The encoder and the estimates\n\nSpurious symbols per lap %.2f, missed %.2f; latency "
                "from the true corner to the symbol: median %.2f s, 95th percentile %.2f s. Estimates "
                "received %zu; for no lap's track %zu; stamped with no frame %zu. Laps whose track was lost "
                "and found again (scored as two episodes): %zu.\n",
                s.spurious_per_lap, s.missed_per_lap, s.latency_median_s, s.latency_p95_s, s.estimates_received,
                s.estimates_unmatched_agent, s.estimates_unmatched_frame, split);
  md += line;
  md += "\n`mean L highest from`: the smallest percent executed from which the true behavior's mean L (over "
        "every episode of every seed) stays strictly highest; `per seed`: the same on each seed's mean curve. "
        "`oracle`: the earliest percent at which the behavior's ideal symbols match no other behavior's, over "
        "every heading, scale, direction (and start vertex in the hard setting). It bounds when symbol strings "
        "can be told apart, not where L ranks first: a mean L that leads before it leads through t/T_i (on a "
        "shared prefix a shorter model's L grows faster), not through evidence. `right at p %`: the exclusive "
        "posterior's most likely model after the last event by p % is the true one (a tie or an all-zero "
        "posterior is none, as in augurd).\n";
  return md;
}

}  // namespace augur::sim
