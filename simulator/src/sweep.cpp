// sweep.cpp: `augur-sim sweep`: the lap experiment against sensor noise, with intervals.
#include <cstdio>
#include <filesystem>
#include <vector>

#include "augur/sim/error.hpp"
#include "augur/sim/experiment.hpp"
#include "augur/sim/experiment_support.hpp"

namespace augur::sim {
namespace {

namespace fs = std::filesystem;

std::string scale_name(double scale) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", scale);
  return buffer;
}

}  // namespace

int run_sweep(const ExperimentOptions& options, const std::vector<double>& noise_scales) {
  if (options.setting == "continuous") {
    throw SimError(167, "--setting", "sweep runs the lap experiment: use paper or hard");
  }
  const fs::path out(options.out_dir);
  nlohmann::json sweep = {{"setting", options.setting},
                          {"noise", noise_scales},
                          {"seeds", experiment_seeds(options)},
                          {"episodes_per_behavior", options.episodes},
                          {"accuracy_100", nlohmann::json::array()},
                          {"behaviors", nlohmann::json::object()}};
  std::vector<ExperimentSummary> summaries;
  for (const double scale : noise_scales) {
    ExperimentOptions o = options;
    o.noise_scale = scale;
    o.out_dir = (out / ("noise-" + scale_name(scale))).string();
    std::fprintf(stderr, "augur-sim: sweep: noise x%s\n", scale_name(scale).c_str());
    summaries.push_back(run_lap_experiment(o));
  }
  const std::string encoder = summaries.empty() ? "" : summaries.front().description.encoder;
  sweep["encoder"] = encoder;
  std::string md = "# Noise sweep: " + options.setting + " setting, " + encoder +
                   " encoder\n\nRight at 100 % (mean over seeds [95 % CI]); each column a noise scale.\n\n| behavior |";
  for (const double scale : noise_scales) md += " ×" + scale_name(scale) + " |";
  md += "\n|---|";
  for (std::size_t k = 0; k < noise_scales.size(); ++k) md += "---|";
  md += "\n";
  for (const ExperimentSummary& summary : summaries) {
    sweep["accuracy_100"].push_back(interval_json(summary.accuracy_100));
    for (const auto& [name, b] : summary.behaviors) {
      nlohmann::json& entry = sweep["behaviors"][name];
      entry["accuracy_100"].push_back(interval_json(b.accuracy.at(100)));
      entry["mean_curve_highest_from_percent"].push_back(
          b.mean_curve_highest_from ? nlohmann::json(*b.mean_curve_highest_from) : nlohmann::json());
      entry["seed_highest_from_percent"].push_back(interval_json(b.highest_from));
    }
  }
  // The table: one row per behavior, then all of them.
  if (!summaries.empty()) {
    for (const auto& [name, b] : summaries.front().behaviors) {
      md += "| " + name + " |";
      for (const ExperimentSummary& summary : summaries) md += " " + interval_text(summary.behaviors.at(name).accuracy.at(100), "%.2f") + " |";
      md += "\n";
    }
  }
  md += "| all |";
  for (const ExperimentSummary& summary : summaries) md += " **" + interval_text(summary.accuracy_100, "%.2f") + "** |";
  md += "\n";
  write_file(out / "sweep.json", sweep.dump(1) + "\n");
  write_file(out / "sweep.md", md);
  if (options.figures && !run_plot_script("plot_sweep.py", {out.string()})) {
    std::fprintf(stderr, "augur-sim: sweep.png not drawn (needs /usr/bin/python3 with python3-matplotlib)\n");
    return 1;
  }
  std::fprintf(stderr, "augur-sim: sweep written to %s (sweep.md, sweep.json)\n", out.string().c_str());
  return 0;
}

}  // namespace augur::sim
