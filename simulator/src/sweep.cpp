// sweep.cpp: `augur-sim sweep`: the lap experiment against sensor noise, with intervals.
#include <cstdio>
#include <filesystem>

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

nlohmann::json interval_entry(const Interval& i) {
  nlohmann::json ci = i.low && i.high ? nlohmann::json::array({*i.low, *i.high}) : nlohmann::json();
  return {{"mean", i.mean}, {"ci95", ci}};
}

std::string interval_cell(const Interval& i) {
  char buffer[64];
  if (i.low && i.high) {
    std::snprintf(buffer, sizeof buffer, "%.2f [%.2f, %.2f]", i.mean, *i.low, *i.high);
  } else {
    std::snprintf(buffer, sizeof buffer, "%.2f", i.mean);
  }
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
  std::string md;
  for (const double scale : noise_scales) {
    ExperimentOptions o = options;
    o.noise_scale = scale;
    o.out_dir = (out / ("noise-" + scale_name(scale))).string();
    std::fprintf(stderr, "augur-sim: sweep: noise x%s\n", scale_name(scale).c_str());
    const ExperimentSummary summary = run_lap_experiment(o);
    sweep["encoder"] = summary.description.encoder;
    sweep["accuracy_100"].push_back(interval_entry(summary.accuracy_100));
    if (md.empty()) {
      md = "# Noise sweep: " + options.setting + " setting, " + summary.description.encoder +
           " encoder\n\nRight at 100 % (mean over seeds [95 % CI]); each column a noise scale.\n\n| behavior |";
      for (const double s : noise_scales) md += " ×" + scale_name(s) + " |";
      md += "\n|---|";
      for (std::size_t k = 0; k < noise_scales.size(); ++k) md += "---|";
      md += "\n";
    }
    for (const auto& [name, b] : summary.behaviors) {
      nlohmann::json& entry = sweep["behaviors"][name];
      entry["accuracy_100"].push_back(interval_entry(b.accuracy.at(100)));
      entry["mean_curve_highest_from_percent"].push_back(
          b.mean_curve_highest_from ? nlohmann::json(*b.mean_curve_highest_from) : nlohmann::json());
      entry["seed_highest_from_percent"].push_back(interval_entry(b.highest_from));
    }
  }
  // The table: one row per behavior, then all of them.
  for (const auto& [name, entry] : sweep["behaviors"].items()) {
    md += "| " + name + " |";
    for (const auto& a : entry["accuracy_100"]) {
      Interval i;
      i.mean = a["mean"].get<double>();
      if (!a["ci95"].is_null()) {
        i.low = a["ci95"][0].get<double>();
        i.high = a["ci95"][1].get<double>();
      }
      md += " " + interval_cell(i) + " |";
    }
    md += "\n";
  }
  md += "| all |";
  for (const auto& a : sweep["accuracy_100"]) {
    Interval i;
    i.mean = a["mean"].get<double>();
    if (!a["ci95"].is_null()) {
      i.low = a["ci95"][0].get<double>();
      i.high = a["ci95"][1].get<double>();
    }
    md += " **" + interval_cell(i) + "** |";
  }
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
