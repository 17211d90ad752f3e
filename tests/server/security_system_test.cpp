// security_system_test.cpp: DDS Security profiles from `augur security init`, with real augurd,
// augur-sim and augur processes on loopback (domains 130-139).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <thread>

#include "system_support.hpp"

namespace augur::test {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using Profile = SecurityProfile;

std::vector<std::string> online(const std::string& command, std::uint32_t domain,
                                const std::string& config, std::vector<std::string> more = {}) {
  std::vector<std::string> args{command};
  args.insert(args.end(), more.begin(), more.end());
  for (const std::string& option : {std::string("--domain"), std::to_string(domain)})
    args.push_back(option);
  if (!config.empty()) {
    args.push_back("--dds-config");
    args.push_back(config);
  }
  return args;
}

std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.front() == '{') lines.push_back(nlohmann::json::parse(line));
  }
  return lines;
}

/// augur-sim as fast as possible in the tracker role, until the test ends.
std::unique_ptr<Process> start_simulator(std::uint32_t domain, const std::string& config,
                                         const TempDir& logs) {
  return std::make_unique<Process>(
      std::vector<std::string>{AUGUR_SIM_PATH, "--domain", std::to_string(domain), "--dds-config",
                               config, "--no-scan", "--seed", "3"},
      logs.file("sim.log"));
}

/// A JSONL file of `frames` TrackArray frames for one agent at 10 Hz.
std::string tracks_file(const TempDir& dir, std::uint64_t agent_id, int frames) {
  const std::string path = dir.file("tracks-" + std::to_string(agent_id) + ".jsonl");
  std::ofstream out(path);
  for (int i = 0; i < frames; ++i) {
    const nlohmann::json frame = {
        {"header",
         {{"stamp", {{"sec", 1 + i / 10}, {"nanosec", (i % 10) * 100000000}}},
          {"frame_id", "map"}}},
        {"tracks",
         {{{"agent_id", agent_id}, {"x", 0.1 * i}, {"y", 0.0}, {"vx", 1.0}, {"vy", 0.0}}}}};
    out << frame.dump() << "\n";
  }
  return path;
}

/// A JSONL recording of observations on channel "test" (3 symbols) for one agent.
std::string observations_file(const TempDir& dir, std::uint64_t agent_id, int count) {
  const std::string path = dir.file("observations.jsonl");
  std::ofstream out(path);
  for (int i = 0; i < count; ++i) {
    const nlohmann::json stamp = {{"sec", 1 + i}, {"nanosec", 0}};
    const nlohmann::json sample = {{"header", {{"stamp", stamp}, {"frame_id", "test"}}},
                                   {"observations",
                                    {{{"agent_id", agent_id},
                                      {"encoder", "test"},
                                      {"symbol", i % 3},
                                      {"sequence_number", i + 1},
                                      {"stamp", stamp}}}}};
    out << nlohmann::json{{"topic", "observations"},
                          {"time_ns", i * 20000000LL},
                          {"sample", sample}}
               .dump()
        << "\n";
  }
  return path;
}

std::set<std::uint64_t> agent_ids(const CommandResult& agents) {
  std::set<std::uint64_t> ids;
  const nlohmann::json listed = nlohmann::json::parse(agents.out);
  for (const auto& agent : listed.at("agents"))
    ids.insert(agent.at("agent_id").get<std::uint64_t>());
  return ids;
}

// A secured tracker (augur-sim), augurd and viewer (augur watch) work end to end: the viewer
// receives estimates of the simulator's agents, scored by the project's models.
TEST(SecuritySystem, SecuredSimulatorDaemonAndWatchWorkEndToEnd) {
  const Profile profile;
  TempDir logs;
  Daemon daemon(130, std::string(AUGUR_SOURCE_DIR) + "/plugins/models/turn_leg_ratio",
                {"--dds-config", profile.config("augurd")});
  const auto sim = start_simulator(130, profile.config("tracker"), logs);
  const CommandResult watch = run_cli(online("watch", 130, profile.config("viewer"),
                                             {"--json", "--count", "5", "--duration", "30"}),
                                      40s);
  ASSERT_EQ(watch.exit_code, 0) << watch.err << daemon.log();
  const auto estimates = json_lines(watch.out);
  ASSERT_EQ(estimates.size(), 5u) << watch.out;
  const std::set<std::string> models{"concave_box", "convex_box", "hourglass",
                                     "rectangle",   "trapezoid",  "triangle"};
  for (const auto& estimate : estimates) {
    EXPECT_EQ(estimate.at("encoder"), "turn_leg_ratio");
    ASSERT_EQ(estimate.at("scores").size(), models.size());
    for (const auto& score : estimate.at("scores"))
      EXPECT_EQ(models.count(score.at("model").get<std::string>()), 1u);
  }
}

// A participant without the profile (Augur's plain loopback config) gets no sample while a secured
// tracker streams, no catalogue, and its tracks never reach augurd; with either protection of the
// profile (`augur security init --protection`).
void expect_unauthenticated_participant_gets_nothing(const std::string& protection,
                                                     std::uint32_t domain) {
  const Profile profile(protection);
  TempDir logs;
  Daemon daemon(domain, std::string(AUGUR_SOURCE_DIR) + "/plugins/models/turn_leg_ratio",
                {"--dds-config", profile.config("augurd")});
  const auto sim = start_simulator(domain, profile.config("tracker"), logs);
  // The admin sees estimates (so there is something to see) ...
  const CommandResult admin_watch = run_cli(online("watch", domain, profile.config("admin"),
                                                   {"--json", "--count", "3", "--duration", "30"}),
                                            40s);
  ASSERT_EQ(json_lines(admin_watch.out).size(), 3u) << admin_watch.err;
  // ... the unauthenticated participant none, and no catalogue (transient-local: it would come at
  // once).
  const CommandResult plain_watch =
      run_cli(online("watch", domain, "", {"--json", "--duration", "4"}), 20s);
  EXPECT_EQ(plain_watch.out, "");
  const CommandResult plain_models = run_cli(online("models", domain, "", {"--timeout", "3"}), 20s);
  EXPECT_EQ(plain_models.exit_code, 1);
  EXPECT_THAT(plain_models.err,
              HasSubstr("no catalogue from augurd on domain " + std::to_string(domain)));

  constexpr std::uint64_t kIntruder = 987654321;
  run_cli(online("publish-tracks", domain, "",
                 {tracks_file(logs, kIntruder, 20), "--rate", "0", "--wait", "3"}),
          20s);
  std::this_thread::sleep_for(1s);
  const CommandResult agents =
      run_cli(online("agents", domain, profile.config("admin"), {"--json"}), 20s);
  ASSERT_EQ(agents.exit_code, 0) << agents.err;
  const auto ids = agent_ids(agents);
  EXPECT_FALSE(ids.empty()) << "the simulator's agents are missing: " << agents.out;
  EXPECT_EQ(ids.count(kIntruder), 0u);
}

TEST(SecuritySystem, UnauthenticatedParticipantReceivesNothingAndCannotInject) {
  expect_unauthenticated_participant_gets_nothing("layered", 131);
}

TEST(SecuritySystem, UnauthenticatedParticipantGetsNothingWithMessageProtection) {
  expect_unauthenticated_participant_gets_nothing("message", 136);
}

// A viewer may query but not reset: augurd refuses its reset with a clear reply and counts it;
// the admin's reset works. A viewer cannot publish tracks at all.
TEST(SecuritySystem, ViewerResetIsRefusedAndAdminResetWorks) {
  const Profile profile;
  TempDir files;
  Daemon daemon(132, std::string(AUGUR_SOURCE_DIR) + "/plugins/models/turn_leg_ratio",
                {"--dds-config", profile.config("augurd")});
  const CommandResult publish =
      run_cli(online("publish-tracks", 132, profile.config("tracker"),
                     {tracks_file(files, 77, 20), "--rate", "0", "--wait", "10"}),
              30s);
  ASSERT_EQ(publish.exit_code, 0) << publish.err;
  ASSERT_TRUE(eventually([&] {
    const CommandResult agents =
        run_cli(online("agents", 132, profile.config("viewer"), {"--json"}), 20s);
    return agents.exit_code == 0 && agent_ids(agents).count(77) == 1;
  }));

  const CommandResult viewer_reset =
      run_cli(online("reset", 132, profile.config("viewer"), {"77"}), 20s);
  EXPECT_EQ(viewer_reset.exit_code, 1);
  EXPECT_THAT(
      viewer_reset.err,
      HasSubstr("reset_agent changes state and is accepted only on rt/augur/control/admin_request, "
                "which this client could not write (with DDS Security only the admin role may; "
                "see docs/security.md)"));
  const CommandResult stats =
      run_cli(online("stats", 132, profile.config("viewer"), {"--json"}), 20s);
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_EQ(nlohmann::json::parse(stats.out).at("rejected").at("request_not_permitted"), 1);

  const CommandResult admin_reset =
      run_cli(online("reset", 132, profile.config("admin"), {"77", "--json"}), 20s);
  ASSERT_EQ(admin_reset.exit_code, 0) << admin_reset.err;
  EXPECT_EQ(nlohmann::json::parse(admin_reset.out).at("agent_id"), 77);

  const CommandResult viewer_publish =
      run_cli(online("publish-tracks", 132, profile.config("viewer"),
                     {tracks_file(files, 78, 2), "--wait", "1"}),
              20s);
  EXPECT_NE(viewer_publish.exit_code, 0);
  EXPECT_THAT(viewer_publish.err, HasSubstr("Not Allowed By Security"));
}

// An admin whose certificates come from another profile's CAs is not authenticated: it sees no
// catalogue and gets no reply, while this profile's admin does.
TEST(SecuritySystem, CertificateFromAnotherCaIsRejected) {
  const Profile profile;
  const Profile foreign;
  Daemon daemon(133, std::string(AUGUR_SOURCE_DIR) + "/plugins/models/turn_leg_ratio",
                {"--dds-config", profile.config("augurd")});
  const CommandResult own =
      run_cli(online("models", 133, profile.config("admin"), {"--json", "--timeout", "10"}), 20s);
  ASSERT_EQ(own.exit_code, 0) << own.err;
  EXPECT_EQ(nlohmann::json::parse(own.out).at("models").size(), 6u);

  const CommandResult foreign_models =
      run_cli(online("models", 133, foreign.config("admin"), {"--timeout", "3"}), 20s);
  EXPECT_EQ(foreign_models.exit_code, 1);
  EXPECT_THAT(foreign_models.err, HasSubstr("no catalogue from augurd on domain 133"));
  const CommandResult foreign_stats =
      run_cli(online("stats", 133, foreign.config("admin"), {"--timeout", "3"}), 20s);
  EXPECT_EQ(foreign_stats.exit_code, 1);
}

/// Everything tcpdump saw on `lo` for `domain`'s ports while `traffic` ran.
std::string capture_loopback(std::uint32_t domain, const TempDir& dir,
                             const std::function<void()>& traffic) {
  const std::string pcap = dir.file("lo-" + std::to_string(domain) + ".pcap");
  const int base = 7400 + 250 * static_cast<int>(domain);
  Process tcpdump(
      {"/usr/bin/tcpdump", "-i", "lo", "--immediate-mode", "-B", "16384", "-U", "-n", "-w", pcap,
       "udp portrange " + std::to_string(base) + "-" + std::to_string(base + 249)},
      dir.file("tcpdump-" + std::to_string(domain) + ".log"));
  eventually([&] { return tcpdump.log().find("listening on lo") != std::string::npos; }, 5s);
  std::this_thread::sleep_for(
      300ms);  // the capture is attached when tcpdump says "listening"; margin
  traffic();
  std::this_thread::sleep_for(500ms);
  tcpdump.send(SIGINT);
  tcpdump.wait(5s);
  std::ifstream in(pcap, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

bool contains_bytes(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

// With encryption on, neither a model name nor an agent id crosses loopback in plaintext, with
// either protection (each sample, submessage and message encrypted; or each message once). The
// same session without security shows both, so the search would find them.
TEST(SecuritySystem, NoAgentIdOrModelNameInPlaintextOnLoopback) {
  if (geteuid() != 0 || !fs::exists("/usr/bin/tcpdump")) GTEST_SKIP() << "needs root and tcpdump";
  const Profile layered("layered");
  const Profile message("message");
  TempDir dir;
  TempDir models;
  const std::string model_name = "zebracrossingbehavior";
  write_model(models.file(model_name + ".json"), {model_name, external_encoder(3), 2, 3, 99});
  constexpr std::uint64_t kAgent = 0x5A17C0DE12345678ULL;
  std::string agent_bytes(8, '\0');
  for (int i = 0; i < 8; ++i)
    agent_bytes[i] = static_cast<char>((kAgent >> (8 * i)) & 0xFF);  // CDR little-endian
  const std::string recording = observations_file(dir, kAgent, 20);

  // `profile` nullptr: no security.
  auto session = [&](std::uint32_t domain, const Profile* profile, std::size_t* estimates_seen) {
    return [&, domain, profile, estimates_seen] {
      const bool secured = profile != nullptr;
      Daemon daemon(domain, models.path(),
                    secured ? std::vector<std::string>{"--dds-config", profile->config("augurd")}
                            : std::vector<std::string>{});
      Process watch(
          {AUGUR_CLI_PATH, "watch", "--domain", std::to_string(domain), "--json", "--count", "20",
           "--duration", "20", "--dds-config", secured ? profile->config("viewer") : ""},
          dir.file("watch-" + std::to_string(domain) + ".log"));
      const std::vector<std::string> replay{
          "replay", recording, "--rate", "0", "--wait", "10", "--domain", std::to_string(domain)};
      std::vector<std::string> args(replay);
      if (secured) args.insert(args.end(), {"--dds-config", profile->config("tracker")});
      std::this_thread::sleep_for(1s);
      const CommandResult replayed = run_cli(args, 30s);
      EXPECT_EQ(replayed.exit_code, 0) << replayed.err;
      watch.wait(25s);
      *estimates_seen = json_lines(watch.log()).size();
    };
  };
  std::size_t secured_estimates = 0;
  std::size_t message_estimates = 0;
  std::size_t plain_estimates = 0;
  const std::string secured_capture =
      capture_loopback(134, dir, session(134, &layered, &secured_estimates));
  const std::string message_capture =
      capture_loopback(137, dir, session(137, &message, &message_estimates));
  std::string plain_capture = capture_loopback(135, dir, session(135, nullptr, &plain_estimates));
  if (!contains_bytes(plain_capture, model_name)) {
    // The control only shows that the search can succeed; on a loaded machine the capture
    // sometimes misses packets (tcpdump's kernel buffer), so it gets one more try.
    plain_capture = capture_loopback(135, dir, session(135, nullptr, &plain_estimates));
  }

  EXPECT_EQ(secured_estimates, 20u);
  EXPECT_EQ(plain_estimates, 20u);
  EXPECT_GT(secured_capture.size(), 10000u);
  EXPECT_FALSE(contains_bytes(secured_capture, model_name));
  EXPECT_FALSE(contains_bytes(secured_capture, agent_bytes));
  EXPECT_EQ(message_estimates, 20u);
  EXPECT_GT(message_capture.size(), 10000u);
  EXPECT_FALSE(contains_bytes(message_capture, model_name));
  EXPECT_FALSE(contains_bytes(message_capture, agent_bytes));
  EXPECT_GT(plain_capture.size(), 10000u);
  EXPECT_TRUE(contains_bytes(plain_capture, model_name));
  EXPECT_TRUE(contains_bytes(plain_capture, agent_bytes));
}

}  // namespace
}  // namespace augur::test
