// listener_intake_system_test.cpp: input taken on Cyclone's receive thread (config
// "listener_intake") gives exactly the estimates the ingest thread gives, in order. Domains
// 151-154.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "system_support.hpp"

namespace augur::test {
namespace {

using namespace std::chrono_literals;

constexpr int kObservations = 40;
constexpr int kTrackFrames = 240;  // 4 legs of a square: a turn every 60 frames

/// One augurd and its bus, with listener intake on or off.
struct Instance {
  Instance(std::uint32_t domain, const std::string& models, const std::string& workers,
           bool listener)
      : daemon(domain, models,
               {"--workers", workers, "--listener-intake", listener ? "true" : "false"}),
        bus(domain) {
    bus.wait_for_daemon();
  }
  Daemon daemon;
  TestBus bus;
};

/// Sends `instance` a paced stream (each sample 10 ms after the last, so that augurd is idle
/// when it arrives): observations of agent 7, then a square driven by agent 8. Returns every
/// estimate, in arrival order.
std::vector<nlohmann::json> paced_stream(Instance& instance) {
  for (int i = 0; i < kObservations; ++i) {
    instance.bus.publish_observation(7, "test", static_cast<std::uint32_t>((i * 7) % 4),
                                     static_cast<std::uint64_t>(i + 1), 100.0 + i);
    std::this_thread::sleep_for(10ms);
  }
  const double pi = 3.14159265358979323846;
  for (int f = 0; f < kTrackFrames; ++f) {
    const double heading = (f / 60) * pi / 2;
    instance.bus.publish_tracks({{8, 0, 0, 0.5 * std::cos(heading), 0.5 * std::sin(heading)}},
                                1000.0 + f * 0.05);
    std::this_thread::sleep_for(10ms);
  }
  // Every observation gives an estimate; the square's three turns give three symbols.
  return instance.bus.take_estimates(kObservations + 3, 20s);
}

void expect_same_estimates_with_and_without_the_listener(const std::string& workers,
                                                         std::uint32_t domain) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(4), 3, 4, 41, 5.0});
  write_model(models.file("beta.json"), {"beta", external_encoder(4), 2, 4, 42, 10.0});
  write_model(models.file("square.json"), {"square", {{"name", "heading_change"}}, 2, 12, 51, 4.0});
  Instance with_listener(domain, models.path(), workers, true);
  Instance without(domain + 1, models.path(), workers, false);

  const std::vector<nlohmann::json> listened = paced_stream(with_listener);
  const std::vector<nlohmann::json> threaded = paced_stream(without);
  ASSERT_EQ(threaded.size(), static_cast<std::size_t>(kObservations + 3)) << without.daemon.log();
  ASSERT_EQ(listened.size(), threaded.size()) << with_listener.daemon.log();
  for (std::size_t i = 0; i < threaded.size(); ++i) {
    EXPECT_EQ(listened[i], threaded[i]) << "estimate " << i;
  }
  // The listener took the paced samples; without it, none.
  const auto taken = [](TestBus& bus) {
    return bus.stats().at("samples_taken_on_listener").get<std::uint64_t>();
  };
  EXPECT_GT(taken(with_listener.bus), static_cast<std::uint64_t>(kObservations / 2));
  EXPECT_EQ(taken(without.bus), 0u);
}

TEST(ListenerIntakeSystem, InlineScoringGivesTheSameEstimates) {
  expect_same_estimates_with_and_without_the_listener("0", 151);
}

TEST(ListenerIntakeSystem, WorkersGiveTheSameEstimates) {
  expect_same_estimates_with_and_without_the_listener("2", 153);
}

// A burst, written as fast as the reader takes it, is taken partly on the listener and partly
// by the ingest thread; one agent's estimates still come in its input's order.
TEST(ListenerIntakeSystem, ABurstStaysInOrder) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(4), 3, 4, 41, 5.0});
  for (const std::string workers : {"0", "2"}) {
    Instance instance(workers == "0" ? 151 : 153, models.path(), workers, true);
    constexpr int kBurst = 400;
    for (int i = 0; i < kBurst; ++i) {
      instance.bus.publish_observation(9, "test", static_cast<std::uint32_t>(i % 4),
                                       static_cast<std::uint64_t>(i + 1), 10.0 + i * 0.01);
    }
    const auto estimates = instance.bus.take_estimates(kBurst, 20s);
    ASSERT_EQ(estimates.size(), static_cast<std::size_t>(kBurst)) << instance.daemon.log();
    for (int i = 0; i < kBurst; ++i) {
      const auto& estimate = estimates[static_cast<std::size_t>(i)];
      ASSERT_EQ(estimate.at("symbol"), i % 4) << "workers " << workers << ", estimate " << i;
    }
  }
}

}  // namespace
}  // namespace augur::test
