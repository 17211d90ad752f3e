// fault_models_system_test.cpp: faults of the models directory with a real augurd and real files
// that change while it runs: the directory replaced by rename while 100 agents stream, a file
// written slowly in pieces, a model deleted while agents use it (domains 160-162).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include "augur/dds/json_views.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

/// The heading-change encoder's default alphabet: 12 turn bins of 30 degrees.
nlohmann::json heading_encoder() { return {{"name", "heading_change"}}; }

/// The names of the models scored in an estimate.
std::set<std::string> scored_models(const nlohmann::json& estimate) {
  std::set<std::string> names;
  for (const auto& score : estimate.at("scores")) names.insert(score.at("model").get<std::string>());
  return names;
}

/// name -> version of the loaded entries of a catalogue, and whether any entry has an error.
std::map<std::string, std::string> loaded_versions(const nlohmann::json& catalog) {
  std::map<std::string, std::string> versions;
  for (const auto& model : catalog.at("models")) {
    if (model.at("status") == "loaded") versions[model.at("name")] = model.at("version");
  }
  return versions;
}
bool has_error(const nlohmann::json& catalog) {
  for (const auto& model : catalog.at("models")) {
    if (!model.at("error").is_null()) return true;
  }
  return false;
}

/// `agents` agents driving squares (1 s legs at 0.5 m/s, then a 90 degree turn), one TrackArray
/// frame per 0.1 s of stamp time every `period` of wall time, from a thread of its own, until
/// destroyed. Each corner is one heading-change event per agent.
class SquareStreamer {
 public:
  SquareStreamer(TestBus& bus, int agents, std::chrono::milliseconds period)
      : thread_([this, &bus, agents, period] {
          for (int frame = 0; !stop_; ++frame) {
            const int leg = frame / 10;
            const double heading = (leg % 4) * M_PI / 2;
            std::vector<TestBus::TrackState> tracks;
            for (int agent = 1; agent <= agents; ++agent) {
              tracks.push_back({static_cast<std::uint64_t>(agent), 0.05 * frame, 0.0,
                                0.5 * std::cos(heading), 0.5 * std::sin(heading)});
            }
            bus.publish_tracks(tracks, 1.0 + 0.1 * frame);
            frames_ = frame + 1;
            std::this_thread::sleep_for(period);
          }
        }) {}
  ~SquareStreamer() {
    stop_ = true;
    thread_.join();
  }
  int frames() const { return frames_; }

 private:
  std::atomic<bool> stop_{false};
  std::atomic<int> frames_{0};
  std::thread thread_;
};

/// Estimates taken during `duration`, by the set of models they scored.
std::map<std::set<std::string>, std::size_t> estimates_by_model_set(
    TestBus& bus, std::chrono::milliseconds duration) {
  std::map<std::set<std::string>, std::size_t> sets;
  for (const auto& estimate : bus.take_estimates(1000000, duration)) ++sets[scored_models(estimate)];
  return sets;
}

// The models directory replaced while 100 agents stream tracks, first atomically (a complete new
// directory swapped with it by renameat2(RENAME_EXCHANGE)), then in two renames (the old one
// moved away, a new one moved in): augurd follows the path, not the old directory, serves the
// new models in one catalogue revision (never half of them), and the estimates keep coming.
TEST(FaultModelsSystem, ModelsDirectoryReplacedByRenameWhileAgentsStream) {
  TempDir root;
  const std::string models = root.file("models");
  fs::create_directory(models);
  write_model(models + "/a.json", {"a", heading_encoder(), 2, 12, 161, 4.0, 0.5, "1.0"});
  write_model(models + "/b.json", {"b", heading_encoder(), 2, 12, 162, 4.0, 0.5, "1.0"});
  Daemon daemon(160, models, kEpisodeMode);
  TestBus bus(160);
  bus.wait_for_daemon();
  const SquareStreamer stream(bus, 100, 40ms);
  const auto first = bus.wait_for_catalog([](const nlohmann::json& c) { return c.at("revision") >= 1; });
  ASSERT_TRUE(first.has_value());
  const std::uint64_t first_revision = first->at("revision");
  ASSERT_TRUE(eventually([&] {
    return estimates_by_model_set(bus, 200ms).count({"a", "b"}) > 0;
  }, 20s)) << daemon.log();

  // 1. A complete new directory (a 2.0 and c; no b) swapped in atomically.
  const std::string next = root.file("models.next");
  fs::create_directory(next);
  write_model(next + "/a.json", {"a", heading_encoder(), 2, 12, 163, 4.0, 0.5, "2.0"});
  write_model(next + "/c.json", {"c", heading_encoder(), 2, 12, 164, 4.0, 0.5, "1.0"});
  ASSERT_EQ(renameat2(AT_FDCWD, next.c_str(), AT_FDCWD, models.c_str(), RENAME_EXCHANGE), 0)
      << std::strerror(errno);
  const std::map<std::string, std::string> swapped{{"a", "2.0"}, {"c", "1.0"}};
  const auto second = bus.wait_for_catalog(
      [&](const nlohmann::json& c) { return loaded_versions(c) == swapped; }, 10s);
  ASSERT_TRUE(second.has_value()) << "the new directory was not loaded\n" << daemon.log();
  EXPECT_EQ(second->at("revision").get<std::uint64_t>(), first_revision + 1)
      << "the swap was published in more than one revision (a half-loaded catalogue)";
  EXPECT_FALSE(has_error(*second));
  // Estimates now come from the new set only; the old directory (now at models.next) is no
  // longer watched: a change there changes nothing.
  std::this_thread::sleep_for(300ms);
  bus.take_estimates(1000000, 100ms);
  const auto after_swap = estimates_by_model_set(bus, 1500ms);
  EXPECT_GT(after_swap.count({"a", "c"}) ? after_swap.at({"a", "c"}) : 0, 50u);
  EXPECT_EQ(after_swap.size(), 1u) << "estimates of another model set after the swap";
  write_model(next + "/d.json", {"d", heading_encoder(), 2, 12, 165, 4.0, 0.5, "1.0"});

  // 2. Replaced in two renames: the directory is missing for a moment, then back.
  const std::string third = root.file("models.third");
  fs::create_directory(third);
  write_model(third + "/b.json", {"b", heading_encoder(), 2, 12, 166, 4.0, 0.5, "3.0"});
  fs::rename(models, root.file("models.old"));
  std::this_thread::sleep_for(300ms);  // models stay loaded while the directory is gone
  fs::rename(third, models);
  const std::map<std::string, std::string> renamed{{"b", "3.0"}};
  const auto fourth = bus.wait_for_catalog(
      [&](const nlohmann::json& c) { return loaded_versions(c) == renamed; }, 10s);
  ASSERT_TRUE(fourth.has_value()) << "the renamed-in directory was not loaded\n" << daemon.log();
  EXPECT_FALSE(has_error(*fourth));
  bus.take_estimates(1000000, 300ms);
  const auto after_rename = estimates_by_model_set(bus, 1500ms);
  EXPECT_GT(after_rename.count({"b"}) ? after_rename.at({"b"}) : 0, 50u);
  EXPECT_EQ(after_rename.size(), 1u);

  EXPECT_TRUE(daemon.process().running()) << daemon.log();
  const nlohmann::json stats = bus.stats();
  EXPECT_EQ(stats.at("agents"), 100);
  EXPECT_EQ(stats.at("model_errors"), 0);
  EXPECT_EQ(stats.at("rejected").at("scoring_failed"), 0);
  EXPECT_THAT(daemon.log(), HasSubstr("was removed, moved or replaced"));
}

// A model file rewritten in place, slowly (ten pieces over two seconds, one open file): augurd
// waits until the writer closes it, so the half-written file is never loaded (no error, no
// flapping), the old version serves throughout, and the complete file is loaded at the end.
// Files linked in (complete at once) load without that wait.
TEST(FaultModelsSystem, FileWrittenSlowlyIsLoadedOnlyWhenComplete) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 171, 4.0, 0.5, "1.0"});
  Daemon daemon(161, models.path(), kEpisodeMode);
  TestBus bus(161);
  bus.wait_for_daemon();

  const std::string text = model_json({"alpha", external_encoder(3), 2, 3, 172, 4.0, 0.5, "2.0"}).dump(2);
  const int fd = ::open(models.file("alpha.json").c_str(), O_WRONLY | O_TRUNC);
  ASSERT_GE(fd, 0);
  const std::size_t piece = text.size() / 10 + 1;
  std::uint64_t sequence = 0;
  bool error_seen = false;
  bool version_changed_early = false;
  for (std::size_t at = 0; at < text.size(); at += piece) {
    const std::string part = text.substr(at, piece);
    ASSERT_EQ(::write(fd, part.data(), part.size()), static_cast<ssize_t>(part.size()));
    // Each piece waits 200 ms (four times the 50 ms debounce): time enough to load a torn file.
    const auto until = std::chrono::steady_clock::now() + 200ms;
    while (std::chrono::steady_clock::now() < until) {
      bus.publish_observation(1, "test", static_cast<std::uint32_t>(sequence % 3), sequence + 1,
                              1.0 + static_cast<double>(sequence));
      ++sequence;
      const auto catalog = bus.wait_for_catalog([](const nlohmann::json&) { return true; }, 50ms);
      if (catalog.has_value()) {
        error_seen = error_seen || has_error(*catalog);
        version_changed_early =
            version_changed_early || loaded_versions(*catalog) != std::map<std::string, std::string>{{"alpha", "1.0"}};
      }
      std::this_thread::sleep_for(20ms);
    }
  }
  ::close(fd);
  EXPECT_FALSE(error_seen) << "a half-written file was loaded\n" << daemon.log();
  EXPECT_FALSE(version_changed_early) << daemon.log();
  const auto loaded = bus.wait_for_catalog(
      [](const nlohmann::json& c) {
        return loaded_versions(c) == std::map<std::string, std::string>{{"alpha", "2.0"}} && !has_error(c);
      },
      10s);
  ASSERT_TRUE(loaded.has_value()) << "the completed file was not loaded\n" << daemon.log();
  // Every observation sent while the file was being written was scored by alpha.
  const auto estimates = bus.take_estimates(sequence, 10s);
  EXPECT_EQ(estimates.size(), sequence);
  for (const auto& estimate : estimates) EXPECT_EQ(scored_models(estimate), std::set<std::string>{"alpha"});
  EXPECT_THAT(daemon.log(), Not(HasSubstr("rejected")));
  EXPECT_EQ(bus.stats().at("model_errors"), 0);

  // A file that arrives complete (a hard link, a symbolic link) is not waited for: there is no
  // writer to close it.
  TempDir elsewhere;
  write_model(elsewhere.file("beta.json"), {"beta", external_encoder(3), 2, 3, 173});
  write_model(elsewhere.file("gamma.json"), {"gamma", external_encoder(3), 2, 3, 174});
  fs::create_hard_link(elsewhere.file("beta.json"), models.file("beta.json"));
  fs::create_symlink(elsewhere.file("gamma.json"), models.file("gamma.json"));
  const auto linked_at = std::chrono::steady_clock::now();
  ASSERT_TRUE(bus.wait_for_catalog(
      [](const nlohmann::json& c) { return loaded_versions(c).size() == 3; }, 10s))
      << daemon.log();
  EXPECT_LT(std::chrono::steady_clock::now() - linked_at, 5s)
      << "linked files waited for a writer that does not exist";
}

/// The newest rt/augur/status sample (JSON) that satisfies `accept`, waiting up to `timeout`.
std::optional<nlohmann::json> wait_for_status(const dds::Participant& participant,
                                              const std::function<bool(const nlohmann::json&)>& accept,
                                              std::chrono::milliseconds timeout) {
  const dds::Qos qos = dds::latest_state_qos();
  const dds_entity_t reader = dds::check(
      dds_create_reader(participant.handle(),
                        participant.topic(&augur_msgs_msg_dds__DaemonStatus__desc, dds::kStatusTopic),
                        qos.get(), nullptr),
      "dds_create_reader(status)");
  std::optional<nlohmann::json> found;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!found.has_value() && std::chrono::steady_clock::now() < deadline) {
    void* samples[1] = {};
    dds_sample_info_t info;
    if (dds_take(reader, samples, &info, 1, 1) > 0) {
      if (info.valid_data) {
        const nlohmann::json status = dds::to_json(*static_cast<const dds::DaemonStatus*>(samples[0]));
        if (accept(status)) found = status;
      }
      dds_return_loan(reader, samples, 1);
    } else {
      std::this_thread::sleep_for(20ms);
    }
  }
  dds_delete(reader);
  return found;
}

// Models deleted while 20 agents use them: each agent's session of the deleted model ends at once
// (not at its next input), rt/augur/status and `augur stats` say so (sessions_ended,
// "model_removed"), the agents go on under the models left, and once the last model of their
// channel is gone their input is counted as unknown_encoder. Nothing fails or crashes.
TEST(FaultModelsSystem, DeletedModelEndsItsSessionsAndTheStatusSaysSo) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 181});
  write_model(models.file("beta.json"), {"beta", external_encoder(3), 2, 3, 182});
  Daemon daemon(162, models.path(), kEpisodeMode);
  TestBus bus(162);
  bus.wait_for_daemon();
  constexpr int kAgents = 20;
  std::uint64_t round = 0;
  auto observe_all = [&] {
    ++round;
    for (int agent = 1; agent <= kAgents; ++agent)
      bus.publish_observation(agent, "test", round % 3, round, static_cast<double>(round));
  };
  observe_all();
  observe_all();
  const auto before = bus.take_estimates(2 * kAgents);
  ASSERT_EQ(before.size(), 2u * kAgents);
  for (const auto& estimate : before) EXPECT_EQ(scored_models(estimate), (std::set<std::string>{"alpha", "beta"}));

  fs::remove(models.file("beta.json"));
  ASSERT_TRUE(bus.wait_for_catalog([](const nlohmann::json& c) { return c.at("models").size() == 1; }));
  // Said on the status topic without any further input from the agents.
  const auto ended = wait_for_status(
      bus.participant(),
      [](const nlohmann::json& s) { return s.at("sessions_ended").value("model_removed", 0) == kAgents; },
      10s);
  ASSERT_TRUE(ended.has_value()) << "rt/augur/status did not report the ended sessions\n" << daemon.log();
  observe_all();
  const auto after = bus.take_estimates(kAgents);
  ASSERT_EQ(after.size(), static_cast<std::size_t>(kAgents));
  for (const auto& estimate : after) {
    EXPECT_EQ(scored_models(estimate), std::set<std::string>{"alpha"});
    EXPECT_EQ(estimate.at("t"), 3) << "the agent's episode went on under the models left";
  }

  fs::remove(models.file("alpha.json"));
  ASSERT_TRUE(bus.wait_for_catalog([](const nlohmann::json& c) { return c.at("models").empty(); }));
  ASSERT_TRUE(wait_for_status(
      bus.participant(),
      [](const nlohmann::json& s) { return s.at("sessions_ended").value("model_removed", 0) == 2 * kAgents; },
      10s));
  observe_all();
  ASSERT_TRUE(eventually([&] {
    return bus.stats().at("rejected").at("unknown_encoder") == kAgents;
  }));
  EXPECT_TRUE(bus.take_estimates(1, 500ms).empty());
  const CommandResult stats = run_cli({"stats", "--domain", "162", "--json"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  const auto counters = nlohmann::json::parse(stats.out);
  EXPECT_EQ(counters.at("sessions_ended").at("model_removed"), 2 * kAgents);
  EXPECT_EQ(counters.at("rejected").at("scoring_failed"), 0);
  EXPECT_EQ(counters.at("agents"), kAgents);
  EXPECT_TRUE(daemon.process().running());
}

}  // namespace
}  // namespace augur::test
