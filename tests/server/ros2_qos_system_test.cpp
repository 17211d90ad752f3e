// ros2_qos_system_test.cpp: ROS 2 publishers as they are: sensor-data (best effort) and reliable,
// at once.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <thread>

#include "augur/core/algorithms.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

/// A second publisher in the test process with ROS 2's sensor-data QoS (best effort, keep-last
/// 5), as `rclcpp::SensorDataQoS()` creates it, on the same topics as TestBus's reliable one.
class SensorDataPublisher {
 public:
  explicit SensorDataPublisher(const dds::Participant& participant) {
    const dds::Qos qos = dds::ros2_sensor_data_qos();
    tracks_ = dds::check(dds_create_writer(participant.handle(),
                                           participant.topic(&augur_msgs_msg_dds__TrackArray__desc,
                                                             dds::kTracksTopic),
                                           qos.get(), nullptr),
                         "writer(tracks)");
    observations_ = dds::check(
        dds_create_writer(
            participant.handle(),
            participant.topic(&augur_msgs_msg_dds__ObservationArray__desc, dds::kObservationsTopic),
            qos.get(), nullptr),
        "writer(observations)");
  }
  bool matched() const {
    dds_publication_matched_status_t tracks{}, observations{};
    dds_get_publication_matched_status(tracks_, &tracks);
    dds_get_publication_matched_status(observations_, &observations);
    return tracks.current_count > 0 && observations.current_count > 0;
  }
  void track(std::uint64_t agent, double vx, double vy, double stamp_s) const {
    dds::Track track{};
    track.agent_id = agent;
    track.vx = vx;
    track.vy = vy;
    dds::TrackArray frame{};
    frame.header.stamp = stamp_of(stamp_s);
    frame.header.frame_id = const_cast<char*>("map");
    frame.tracks._buffer = &track;
    frame.tracks._length = frame.tracks._maximum = 1;
    dds::check_status(dds_write(tracks_, &frame), "dds_write(tracks)");
  }
  void observation(std::uint64_t agent, std::uint32_t symbol, std::uint64_t sequence_number,
                   double stamp_s) const {
    dds::Observation observation{};
    observation.agent_id = agent;
    observation.encoder = const_cast<char*>("test");
    observation.symbol = symbol;
    observation.sequence_number = sequence_number;
    observation.stamp = stamp_of(stamp_s);
    dds::ObservationArray batch{};
    batch.header.stamp = observation.stamp;
    batch.header.frame_id = const_cast<char*>("test");
    batch.observations._buffer = &observation;
    batch.observations._length = batch.observations._maximum = 1;
    dds::check_status(dds_write(observations_, &batch), "dds_write(observations)");
  }

 private:
  static dds::Time stamp_of(double stamp_s) {
    const long long nanoseconds = std::llround(stamp_s * 1e9);
    return dds::Time{static_cast<int32_t>(nanoseconds / 1000000000),
                     static_cast<uint32_t>(nanoseconds % 1000000000)};
  }
  dds_entity_t tracks_ = 0;
  dds_entity_t observations_ = 0;
};

/// Estimates grouped by agent, in arrival order.
std::map<std::uint64_t, std::vector<nlohmann::json>> by_agent(
    const std::vector<nlohmann::json>& estimates) {
  std::map<std::uint64_t, std::vector<nlohmann::json>> agents;
  for (const auto& estimate : estimates)
    agents[estimate.at("agent_id").get<std::uint64_t>()].push_back(estimate);
  return agents;
}

void expect_no_rejections(const nlohmann::json& stats) {
  for (const auto& [reason, count] : stats.at("rejected").items()) EXPECT_EQ(count, 0) << reason;
}

// A sensor-data (best-effort) publisher and a reliable one feed the same topic at once: both
// are matched, both agents' tracks are encoded and scored, and no track is read twice (each
// agent gets exactly one estimate per corner of its square, t = 1..4, and no track is rejected
// as a repeated stamp).
TEST(Ros2QosSystem, BestEffortAndReliableTrackPublishersShareTheTopic) {
  TempDir models;
  const ModelSpec square{"square", {{"name", "heading_change"}}, 2, 12, 51, 4.0};
  write_model(models.file("square.json"), square);
  Daemon daemon(100, models.path(), {"--workers", "2"});
  TestBus bus(100);
  bus.wait_for_daemon();
  SensorDataPublisher sensor(bus.participant());
  ASSERT_TRUE(eventually([&] { return sensor.matched(); }))
      << "a best-effort writer must match augurd";
  // Best effort may lose what arrives before augurd has seen the writer: probe until it counts.
  double probe_stamp = 1.0;
  ASSERT_TRUE(eventually([&] {
    sensor.track(900, 0, 0, probe_stamp += 0.05);
    return bus.stats().at("tracks_received").get<int>() > 0;
  })) << daemon.log();
  const int probes = bus.stats().at("tracks_received").get<int>();

  constexpr double kSpeed = 0.5, kPi = 3.14159265358979323846;
  int frames = 0;
  double t = 1000.0;
  for (int leg = 0; leg < 5; ++leg) {
    const double vx = kSpeed * std::cos(leg * kPi / 2), vy = kSpeed * std::sin(leg * kPi / 2);
    for (int i = 0; i < 80; ++i, t += 0.05, ++frames) {
      bus.publish_tracks({{1, 0, 0, vx, vy}}, t);  // reliable
      sensor.track(2, vx, vy, t);                  // best effort
      std::this_thread::sleep_for(1ms);            // a sensor's pace, not a burst
    }
  }
  const auto agents = by_agent(bus.take_estimates(100, 3s));
  const Hmm hmm = model_hmm(square);
  for (std::uint64_t agent : {1u, 2u}) {
    ASSERT_EQ(agents.count(agent), 1u) << "no estimate for agent " << agent << "\n" << daemon.log();
    const auto& estimates = agents.at(agent);
    ASSERT_EQ(estimates.size(), 4u) << "agent " << agent;
    for (std::size_t i = 0; i < estimates.size(); ++i) {
      EXPECT_EQ(estimates[i].at("t"), i + 1);
      EXPECT_EQ(estimates[i].at("symbol"), 3);
      EXPECT_NEAR(estimates[i].at("scores")[0].at("log_p").get<double>(),
                  log_likelihood(hmm, std::vector<int>(i + 1, 3)), 1e-9);
    }
  }
  const nlohmann::json stats = bus.stats();
  EXPECT_EQ(stats.at("tracks_received").get<int>(), probes + 2 * frames);
  expect_no_rejections(stats);
}

// The same for observations: a best-effort and a reliable publisher of symbols, scored once
// each, against the batch log-likelihood (inline scoring: --workers 0).
TEST(Ros2QosSystem, BestEffortAndReliableObservationPublishersShareTheTopic) {
  TempDir models;
  const ModelSpec alpha{"alpha", external_encoder(4), 3, 4, 101, 10.0};
  write_model(models.file("alpha.json"), alpha);
  Daemon daemon(101, models.path(), {"--workers", "0", "--recognition", "episodes"});
  TestBus bus(101);
  bus.wait_for_daemon();
  SensorDataPublisher sensor(bus.participant());
  ASSERT_TRUE(eventually([&] { return sensor.matched(); }));
  std::uint64_t probe_sequence = 0;
  ASSERT_TRUE(eventually([&] {
    ++probe_sequence;
    sensor.observation(900, 0, probe_sequence, static_cast<double>(probe_sequence));
    return bus.stats().at("observations_received").get<int>() > 0;
  })) << daemon.log();
  bus.take_estimates(1000, 300ms);  // the probe's

  const std::vector<int> symbols{1, 3, 0, 0, 2, 1, 1, 3, 2, 0};
  for (std::size_t i = 0; i < symbols.size(); ++i) {
    const auto symbol = static_cast<std::uint32_t>(symbols[i]);
    bus.publish_observation(3, "test", symbol, i + 1, 10.0 + i);  // reliable
    sensor.observation(4, symbol, i + 1, 10.0 + i);               // best effort
    std::this_thread::sleep_for(2ms);
  }
  const auto agents = by_agent(bus.take_estimates(100, 2s));
  const Hmm hmm = model_hmm(alpha);
  for (std::uint64_t agent : {3u, 4u}) {
    ASSERT_EQ(agents.count(agent), 1u) << daemon.log();
    const auto& estimates = agents.at(agent);
    ASSERT_EQ(estimates.size(), symbols.size()) << "agent " << agent << "\n" << daemon.log();
    for (std::size_t t = 1; t <= symbols.size(); ++t) {
      EXPECT_EQ(estimates[t - 1].at("t"), t);
      EXPECT_NEAR(estimates[t - 1].at("scores")[0].at("log_p").get<double>(),
                  log_likelihood(hmm, std::vector<int>(symbols.begin(),
                                                       symbols.begin() + static_cast<long>(t))),
                  1e-9);
    }
  }
  expect_no_rejections(bus.stats());
}

}  // namespace
}  // namespace augur::test
