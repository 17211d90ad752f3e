// continuous_experiment.cpp: `augur-sim experiment --setting continuous`: a continuous run through
// augurd over DDS, scored.
//
// The flow: start augurd on the model set (its own domain, loopback only) -> wait until it lists
// every model as loaded and matches our tracks writer, and our truth reader matches our truth
// writer -> run the continuous simulation, publishing tracks losslessly and each truth segment
// as it ends, draining the detections and the truth segments as they arrive -> wait until every
// segment is in and the detections have stopped -> truth.jsonl, detections.jsonl,
// continuous.json, summary.md and the timelines.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "augur/dds/json_views.hpp"
#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "augur/sim/continuous.hpp"
#include "augur/sim/continuous_metrics.hpp"
#include "augur/sim/daemon_process.hpp"
#include "augur/sim/data_files.hpp"
#include "augur/sim/dds_publisher.hpp"
#include "augur/sim/error.hpp"
#include "augur/sim/experiment.hpp"
#include "augur/sim/experiment_support.hpp"
#include "augur/sim/jsonl_writer.hpp"
#include "augur/sim/model_set.hpp"
#include "augur/sim/progress.hpp"

namespace augur::sim {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_of(const dds::Time& t) {
  return static_cast<double>(t.sec) + 1e-9 * static_cast<double>(t.nanosec);
}

/// A received truth segment: the simulator's agent number beside the instance.
struct ReceivedSegment {
  std::uint32_t agent = 0;
  TrueInstance instance;
};

/// augurd's catalogue and detections, and the simulator's truth segments, over DDS.
class StreamCollector {
 public:
  explicit StreamCollector(std::uint32_t domain) : participant_(domain, "") {
    const dds::Qos lossless = dds::lossless_reader_qos();
    const dds::Qos latest = dds::latest_state_qos();
    detections_ = dds_create_reader(
        participant_.handle(),
        participant_.topic(&augur_msgs_msg_dds__BehaviorDetection__desc, dds::kDetectionsTopic),
        lossless.get(), nullptr);
    truth_ = dds_create_reader(
        participant_.handle(),
        participant_.topic(&augur_msgs_msg_dds__TruthSegment__desc, dds::kTruthTopic),
        lossless.get(), nullptr);
    catalog_ = dds_create_reader(
        participant_.handle(),
        participant_.topic(&augur_msgs_msg_dds__ModelCatalog__desc, dds::kModelsTopic),
        latest.get(), nullptr);
    if (detections_ < 0 || truth_ < 0 || catalog_ < 0)
      throw SimError(141, "dds", "cannot create the continuous experiment's readers");
  }

  /// Models augurd lists as loaded (0 until a catalogue arrives).
  std::size_t loaded_models() {
    void* samples[1] = {nullptr};
    dds_sample_info_t info[1];
    if (dds_read(catalog_, samples, info, 1, 1) == 1 && info[0].valid_data) {
      const nlohmann::json catalog =
          dds::to_json(*static_cast<const dds::ModelCatalog*>(samples[0]));
      loaded_ = 0;
      for (const auto& m : catalog.at("models"))
        loaded_ += m.value("status", "") == "loaded" ? 1 : 0;
    }
    if (samples[0] != nullptr) dds_return_loan(catalog_, samples, 1);
    return loaded_;
  }

  bool truth_matched() const { return matched(truth_); }
  bool detections_matched() const { return matched(detections_); }

  /// Takes every detection and truth segment available now; returns how many detections.
  std::size_t drain() {
    std::size_t detections = 0;
    for (;;) {
      void* samples[64] = {nullptr};
      dds_sample_info_t info[64];
      const int n = dds_take(detections_, samples, info, 64, 64);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (!info[i].valid_data) continue;
        const auto& d = *static_cast<const dds::BehaviorDetection*>(samples[i]);
        nlohmann::json line = dds::to_json(d);
        line.erase("header");
        line["start"] = seconds_of(d.start);
        line["end"] = seconds_of(d.end);
        line["stamp"] = seconds_of(d.header.stamp);
        detection_lines_.push_back(line);
        DetectionSample sample;
        sample.agent_id = d.agent_id;
        sample.behavior = d.behavior != nullptr ? d.behavior : "";
        sample.hypothesis = d.hypothesis;
        sample.state = d.state != nullptr ? d.state : "";
        sample.start = seconds_of(d.start);
        sample.end = seconds_of(d.end);
        sample.stamp = seconds_of(d.header.stamp);
        detections_received_.push_back(sample);
      }
      dds_return_loan(detections_, samples, n);
      detections += static_cast<std::size_t>(n);
    }
    for (;;) {
      void* samples[64] = {nullptr};
      dds_sample_info_t info[64];
      const int n = dds_take(truth_, samples, info, 64, 64);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (!info[i].valid_data) continue;
        const auto& s = *static_cast<const dds::TruthSegment*>(samples[i]);
        segments_.push_back({s.agent,
                             {s.track_id, s.behavior != nullptr ? s.behavior : "",
                              seconds_of(s.start), seconds_of(s.end)}});
      }
      dds_return_loan(truth_, samples, n);
    }
    return detections;
  }

  const std::vector<nlohmann::json>& detection_lines() const { return detection_lines_; }
  const std::vector<DetectionSample>& detections() const { return detections_received_; }
  const std::vector<ReceivedSegment>& segments() const { return segments_; }

 private:
  static bool matched(dds_entity_t reader) {
    dds_subscription_matched_status_t status{};
    return dds_get_subscription_matched_status(reader, &status) == 0 && status.current_count > 0;
  }

  dds::Participant participant_;
  dds_entity_t detections_ = 0, truth_ = 0, catalog_ = 0;
  std::size_t loaded_ = 0;
  std::vector<nlohmann::json> detection_lines_;
  std::vector<DetectionSample> detections_received_;
  std::vector<ReceivedSegment> segments_;
};

/// Publishes each frame's tracks and each truth segment; counts the segments sent.
class StreamPublisher : public FrameSink {
 public:
  explicit StreamPublisher(DdsPublisher& publisher) : publisher_(publisher) {}
  void frame(const Frame& f) override { publisher_.publish_tracks(f.t, *f.tracks); }
  void segment(const TruthSegment& s) override {
    publisher_.publish_segment(s);
    ++segments_sent;
  }
  std::size_t segments_sent = 0;

 private:
  DdsPublisher& publisher_;
};

std::string number_text(const nlohmann::json& v, const char* format) {
  if (v.is_null()) return "–";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format, v.get<double>());
  return buffer;
}

std::string summary_markdown(const nlohmann::json& m, const ExperimentOptions& o,
                             const std::string& world, const std::string& encoder) {
  std::string md =
      "# Continuous recognition: " + std::to_string(o.agents) + " agents, " + world + " world\n\n";
  char line[512];
  std::snprintf(line, sizeof line,
                "%.0f simulated minutes, seed %llu, model set `%s`. %d true behavior instances, "
                "%zu detection "
                "samples, %d confirmed detections, %d identity switches.\n\n",
                o.minutes, static_cast<unsigned long long>(o.seed), encoder.c_str(),
                m["true_instances"].get<int>(), m["detection_samples"].get<std::size_t>(),
                m["detections"].get<int>(), m["identity_switches"].get<int>());
  md += line;
  if (m["detection_samples"].get<std::size_t>() == 0)
    md += "augurd published no detections (an augurd without spotting scores F1 0, recall 0).\n\n";
  md +=
      "| behavior | true | detected | F1@0.10 | F1@0.25 | F1@0.50 | precision | recall | false / "
      "agent / 10 min | "
      "median delay (s) |\n|---|---|---|---|---|---|---|---|---|---|\n";
  const auto row = [&](const std::string& name, const nlohmann::json& f) {
    md += "| " + name + " | " + std::to_string(f["true_instances"].get<int>()) + " | " +
          std::to_string(f["detections"].get<int>()) + " | " +
          number_text(f["f1_at"]["0.10"], "%.2f") + " | " +
          number_text(f["f1_at"]["0.25"], "%.2f") + " | " +
          number_text(f["f1_at"]["0.50"], "%.2f") + " | " + number_text(f["precision"], "%.2f") +
          " | " + number_text(f["recall"], "%.2f") + " | " +
          number_text(f["false_per_10min"], "%.2f") + " | " + number_text(f["delay_s"], "%.1f") +
          " |\n";
  };
  for (const auto& [name, f] : m["per_behavior"].items()) row(name, f);
  row("**all**", m);
  md +=
      "\nSegmental F1 as in MS-TCN: a confirmed detection is a true positive when its IoU with a "
      "true instance "
      "of the same behavior on the same track id is at least the threshold, each true instance "
      "matched at most "
      "once; `none` is never scored. Delay: confirmation time minus the true end, median over the "
      "true "
      "positives at IoU 0.50. The raw inputs are truth.jsonl and detections.jsonl.\n";
  return md;
}

}  // namespace

int run_continuous_experiment(const ExperimentOptions& o) {
  const World world = World::load(resolve_world(o.world));
  const BehaviorLibrary library =
      BehaviorLibrary::load(o.behaviors_file.empty() ? default_behaviors_file() : o.behaviors_file);
  SimConfig base;
  if (!o.config_file.empty()) base.apply_file(o.config_file);
  // Continuous mode draws its own start vertices; only the noise scale is the setting's here.
  const SimConfig config = base.with_noise_scaled(o.noise_scale.value_or(1.0));
  const std::string encoder_name = o.encoder.empty() ? kDefaultEncoder : o.encoder;
  const ModelSet set =
      load_model_set(o.models_dir.empty() ? default_models_dir(encoder_name) : o.models_dir);
  ContinuousSimulation sim(world, library, config, o.agents, o.seed);  // checks --agents first

  const fs::path out(o.out_dir);
  std::error_code error;
  fs::create_directories(out, error);
  if (error) throw SimError(164, o.out_dir, error.message());

  const std::string augurd = o.augurd.empty() ? find_augurd() : o.augurd;
  if (augurd.empty())
    throw SimError(161, "augurd", "not found beside augur-sim; pass --augurd PATH");
  const std::uint32_t domain = choose_domain(o.domain);
  StreamCollector collector(domain);
  DdsPublisher publisher(domain, "", false, true);
  DaemonProcess daemon(augurd,
                       {"--models", set.dir, "--domain", std::to_string(domain), "--workers", "0",
                        "--recognition", "continuous"},  // spotting: no episode boundaries
                       (out / "augurd.log").string());
  const bool up = wait_until(
      [&] {
        return collector.loaded_models() >= set.names.size() && publisher.track_subscribers() > 0 &&
               collector.truth_matched();
      },
      30.0);
  std::fprintf(stderr,
               "augur-sim: continuous experiment on DDS domain %u (loopback), augurd log %s\n",
               domain, (out / "augurd.log").string().c_str());
  if (!up || !daemon.running())
    throw SimError(163, (out / "augurd.log").string(),
                   "augurd did not load the model set and match the experiment within 30 s");
  // An augurd with spotting has a detections writer: match it before the first track, so no
  // detection is lost. One without publishes none; the run goes on after 3 s.
  const bool detections_matched = wait_until([&] { return collector.detections_matched(); }, 3.0);
  if (!detections_matched)
    std::fprintf(stderr, "augur-sim: augurd publishes no %s; every figure will be 0\n",
                 dds::kDetectionsTopic);

  StreamPublisher sink(publisher);
  const std::size_t minutes = static_cast<std::size_t>(std::ceil(o.minutes));
  ProgressBar bar(stderr, minutes, "experiment", "minutes");
  const double sim0 = sim.time();
  long shown = -1;
  const auto hook = [&](double t) {
    if (static_cast<long>((t - sim0) / 10.0) != shown) {  // every 10 simulated seconds
      shown = static_cast<long>((t - sim0) / 10.0);
      bar.update(static_cast<std::size_t>((t - sim0) / 60.0), t - sim0);
      collector.drain();
    }
    return true;
  };
  const ContinuousSummary summary = sim.run(60.0 * o.minutes, &sink, hook);
  bar.update(minutes, sim.time() - sim0);
  bar.finish();
  // Every segment was written reliably: wait for all of them, then until detections stop.
  wait_until(
      [&] {
        collector.drain();
        return collector.segments().size() >= sink.segments_sent;
      },
      10.0);
  auto quiet_since = Clock::now();
  while (Clock::now() - quiet_since < std::chrono::milliseconds(1000)) {
    if (collector.drain() > 0) quiet_since = Clock::now();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (collector.segments().size() != sink.segments_sent) {
    std::fprintf(stderr, "augur-sim: %zu of %zu truth segments arrived over DDS\n",
                 collector.segments().size(), sink.segments_sent);
  }

  // truth.jsonl: one line per true instance as it arrived over DDS; agent_id is the track id.
  std::vector<TrueInstance> truth;
  std::string truth_text;
  for (const auto& s : collector.segments()) {
    truth.push_back(s.instance);
    truth_text += nlohmann::json{{"agent_id", s.instance.agent_id},
                                 {"agent", s.agent},
                                 {"behavior", s.instance.behavior},
                                 {"start", s.instance.start},
                                 {"end", s.instance.end}}
                      .dump() +
                  "\n";
  }
  write_file(out / "truth.jsonl", truth_text);
  std::string detections_text;
  for (const auto& line : collector.detection_lines()) detections_text += line.dump() + "\n";
  write_file(out / "detections.jsonl", detections_text);

  std::vector<std::string> behaviors;
  for (const auto& shape : library.shapes()) behaviors.push_back(shape.name);
  nlohmann::json metrics =
      continuous_metrics(truth, collector.detections(), behaviors, o.agents,
                         summary.t_end - summary.t_start, summary.identity_switches());
  metrics["setting"] = "continuous";
  metrics["world"] = world.name();
  metrics["seed"] = o.seed;
  metrics["minutes"] = o.minutes;
  metrics["encoder"] = encoder_name;
  metrics["detections_writer_matched"] = detections_matched;
  metrics["truth_segments_sent"] = sink.segments_sent;
  metrics["truth_segments_received"] = collector.segments().size();
  metrics["simulation"] = summary_json(summary);
  write_file(out / "continuous.json", metrics.dump(1) + "\n");
  write_file(out / "summary.md", summary_markdown(metrics, o, world.name(), encoder_name));

  if (o.figures) {
    if (!run_plot_script("plot_continuous.py", {out.string()})) {
      std::fprintf(
          stderr,
          "augur-sim: timelines not drawn (needs /usr/bin/python3 with python3-matplotlib; see "
          "scripts/setup)\n");
      return 1;
    }
  }
  std::fprintf(stderr,
               "augur-sim: F1@0.50 %.2f (precision %.2f, recall %.2f), %d identity switches; "
               "written to %s\n",
               metrics["f1"].get<double>(), metrics["precision"].get<double>(),
               metrics["recall"].get<double>(), summary.identity_switches(), out.string().c_str());
  return 0;
}

}  // namespace augur::sim
