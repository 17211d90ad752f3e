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
#include "augur/sim/experiment_summary.hpp"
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

// ---- Joining estimates to episodes --------------------------------------------------------

/// A scored episode: what augurd saw of one track of one lap. A track that is lost and found
/// again is two episodes, exactly as augurd sees two agents (when it answered on both).
struct ScoredEpisode {
  std::size_t lap = 0;
  EpisodeScores scores;
};

struct Joined {
  std::vector<ScoredEpisode> episodes;  ///< laps in order, each lap's tracks in id order
  std::size_t unmatched_agent = 0;      ///< estimates for a track id that followed no lap
  std::size_t unmatched_frame = 0;      ///< estimates stamped with no frame of their lap
};

EventScores event_scores(const nlohmann::json& estimate, double percent, const ModelSet& set) {
  EventScores event;
  event.time = stamp_seconds(estimate);
  event.percent = percent;
  event.symbol = estimate.at("symbol").get<int>();
  const std::size_t m = set.names.size();
  event.likelihood.assign(m, 0.0);
  event.log_p.assign(m, -std::numeric_limits<double>::infinity());
  event.posterior.assign(m, 0.0);
  for (const auto& s : estimate.at("scores")) {
    const auto pos = std::find(set.names.begin(), set.names.end(), s.at("model").get<std::string>());
    if (pos == set.names.end()) continue;
    const auto k = static_cast<std::size_t>(pos - set.names.begin());
    event.likelihood[k] = s.at("likelihood").get<double>();
    event.log_p[k] = number_or_neg_inf(s.at("log_p"));
    event.posterior[k] = s.at("posterior").get<double>();
  }
  return event;
}

Joined join(const std::vector<EpisodeRecord>& laps, const std::vector<nlohmann::json>& estimates,
            const ModelSet& set) {
  Joined joined;
  std::map<std::uint64_t, std::size_t> episode_of_track;
  for (std::size_t lap = 0; lap < laps.size(); ++lap) {
    for (const auto id : laps[lap].result.track_ids) {
      episode_of_track[id] = joined.episodes.size();
      joined.episodes.push_back({lap, {laps[lap].spec.behavior, {}}});
    }
    if (laps[lap].result.track_ids.empty()) joined.episodes.push_back({lap, {laps[lap].spec.behavior, {}}});
  }
  const std::string channel = set.encoder.observation_channel();
  for (const auto& e : estimates) {
    if (e.at("encoder").get<std::string>() != channel) continue;
    const auto it = episode_of_track.find(e.at("agent_id").get<std::uint64_t>());
    if (it == episode_of_track.end()) {
      ++joined.unmatched_agent;
      continue;
    }
    ScoredEpisode& episode = joined.episodes[it->second];
    const auto& frames = laps[episode.lap].frames;
    const double time = stamp_seconds(e);
    const auto frame = std::lower_bound(frames.begin(), frames.end(), std::make_pair(time - 1e-6, 0.0));
    if (frame == frames.end() || std::abs(frame->first - time) >= 1e-5) {
      ++joined.unmatched_frame;
      continue;
    }
    episode.scores.events.push_back(event_scores(e, frame->second, set));
  }
  // A track augurd never answered on (a few frames before the agent was found again) is no
  // episode; a lap with no answer at all is one episode, answered "none".
  std::vector<bool> answered(laps.size(), false);
  for (const auto& episode : joined.episodes) answered[episode.lap] = answered[episode.lap] || !episode.scores.events.empty();
  std::vector<ScoredEpisode> kept;
  std::vector<bool> kept_lap(laps.size(), false);
  for (auto& episode : joined.episodes) {
    if (episode.scores.events.empty() && (answered[episode.lap] || kept_lap[episode.lap])) continue;
    kept_lap[episode.lap] = true;
    std::sort(episode.scores.events.begin(), episode.scores.events.end(),
              [](const EventScores& a, const EventScores& b) { return a.time < b.time; });
    kept.push_back(std::move(episode));
  }
  joined.episodes = std::move(kept);
  return joined;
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

// ---- One seed ------------------------------------------------------------------------------

/// What the simulator and augurd produced on one seed.
struct SeedRun {
  std::vector<EpisodeRecord> laps;
  std::vector<nlohmann::json> estimates;
};

/// Starts augurd on its own domain, drives every behavior × episodes on `seed` and collects every
/// estimate augurd wrote. augurd.log goes into `dir`.
SeedRun simulate_seed(const ExperimentOptions& o, std::uint64_t seed, const World& world,
                      const BehaviorLibrary& library, const SimConfig& config, const ModelSet& set,
                      const fs::path& dir) {
  // augurd scoring inline (workers 0) so no estimate waits on a queue.
  const std::string augurd = o.augurd.empty() ? find_augurd() : o.augurd;
  if (augurd.empty()) throw SimError(161, "augurd", "not found beside augur-sim; pass --augurd PATH");
  const std::uint32_t domain = choose_domain(o.domain);
  EstimateCollector collector(domain);
  DdsPublisher publisher(domain, "", false, true);
  DaemonProcess daemon(augurd,
                       {"--models", set.dir, "--domain", std::to_string(domain), "--workers", "0",
                        "--recognition", "episodes"},  // the paper's setting: one episode, one behavior
                       (dir / "augurd.log").string());
  const bool up = wait_until(
      [&] {
        return collector.loaded_models().size() >= set.names.size() && publisher.track_subscribers() > 0 &&
               collector.estimates_matched();
      },
      30.0);
  std::fprintf(stderr, "augur-sim: seed %llu on DDS domain %u (loopback), augurd log %s\n",
               static_cast<unsigned long long>(seed), domain, (dir / "augurd.log").string().c_str());
  if (!up || !daemon.running()) {
    throw SimError(163, (dir / "augurd.log").string(), "augurd did not load the model set and match the experiment within 30 s");
  }
  // Behaviors in name order, each on its own random stream.
  Simulation sim(world, config);
  EpisodeGenerator generator(world, library, config.experiment, seed);
  RecordingPublisher sink(publisher);
  SeedRun run;
  ProgressBar bar(stderr, library.shapes().size() * o.episodes, "seed " + std::to_string(seed));
  const double sim0 = sim.time();
  for (const auto& shape : library.shapes()) {
    for (std::size_t k = 0; k < o.episodes; ++k) {
      bar.update(run.laps.size(), sim.time() - sim0);
      EpisodeRecord record;
      record.spec = generator.next(shape.name);
      record.result = sim.run_episode(record.spec, &sink);
      record.frames = sink.take_frames();
      run.laps.push_back(std::move(record));
      collector.drain();
    }
  }
  bar.update(run.laps.size(), sim.time() - sim0);
  bar.finish();
  // Every frame was written reliably; wait until augurd's estimates stop coming.
  auto quiet_since = Clock::now();
  while (Clock::now() - quiet_since < std::chrono::milliseconds(1000)) {
    if (collector.drain() > 0) quiet_since = Clock::now();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  run.estimates = collector.received();
  return run;
}

/// The encoder's symbols on one lap (all its tracks) against the ideal symbols of that very lap.
void score_encoder(const EpisodeRecord& lap, const std::vector<const EventScores*>& events,
                   const BehaviorShape& shape, const EncoderSpec& encoder, const OracleSetup& setup,
                   SeedFigures& figures) {
  std::vector<int> observed;
  for (const EventScores* e : events) observed.push_back(e->symbol);
  IdealSymbols ideal = ideal_symbols(shape, lap.spec.params, encoder, setup);
  if (encoder.feature_based()) {
    // Feature events carry no symbol: they are matched as events, in order.
    std::fill(ideal.symbols.begin(), ideal.symbols.end(), 0);
    std::fill(observed.begin(), observed.end(), 0);
  }
  const SymbolMatch match = match_symbols(ideal.symbols, observed);
  figures.spurious += match.spurious;
  figures.missed += match.missed;
  // Turn k is made at waypoint k + 1; leg progress and the stop symbol have no corner.
  const TrackEncoderParams& params = encoder.track;
  std::vector<std::size_t> waypoint_of(ideal.symbols.size(), 0);  // 0: not a turn
  for (std::size_t j = 0, turns = 0; j < ideal.symbols.size(); ++j) {
    if (encoder.feature_based() || params.is_turn_symbol(ideal.symbols[j])) waypoint_of[j] = ++turns;
  }
  for (const auto& [ideal_index, observed_index] : match.pairs) {
    for (const auto& arrival : lap.result.arrivals) {
      if (waypoint_of[ideal_index] != 0 && arrival.index == waypoint_of[ideal_index]) {
        figures.latencies.push_back(events[observed_index]->time - arrival.t);
      }
    }
  }
}

/// The paper's measures on one seed; each episode's CSV goes into `dir`/episodes.
SeedFigures score_seed(const SeedRun& run, std::uint64_t seed, const BehaviorLibrary& library,
                       const ModelSet& set, const OracleSetup& setup, const fs::path& dir) {
  const Joined joined = join(run.laps, run.estimates, set);
  SeedFigures figures;
  figures.seed = seed;
  figures.laps = run.laps.size();
  figures.estimates_received = run.estimates.size();
  figures.estimates_unmatched_agent = joined.unmatched_agent;
  figures.estimates_unmatched_frame = joined.unmatched_frame;
  figures.confusion.assign(set.names.size(), std::vector<int>(set.names.size() + 1, 0));
  for (const auto& shape : library.shapes()) {
    const auto truth_it = std::find(set.names.begin(), set.names.end(), shape.name);
    if (truth_it == set.names.end()) continue;  // a behavior without a model in the set
    const auto truth = static_cast<std::size_t>(truth_it - set.names.begin());
    BehaviorSeedFigures& b = figures.behaviors[shape.name];
    std::vector<std::vector<std::vector<double>>> curves;
    std::map<int, int> right = {{25, 0}, {40, 0}, {100, 0}};
    for (const ScoredEpisode& episode : joined.episodes) {
      if (run.laps[episode.lap].spec.behavior != shape.name) continue;
      write_episode_csv(dir / "episodes" / (shape.name + "-" + std::to_string(b.episodes) + ".csv"), episode.scores, set);
      ++b.episodes;
      curves.push_back(likelihood_curve(episode.scores, set.names.size()));
      b.episodes_highest_from.push_back(highest_from_percent(curves.back(), truth));
      b.episodes_highest_from_first += highest_from_first_observation(episode.scores, truth) ? 1 : 0;
      for (auto& [percent, count] : right) {
        const auto best = most_likely_at(episode.scores, percent);
        count += best && *best == truth ? 1 : 0;
      }
      const auto final_best = most_likely_at(episode.scores, 100.0);
      ++figures.confusion[truth][final_best ? *final_best : set.names.size()];
    }
    for (const auto& [percent, count] : right) {
      b.accuracy[percent] = static_cast<double>(count) / std::max<double>(1.0, static_cast<double>(b.episodes));
    }
    b.mean_curve = mean_curve(curves);
    for (std::size_t lap = 0; lap < run.laps.size(); ++lap) {
      if (run.laps[lap].spec.behavior != shape.name) continue;
      b.laps_split += run.laps[lap].result.track_ids.size() > 1 ? 1 : 0;
      std::vector<const EventScores*> events;
      for (const ScoredEpisode& episode : joined.episodes) {
        if (episode.lap != lap) continue;
        for (const auto& e : episode.scores.events) events.push_back(&e);
      }
      std::sort(events.begin(), events.end(), [](const EventScores* a, const EventScores* b) { return a->time < b->time; });
      score_encoder(run.laps[lap], events, shape, set.encoder, setup, figures);
    }
  }
  return figures;
}

void write_summary(const fs::path& dir, const ExperimentSummary& summary) {
  write_file(dir / "summary.json", summary_json(summary).dump(1) + "\n");
  write_file(dir / "encoder.json", encoder_json(summary).dump(1) + "\n");
  write_file(dir / "curves.json", curves_json(summary).dump() + "\n");
  write_file(dir / "summary.md", summary_markdown(summary));
}

}  // namespace

std::vector<std::uint64_t> experiment_seeds(const ExperimentOptions& o) {
  if (!o.seeds.empty()) return o.seeds;
  std::vector<std::uint64_t> seeds;
  for (std::size_t k = 0; k < std::max<std::size_t>(1, o.runs); ++k) seeds.push_back(o.seed + k);
  return seeds;
}

ExperimentSummary run_lap_experiment(const ExperimentOptions& o) {
  const World world = World::load(resolve_world(o.world));
  const BehaviorLibrary library = BehaviorLibrary::load(o.behaviors_file.empty() ? default_behaviors_file() : o.behaviors_file);
  SimConfig base;
  if (!o.config_file.empty()) base.apply_file(o.config_file);
  const SimConfig config = experiment_setting(base, o.setting, o.noise_scale);
  const std::string encoder_name = o.encoder.empty() ? kDefaultEncoder : o.encoder;
  const ModelSet set = load_model_set(o.models_dir.empty() ? default_models_dir(encoder_name) : o.models_dir);
  const std::vector<std::uint64_t> seeds = experiment_seeds(o);

  ExperimentDescription description;
  description.setting = o.setting;
  description.encoder = encoder_name;
  description.noise_scale = o.noise_scale.value_or(default_noise_scale(o.setting));
  description.episodes_per_behavior = o.episodes;
  description.models = set.names;
  const OracleSetup oracle = oracle_setup(config, library);
  description.oracle_percent = oracle_percent(library.shapes(), set.encoder, oracle);

  const fs::path out(o.out_dir);
  std::vector<SeedFigures> figures;
  for (const auto seed : seeds) {
    // One seed writes into out_dir itself; several, each into seed-<s>/ with its own summary.
    const fs::path dir = seeds.size() == 1 ? out : out / ("seed-" + std::to_string(seed));
    std::error_code error;
    fs::create_directories(dir / "episodes", error);
    if (error) throw SimError(164, dir.string(), error.message());
    const SeedRun run = simulate_seed(o, seed, world, library, config, set, dir);
    figures.push_back(score_seed(run, seed, library, set, oracle, dir));
    if (seeds.size() > 1) write_summary(dir, summarize(description, {figures.back()}));
  }
  const ExperimentSummary summary = summarize(description, figures);
  write_summary(out, summary);
  return summary;
}

int run_experiment(const ExperimentOptions& o) {
  if (o.setting == "continuous") return run_continuous_experiment(o);
  const ExperimentSummary summary = run_lap_experiment(o);
  const fs::path out(o.out_dir);
  if (o.figures && !run_plot_script("plot_experiment.py", {out.string()})) {
    std::fprintf(stderr, "augur-sim: figures not drawn (needs /usr/bin/python3 with python3-matplotlib; see scripts/setup)\n");
    return 1;
  }
  std::fprintf(stderr, "augur-sim: experiment written to %s (summary.md); right at 100 %%: %.3f\n",
               out.string().c_str(), summary.accuracy_100.mean);
  return 0;
}

}  // namespace augur::sim
