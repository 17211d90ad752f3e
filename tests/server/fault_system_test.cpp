// fault_system_test.cpp: faults with real processes: augurd killed with -9 while clients stream,
// and hung threads that must stop the systemd watchdog (domains 140-149).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/ptrace.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "system_support.hpp"

namespace augur::test {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

/// The thread of `pid` named `name` (/proc/PID/task/TID/comm), or -1.
pid_t thread_named(pid_t pid, const std::string& name) {
  for (const auto& task : fs::directory_iterator("/proc/" + std::to_string(pid) + "/task")) {
    std::ifstream comm(task.path() / "comm");
    std::string line;
    std::getline(comm, line);
    if (line == name) return static_cast<pid_t>(std::stol(task.path().filename().string()));
  }
  return -1;
}

/// Stops one thread of another process (and only that thread) with ptrace, as a hung model or
/// plugin would stop it; resumes it at destruction.
class FrozenThread {
 public:
  explicit FrozenThread(pid_t tid) : tid_(tid) {
    if (ptrace(PTRACE_SEIZE, tid_, nullptr, nullptr) != 0)
      throw std::runtime_error("PTRACE_SEIZE failed");
    ptrace(PTRACE_INTERRUPT, tid_, nullptr, nullptr);
    int status = 0;
    waitpid(tid_, &status, __WALL);
  }
  ~FrozenThread() { ptrace(PTRACE_DETACH, tid_, nullptr, nullptr); }

 private:
  pid_t tid_;
};

std::size_t count_of(const std::string& text, const std::string& needle) {
  std::size_t count = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1))
    ++count;
  return count;
}

std::size_t estimate_lines(const std::string& log) {
  std::istringstream in(log);
  std::string line;
  std::size_t count = 0;
  while (std::getline(in, line)) count += line.rfind("{\"agent_id\"", 0) == 0 ? 1 : 0;
  return count;
}

// A worker or the ingest thread that stops coming round its loop stops the WATCHDOG=1 pings
// (so systemd restarts augurd), with a log line naming the thread; the pings resume when it
// runs again.
TEST(FaultSystem, HungThreadStopsTheWatchdog) {
  TempDir models;
  TempDir run_dir;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 141});
  NotifySocket notify(run_dir.file("notify"));
  setenv("NOTIFY_SOCKET", run_dir.file("notify").c_str(), 1);
  setenv("WATCHDOG_USEC", "1000000", 1);  // pings every 0.5 s; a thread is hung after 2 s
  Daemon daemon(140, models.path(), {"--workers", "2"});
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  ASSERT_THAT(notify.collect(2s), HasSubstr("WATCHDOG=1"));

  for (const std::string thread : {"augur-worker-1", "augur-ingest"}) {
    const pid_t tid = thread_named(daemon.process().pid(), thread);
    ASSERT_GT(tid, 0) << thread;
    {
      const FrozenThread frozen(tid);
      notify.collect(2600ms);  // pings go on until the 2 s limit has passed
      EXPECT_THAT(notify.collect(2s), Not(HasSubstr("WATCHDOG=1"))) << thread;
    }
    EXPECT_THAT(notify.collect(2s), HasSubstr("WATCHDOG=1")) << thread;
  }
  const std::string log = daemon.log();
  EXPECT_THAT(
      log,
      HasSubstr("worker 1 (augur-worker-1) has made no progress for more than 2.0 s (a hung model "
                "or plugin?): withholding the watchdog ping so that systemd restarts augurd"));
  EXPECT_THAT(log, HasSubstr("the ingest thread (augur-ingest) has made no progress"));
  EXPECT_EQ(count_of(log, "watchdog pings resume"), 2u);
  EXPECT_TRUE(daemon.process().running());
}

#ifdef AUGUR_SLOW_PLUGIN_PATH
// An overloaded augurd is slow, not hung: with a model that takes 0.5 ms per symbol and a
// sender that keeps its reader full for 6 s, the ingest thread spends seconds in one drain,
// waiting on the worker's full queue, while the worker works through it. The watchdog pings
// must go on (they used to stop after 2 s, and systemd would restart augurd), and SIGTERM must
// stop it within 3 s (it used to score everything queued first: minutes of work).
TEST(FaultSystem, OverloadedDaemonKeepsTheWatchdogFed) {
  TempDir models;
  TempDir run_dir;
  fs::copy_file(AUGUR_SLOW_PLUGIN_PATH, models.file("slow.so"));
  NotifySocket notify(run_dir.file("notify"));
  setenv("NOTIFY_SOCKET", run_dir.file("notify").c_str(), 1);
  setenv("WATCHDOG_USEC", "1000000", 1);  // pings every 0.5 s; a thread is hung after 2 s
  Daemon daemon(142, models.path(), {"--workers", "1"});
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  ASSERT_THAT(notify.collect(2s), HasSubstr("WATCHDOG=1")) << daemon.log();
  TestBus bus(142);
  bus.wait_for_daemon();

  std::atomic<bool> flooding{true};
  std::thread sender([&] {
    std::uint64_t sequence = 0;
    while (flooding) {
      ++sequence;
      try {
        bus.publish_observation(1 + sequence % 8, "test", static_cast<std::uint32_t>(sequence % 4),
                                sequence, 1.0 + 1e-3 * static_cast<double>(sequence));
      } catch (const std::exception&) {
        // A write that timed out on the full reader: the back-pressure this test wants.
      }
    }
  });
  std::string pings;
  std::uint64_t received_during_flood = 0;
  // Under ASan + UBSan the flood fills the worker's queue and the reader sooner than the request
  // can be answered, and a request then waits in the transport (below), so the check runs only
  // in builds without the sanitizers.
#if defined(__SANITIZE_ADDRESS__)
  constexpr bool kAskDuringTheFlood = false;
#else
  constexpr bool kAskDuringTheFlood = true;
#endif
  for (int second = 0; second < 6; ++second) {
    if (kAskDuringTheFlood && second == 1) {
      // A second into the flood, with the ingest thread in one long drain of the reader, a
      // control request is answered within its 3 s timeout: requests are taken between input
      // batches (they used to wait until the reader was empty, which a flood never lets it be).
      // Later, once the worker's queue and the reader are full, a request can still wait
      // longer (docs/protocol.md, "When augurd is overloaded"); that is not what this checks.
      try {
        received_during_flood = bus.stats(3s).at("observations_received").get<std::uint64_t>();
      } catch (const std::exception& e) {
        ADD_FAILURE() << "stats during the flood: " << e.what();
      }
    }
    const std::string window = notify.collect(1000ms);
    pings += window;
    EXPECT_THAT(window, HasSubstr("WATCHDOG=1")) << "no ping in second " << second;
  }
  flooding = false;
  sender.join();
  if (kAskDuringTheFlood) {
    EXPECT_GT(received_during_flood, 0u);
  }
  const std::string log = daemon.log();
  EXPECT_THAT(log, Not(HasSubstr("withholding the watchdog ping"))) << log;
  EXPECT_TRUE(daemon.process().running());
  // The model did run: the daemon received far more than the worker could score meanwhile.
  // (Asked until answered: with the worker's queue and the reader still full from the flood, a
  // request can wait in the transport, docs/protocol.md "When augurd is overloaded".)
  std::uint64_t received = 0;
  EXPECT_TRUE(eventually(
      [&] {
        try {
          received = bus.stats().at("observations_received").get<std::uint64_t>();
          return true;
        } catch (const std::exception&) {
          return false;
        }
      },
      90s));
  EXPECT_GT(received, 4000u);
  // And it stops at once, dropping the queued input instead of scoring seconds of it first.
  // (The notify socket is read first: sd_notify blocks once a reader lets its queue fill.)
  notify.collect(100ms);
  daemon.process().send(SIGTERM);
  EXPECT_EQ(daemon.process().wait(3s), std::optional<int>(0)) << daemon.log();
}
#endif

// augurd killed with SIGKILL while the simulator streams and `augur watch` runs: a new augurd
// is back with its catalogue within 2 s, and the same simulator and watch processes carry on
// (watch receives estimates again) without being restarted. stats shows the restart (uptime).
TEST(FaultSystem, KilledDaemonRecoversWhileClientsRun) {
  TempDir logs;
  const std::string models = std::string(AUGUR_SOURCE_DIR) + "/plugins/models/turn_leg_ratio";
  auto daemon = std::make_unique<Process>(
      std::vector<std::string>{AUGURD_PATH, "--models", models, "--domain", "141"},
      logs.file("augurd-1.log"));
  TestBus bus(141);
  bus.wait_for_daemon();
  const auto first_catalog =
      bus.wait_for_catalog([](const nlohmann::json& c) { return c.at("revision") >= 1; });
  ASSERT_TRUE(first_catalog.has_value());

  Process sim({AUGUR_SIM_PATH, "--domain", "141", "--no-scan", "--seed", "5"},
              logs.file("sim.log"));
  Process watch({AUGUR_CLI_PATH, "watch", "--domain", "141", "--json", "--duration", "60"},
                logs.file("watch.log"));
  ASSERT_TRUE(eventually([&] { return estimate_lines(watch.log()) >= 5; }, 20s)) << watch.log();

  daemon->send(SIGKILL);
  EXPECT_EQ(daemon->wait(5s), 128 + SIGKILL);
  std::this_thread::sleep_for(500ms);
  const std::size_t before_restart = estimate_lines(watch.log());

  const auto restarted_at = std::chrono::steady_clock::now();
  daemon = std::make_unique<Process>(
      std::vector<std::string>{AUGURD_PATH, "--models", models, "--domain", "141"},
      logs.file("augurd-2.log"));
  const std::string first_load_time = first_catalog->at("models").at(0).at("load_time").dump();
  const auto second_catalog = bus.wait_for_catalog(
      [&](const nlohmann::json& c) {
        return !c.at("models").empty() &&
               c.at("models").at(0).at("load_time").dump() != first_load_time;
      },
      10s);
  const double catalog_after_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - restarted_at).count();
  ASSERT_TRUE(second_catalog.has_value());
  RecordProperty("catalog_after_restart_ms", static_cast<int>(catalog_after_s * 1000));
  std::printf("catalogue back %.3f s after the restart\n", catalog_after_s);
  EXPECT_LT(catalog_after_s, 2.0);
  EXPECT_EQ(second_catalog->at("models").size(), first_catalog->at("models").size());

  EXPECT_TRUE(eventually([&] { return estimate_lines(watch.log()) >= before_restart + 5; }, 20s))
      << "watch received no estimate from the restarted augurd";
  EXPECT_TRUE(sim.running()) << sim.log();
  EXPECT_TRUE(watch.running());
  const nlohmann::json stats = bus.stats();
  EXPECT_LT(
      stats.at("uptime_s").get<double>(),
      std::chrono::duration<double>(std::chrono::steady_clock::now() - restarted_at).count() + 0.5);
  EXPECT_GT(stats.at("tracks_received").get<std::uint64_t>(), 0u);
}

}  // namespace
}  // namespace augur::test
