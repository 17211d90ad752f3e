// experiment.cpp: the paper's experiment through augurd over DDS, and its outputs.
//
// The flow: start augurd on the model set (its own domain, loopback only) -> wait until its
// catalogue lists every model as loaded and it matches our tracks writer and estimates reader
// -> for each behavior, for each episode: simulate, publishing tracks losslessly, and keep the
// frame times with the percent executed -> collect every estimate -> join estimates to episodes
// by track id (the truth's agent id) and stamp -> metrics, CSVs, summary, figures.
#include "augur/sim/experiment.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <thread>

#include "augur/core/json_numbers.hpp"
#include "augur/dds/json_views.hpp"
#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "augur/sim/daemon_process.hpp"
#include "augur/sim/data_files.hpp"
#include "augur/sim/dds_publisher.hpp"
#include "augur/sim/episode.hpp"
#include "augur/sim/error.hpp"
#include "augur/sim/experiment_metrics.hpp"
#include "augur/sim/experiment_support.hpp"
#include "augur/sim/model_set.hpp"
#include "augur/sim/oracle.hpp"
#include "augur/sim/progress.hpp"
#include "augur/sim/simulation.hpp"

namespace augur::sim {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// ---- DDS: augurd's catalogue and estimates -------------------------------------------------

class EstimateCollector {
 public:
  explicit EstimateCollector(std::uint32_t domain) : participant_(domain, "") {
    const dds::Qos lossless = dds::lossless_reader_qos();
    const dds::Qos latest = dds::latest_state_qos();
    estimates_ = dds_create_reader(participant_.handle(),
                                   participant_.topic(&augur_msgs_msg_dds__BehaviorEstimate__desc, dds::kLikelihoodsTopic),
                                   lossless.get(), nullptr);
    catalog_ = dds_create_reader(participant_.handle(),
                                 participant_.topic(&augur_msgs_msg_dds__ModelCatalog__desc, dds::kModelsTopic),
                                 latest.get(), nullptr);
    if (estimates_ < 0 || catalog_ < 0) throw SimError(141, "dds", "cannot create the experiment's readers");
  }

  /// Names of the models augurd lists as loaded (empty until a catalogue arrives).
  std::vector<std::string> loaded_models() {
    void* samples[1] = {nullptr};
    dds_sample_info_t info[1];
    if (dds_read(catalog_, samples, info, 1, 1) == 1 && info[0].valid_data) {
      const nlohmann::json catalog = dds::to_json(*static_cast<const dds::ModelCatalog*>(samples[0]));
      loaded_.clear();
      for (const auto& m : catalog.at("models")) {
        if (m.value("status", "") == "loaded") loaded_.push_back(m.at("name").get<std::string>());
      }
    }
    if (samples[0] != nullptr) dds_return_loan(catalog_, samples, 1);
    return loaded_;
  }

  bool estimates_matched() const {
    dds_subscription_matched_status_t status{};
    return dds_get_subscription_matched_status(estimates_, &status) == 0 && status.current_count > 0;
  }

  /// Takes every estimate available now; returns how many.
  std::size_t drain() {
    std::size_t taken = 0;
    for (;;) {
      void* samples[64] = {nullptr};
      dds_sample_info_t info[64];
      const int n = dds_take(estimates_, samples, info, 64, 64);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (info[i].valid_data) received_.push_back(dds::to_json(*static_cast<const dds::BehaviorEstimate*>(samples[i])));
      }
      dds_return_loan(estimates_, samples, n);
      taken += static_cast<std::size_t>(n);
    }
    return taken;
  }

  const std::vector<nlohmann::json>& received() const { return received_; }

 private:
  dds::Participant participant_;
  dds_entity_t estimates_ = 0, catalog_ = 0;
  std::vector<std::string> loaded_;
  std::vector<nlohmann::json> received_;
};

// ---- The simulation side -------------------------------------------------------------------

/// What the experiment keeps of a simulated episode.
struct EpisodeRecord {
  EpisodeSpec spec;
  EpisodeResult result;
  std::vector<std::pair<double, double>> frames;  // (stamp, percent executed)
};

/// Publishes every frame and remembers its time and percent executed.
class RecordingPublisher : public FrameSink {
 public:
  explicit RecordingPublisher(DdsPublisher& publisher) : publisher_(publisher) {}
  void begin_episode(const EpisodeSpec&, double) override { frames_.clear(); }
  void frame(const Frame& f) override {
    publisher_.publish_tracks(f.t, *f.tracks);
    publisher_.publish_truth(f.t, f.episode, f.truth);
    frames_.emplace_back(f.t, 100.0 * f.truth.fraction);
  }
  std::vector<std::pair<double, double>> take_frames() { return std::move(frames_); }

 private:
  DdsPublisher& publisher_;
  std::vector<std::pair<double, double>> frames_;
};

double stamp_seconds(const nlohmann::json& estimate) {
  const auto& stamp = estimate.at("header").at("stamp");
  return stamp.at("sec").get<double>() + 1e-9 * stamp.at("nanosec").get<double>();
}

double number_or_neg_inf(const nlohmann::json& value) {
  return value.is_null() ? -std::numeric_limits<double>::infinity() : value.get<double>();
}

/// The estimates of one episode, as scores per model in `set.names` order.
EpisodeScores join(const EpisodeRecord& episode, const std::vector<const nlohmann::json*>& estimates,
                   const ModelSet& set) {
  EpisodeScores scores{episode.spec.behavior, {}};
  for (const nlohmann::json* e : estimates) {
    EventScores event;
    event.time = stamp_seconds(*e);
    const auto& frames = episode.frames;
    const auto it = std::lower_bound(frames.begin(), frames.end(), std::make_pair(event.time - 1e-6, 0.0));
    event.percent = it != frames.end() && std::abs(it->first - event.time) < 1e-5 ? it->second : 100.0;
    event.symbol = e->at("symbol").get<int>();
    const std::size_t m = set.names.size();
    event.likelihood.assign(m, 0.0);
    event.log_p.assign(m, -std::numeric_limits<double>::infinity());
    event.posterior.assign(m, 0.0);
    for (const auto& s : e->at("scores")) {
      const auto pos = std::find(set.names.begin(), set.names.end(), s.at("model").get<std::string>());
      if (pos == set.names.end()) continue;
      const auto k = static_cast<std::size_t>(pos - set.names.begin());
      event.likelihood[k] = s.at("likelihood").get<double>();
      event.log_p[k] = number_or_neg_inf(s.at("log_p"));
      event.posterior[k] = s.at("posterior").get<double>();
    }
    scores.events.push_back(std::move(event));
  }
  std::sort(scores.events.begin(), scores.events.end(),
            [](const EventScores& a, const EventScores& b) { return a.time < b.time; });
  return scores;
}

// ---- Outputs -------------------------------------------------------------------------------

std::string csv_number(double v) {
  if (std::isinf(v)) return v < 0 ? "-inf" : "inf";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", v);
  return buffer;
}

void write_episode_csv(const fs::path& path, const EpisodeScores& episode, const ModelSet& set) {
  std::string text = "time,percent,symbol";
  for (const auto& name : set.names) text += "," + name + "_L," + name + "_logp," + name + "_posterior";
  text += "\n";
  for (const auto& e : episode.events) {
    text += csv_number(e.time) + "," + csv_number(e.percent) + "," + std::to_string(e.symbol);
    for (std::size_t k = 0; k < set.names.size(); ++k) {
      text += "," + csv_number(e.likelihood[k]) + "," + csv_number(e.log_p[k]) + "," + csv_number(e.posterior[k]);
    }
    text += "\n";
  }
  write_file(path, text);
}

nlohmann::json optional_number(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }
nlohmann::json optional_number(const std::optional<int>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

std::string percent_text(const nlohmann::json& v) {
  if (v.is_null()) return "never";
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "%.0f %%", v.get<double>());
  return buffer;
}

/// summary.md: the table, then the paper's three claims, each met or not and what the oracle says.
/// `first_symbol_names` counts the behaviors whose oracle percent is at their first corner, i.e.
/// whose first symbol already names them.
std::string summary_markdown(const nlohmann::json& summary, const nlohmann::json& quality, int first_symbol_names) {
  std::string md = "# Recognition experiment: " + summary["setting"].get<std::string>() + " setting, " +
                   summary["encoder"].get<std::string>() + " encoder\n\n";
  md += std::to_string(summary["episodes_per_behavior"].get<int>()) + " episodes per behavior, seed " +
        std::to_string(summary["seed"].get<std::uint64_t>()) + ".\n\n";
  md += "| behavior | mean L highest from | oracle | episodes highest from event 1 | posterior right at 25 % | 40 % | 100 % |\n";
  md += "|---|---|---|---|---|---|---|\n";
  int by40 = 0, by25 = 0, oracle_le40 = 0, oracle_le25 = 0, first = 0, episodes = 0, behaviors = 0;
  for (const auto& [name, b] : summary["behaviors"].items()) {
    const auto& acc = b["posterior_accuracy"];
    char row[512];
    std::snprintf(row, sizeof row, "| %s | %s | %s | %d of %zu | %.2f | %.2f | %.2f |\n", name.c_str(),
                  percent_text(b["mean_curve_highest_from_percent"]).c_str(), percent_text(b["oracle_percent"]).c_str(),
                  b["highest_from_first_observation"].get<int>(), b["episodes_highest_from_percent"].size(),
                  acc["25"].get<double>(), acc["40"].get<double>(), acc["100"].get<double>());
    md += row;
    const auto& from = b["mean_curve_highest_from_percent"];
    const auto& oracle = b["oracle_percent"];
    by40 += !from.is_null() && from.get<double>() <= 40 ? 1 : 0;
    by25 += !from.is_null() && from.get<double>() <= 25 ? 1 : 0;
    oracle_le40 += !oracle.is_null() && oracle.get<double>() <= 40 ? 1 : 0;
    oracle_le25 += !oracle.is_null() && oracle.get<double>() <= 25 ? 1 : 0;
    first += b["highest_from_first_observation"].get<int>();
    episodes += static_cast<int>(b["episodes_highest_from_percent"].size());
    ++behaviors;
  }
  const auto verdict = [&](bool met, bool ruled_out) {
    return met ? std::string("**met**") : ruled_out ? std::string("not met; the oracle rules it out on this reading of the polygons")
                                                    : std::string("not met, although the oracle allows it");
  };
  md += "\n## The paper's claims\n\n| claim | measured | verdict |\n|---|---|---|\n";
  md += "| the true behavior is highest by 40 % executed in every case | " + std::to_string(by40) + " of " +
        std::to_string(behaviors) + " behaviors (oracle allows " + std::to_string(oracle_le40) + ") | " +
        verdict(by40 == behaviors, oracle_le40 < behaviors) + " |\n";
  md += "| ... by 25 % in five of six | " + std::to_string(by25) + " of " + std::to_string(behaviors) +
        " (oracle allows " + std::to_string(oracle_le25) + ") | " + verdict(by25 >= 5, oracle_le25 < 5) + " |\n";
  md += "| ... from the first observation in half the cases | " + std::to_string(first) + " of " +
        std::to_string(episodes) + " episodes | " +
        (2 * first >= episodes ? std::string("**met**")
         : first_symbol_names == 0
             ? std::string("not met; no behavior's first symbol is its own (oracle), so a lead from event 1 needs the "
                           "behaviors that share it to be longer")
             : std::string("not met, although the oracle allows it")) +
        " |\n";
  md += "\n## The encoder on these episodes\n\n";
  char line[256];
  std::snprintf(line, sizeof line,
                "Spurious symbols per episode %.2f, missed symbols per episode %.2f, latency from "
                "the true corner "
                "to the symbol: median %.2f s, 95th percentile %.2f s.\n",
                quality["spurious_per_episode"].get<double>(),
                quality["missed_per_episode"].get<double>(),
                quality["latency_median_s"].get<double>(), quality["latency_p95_s"].get<double>());
  md += line;
  md += "\n`mean L highest from`: the smallest percent executed from which the true behavior's mean L stays "
        "strictly highest. `oracle`: the earliest percent at which the behavior's ideal symbols match no other "
        "behavior's, over every heading, scale, direction (and start vertex in the hard setting).\n";
  return md;
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, static_cast<std::size_t>(q * static_cast<double>(values.size())))];
}

std::string plot_script() {
  for (const auto& p : {fs::path(data_dir()) / "scripts" / "plot_experiment.py"}) {
    if (fs::exists(p)) return p.string();
  }
  return "";
}

}  // namespace

int run_experiment(const ExperimentOptions& o) {
  if (o.setting == "continuous") return run_continuous_experiment(o);
  const World world = World::load(resolve_world(o.world));
  const BehaviorLibrary library = BehaviorLibrary::load(o.behaviors_file.empty() ? default_behaviors_file() : o.behaviors_file);
  SimConfig config;
  if (!o.config_file.empty()) config.apply_file(o.config_file);
  if (o.setting == "hard") config = hard_setting(config);
  const std::string encoder_name = o.encoder.empty() ? kDefaultEncoder : o.encoder;
  const ModelSet set = load_model_set(o.models_dir.empty() ? default_models_dir(encoder_name) : o.models_dir);

  const fs::path out(o.out_dir);
  std::error_code error;
  fs::create_directories(out / "episodes", error);
  if (error) throw SimError(164, o.out_dir, error.message());

  // augurd on its own domain, scoring inline (workers 0) so no estimate waits on a queue.
  const std::string augurd = o.augurd.empty() ? find_augurd() : o.augurd;
  if (augurd.empty()) throw SimError(161, "augurd", "not found beside augur-sim; pass --augurd PATH");
  const std::uint32_t domain = choose_domain(o.domain);
  EstimateCollector collector(domain);
  DdsPublisher publisher(domain, "", false, true);
  DaemonProcess daemon(augurd,
                       {"--models", set.dir, "--domain", std::to_string(domain), "--workers", "0",
                        "--recognition", "episodes"},  // the paper's setting: one episode, one behavior
                       (out / "augurd.log").string());
  const bool up = wait_until(
      [&] {
        return collector.loaded_models().size() >= set.names.size() && publisher.track_subscribers() > 0 &&
               collector.estimates_matched();
      },
      30.0);
  std::fprintf(stderr, "augur-sim: experiment on DDS domain %u (loopback), augurd log %s\n", domain,
               (out / "augurd.log").string().c_str());
  if (!up || !daemon.running()) {
    throw SimError(163, (out / "augurd.log").string(), "augurd did not load the model set and match the experiment within 30 s");
  }

  // Simulate: behaviors in name order, each on its own random stream.
  Simulation sim(world, config);
  EpisodeGenerator generator(world, library, config.experiment, o.seed);
  RecordingPublisher sink(publisher);
  std::vector<EpisodeRecord> episodes;
  ProgressBar bar(stderr, library.shapes().size() * o.episodes, "experiment");
  const double sim0 = sim.time();
  for (const auto& shape : library.shapes()) {
    for (std::size_t k = 0; k < o.episodes; ++k) {
      bar.update(episodes.size(), sim.time() - sim0);
      EpisodeRecord record;
      record.spec = generator.next(shape.name);
      record.result = sim.run_episode(record.spec, &sink);
      record.frames = sink.take_frames();
      episodes.push_back(std::move(record));
      collector.drain();
    }
  }
  bar.update(episodes.size(), sim.time() - sim0);
  bar.finish();
  // Every frame was written reliably; wait until augurd's estimates stop coming.
  auto quiet_since = Clock::now();
  while (Clock::now() - quiet_since < std::chrono::milliseconds(1000)) {
    if (collector.drain() > 0) quiet_since = Clock::now();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }

  // Join estimates to episodes by track id and channel.
  const std::string channel = set.encoder.observation_channel();
  std::map<std::uint64_t, std::size_t> episode_of_track;
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    for (const auto id : episodes[i].result.track_ids) episode_of_track[id] = i;
  }
  std::vector<std::vector<const nlohmann::json*>> per_episode(episodes.size());
  for (const auto& e : collector.received()) {
    if (e.at("encoder").get<std::string>() != channel) continue;
    const auto it = episode_of_track.find(e.at("agent_id").get<std::uint64_t>());
    if (it != episode_of_track.end()) per_episode[it->second].push_back(&e);
  }

  // Metrics per behavior, CSVs, the encoder's quality.
  nlohmann::json summary = {{"setting", o.setting},           {"encoder", encoder_name},
                            {"episodes_per_behavior", o.episodes}, {"seed", o.seed},
                            {"behaviors", nlohmann::json::object()}};
  const auto oracle = oracle_percent(library.shapes(), set.encoder, config.experiment.random_start_vertex);
  nlohmann::json curves = {{"models", set.names}, {"behaviors", nlohmann::json::object()}};
  std::vector<std::vector<int>> confusion(set.names.size(), std::vector<int>(set.names.size() + 1, 0));
  std::size_t spurious = 0, missed = 0;
  std::vector<double> latencies;
  for (const auto& shape : library.shapes()) {
    const auto truth_it = std::find(set.names.begin(), set.names.end(), shape.name);
    if (truth_it == set.names.end()) continue;  // a behavior without a model in the set
    const auto truth = static_cast<std::size_t>(truth_it - set.names.begin());
    std::vector<std::vector<std::vector<double>>> episode_curves;
    nlohmann::json from_percent = nlohmann::json::array();
    int from_first = 0;
    std::map<std::string, int> right = {{"25", 0}, {"40", 0}, {"100", 0}};
    int k = 0;
    for (std::size_t i = 0; i < episodes.size(); ++i) {
      if (episodes[i].spec.behavior != shape.name) continue;
      const EpisodeScores scores = join(episodes[i], per_episode[i], set);
      write_episode_csv(out / "episodes" / (shape.name + "-" + std::to_string(k++) + ".csv"), scores, set);
      episode_curves.push_back(likelihood_curve(scores, set.names.size()));
      from_percent.push_back(optional_number(highest_from_percent(episode_curves.back(), truth)));
      from_first += highest_from_first_observation(scores, truth) ? 1 : 0;
      for (auto& [percent, count] : right) {
        const auto best = most_likely_at(scores, std::stod(percent));
        count += best && *best == truth ? 1 : 0;
      }
      const auto final_best = most_likely_at(scores, 100.0);
      ++confusion[truth][final_best ? *final_best : set.names.size()];
      // The encoder against the ideal symbols of this very lap.
      std::vector<int> observed;
      for (const auto& e : scores.events) observed.push_back(e.symbol);
      const IdealSymbols ideal = ideal_symbols(shape, episodes[i].spec.params, set.encoder);
      const SymbolMatch match = match_symbols(ideal.symbols, observed);
      spurious += match.spurious;
      missed += match.missed;
      // Turn k is made at waypoint k + 1; leg progress and the stop symbol have no corner.
      const HeadingChangeParams& params = set.encoder.heading_change;
      std::vector<std::size_t> waypoint_of(ideal.symbols.size(), 0);  // 0: not a turn
      for (std::size_t j = 0, turns = 0; j < ideal.symbols.size(); ++j) {
        const int symbol = ideal.symbols[j];
        if (!params.is_progress_symbol(symbol) && symbol != params.stop_symbol())
          waypoint_of[j] = ++turns;
      }
      for (const auto& [ideal_index, observed_index] : match.pairs) {
        for (const auto& arrival : episodes[i].result.arrivals) {
          if (waypoint_of[ideal_index] != 0 && arrival.index == waypoint_of[ideal_index]) {
            latencies.push_back(scores.events[observed_index].time - arrival.t);
          }
        }
      }
    }
    const auto mean = mean_curve(episode_curves);
    const double n = std::max<double>(1.0, static_cast<double>(episode_curves.size()));
    summary["behaviors"][shape.name] = {
        {"mean_curve_highest_from_percent", optional_number(highest_from_percent(mean, truth))},
        {"episodes_highest_from_percent", from_percent},
        {"highest_from_first_observation", from_first},
        {"posterior_accuracy", {{"25", right["25"] / n}, {"40", right["40"] / n}, {"100", right["100"] / n}}},
        {"oracle_percent", optional_number(oracle.at(shape.name))}};
    curves["behaviors"][shape.name] = {{"mean_curve", mean}};
  }
  const double total = std::max<double>(1.0, static_cast<double>(episodes.size()));
  const nlohmann::json quality = {{"encoder", encoder_name},
                                  {"episodes", episodes.size()},
                                  {"spurious_per_episode", static_cast<double>(spurious) / total},
                                  {"missed_per_episode", static_cast<double>(missed) / total},
                                  {"latency_median_s", quantile(latencies, 0.5)},
                                  {"latency_p95_s", quantile(latencies, 0.95)},
                                  {"estimates_received", collector.received().size()}};
  curves["confusion"] = {{"labels", set.names}, {"counts", confusion}};
  write_file(out / "summary.json", summary.dump(1) + "\n");
  write_file(out / "encoder.json", quality.dump(1) + "\n");
  write_file(out / "curves.json", curves.dump() + "\n");
  // Behaviors named by their first symbol: the oracle percent is at the first corner.
  int first_symbol_names = 0;
  for (const auto& shape : library.shapes()) {
    const auto& v = shape.vertices;
    double perimeter = 0.0, first_leg_longest = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const double leg = norm(v[(i + 1) % v.size()] - v[i]);
      perimeter += leg;
      if (i == 0 || config.experiment.random_start_vertex) first_leg_longest = std::max(first_leg_longest, leg);
    }
    const auto& o = oracle.at(shape.name);
    first_symbol_names += o && *o <= 100.0 * first_leg_longest / perimeter + 1e-6 ? 1 : 0;
  }
  write_file(out / "summary.md", summary_markdown(summary, quality, first_symbol_names));

  if (o.figures) {
    const std::string script = plot_script();
    const std::string command = "/usr/bin/python3 '" + script + "' '" + out.string() + "'";
    if (script.empty() || std::system(command.c_str()) != 0) {
      std::fprintf(stderr, "augur-sim: figures not drawn (needs /usr/bin/python3 with python3-matplotlib; see scripts/setup)\n");
      return 1;
    }
  }
  std::fprintf(stderr, "augur-sim: experiment written to %s (summary.md)\n", out.string().c_str());
  return 0;
}

}  // namespace augur::sim
