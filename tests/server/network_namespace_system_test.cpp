// network_namespace_system_test.cpp: loopback only stays loopback only. Two network namespaces
// joined by a veth pair on a documentation range (192.0.2.0/24); root only (domains 145-146).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "system_support.hpp"

namespace augur::test {
namespace {

using ::testing::HasSubstr;

constexpr const char* kIp = "/usr/sbin/ip";

/// Two namespaces, "daemon side" (192.0.2.1) and "client side" (192.0.2.2), one veth pair.
/// Removed with everything in them at destruction.
class NamespacePair {
 public:
  NamespacePair()
      : suffix_(std::to_string(getpid())),
        daemon_ns_("augur-d-" + suffix_),
        client_ns_("augur-c-" + suffix_),
        daemon_if_("augd" + suffix_.substr(0, 8)),
        client_if_("augc" + suffix_.substr(0, 8)) {
    ok_ = ip({"netns", "add", daemon_ns_}) && ip({"netns", "add", client_ns_}) &&
          ip({"link", "add", daemon_if_, "type", "veth", "peer", "name", client_if_}) &&
          ip({"link", "set", daemon_if_, "netns", daemon_ns_}) &&
          ip({"link", "set", client_if_, "netns", client_ns_}) &&
          in(daemon_ns_, {"addr", "add", "192.0.2.1/24", "dev", daemon_if_}) &&
          in(client_ns_, {"addr", "add", "192.0.2.2/24", "dev", client_if_}) &&
          in(daemon_ns_, {"link", "set", daemon_if_, "up"}) &&
          in(client_ns_, {"link", "set", client_if_, "up"}) &&
          in(daemon_ns_, {"link", "set", "lo", "up"}) &&
          in(client_ns_, {"link", "set", "lo", "up"});
  }
  ~NamespacePair() {
    ip({"netns", "del", daemon_ns_});
    ip({"netns", "del", client_ns_});
  }
  bool ok() const { return ok_; }
  /// argv that runs `argv` inside namespace `ns`.
  static std::vector<std::string> inside(const std::string& ns, std::vector<std::string> argv) {
    argv.insert(argv.begin(), {kIp, "netns", "exec", ns});
    return argv;
  }
  /// Runs `argv` inside namespace `ns` to completion.
  static CommandResult run_inside(const std::string& ns, std::vector<std::string> argv) {
    argv.insert(argv.begin(), {"netns", "exec", ns});
    return run_program(kIp, argv, 30s);
  }
  const std::string& daemon_ns() const { return daemon_ns_; }
  const std::string& client_ns() const { return client_ns_; }
  const std::string& daemon_if() const { return daemon_if_; }
  const std::string& client_if() const { return client_if_; }

 private:
  static bool ip(const std::vector<std::string>& args) {
    return run_program(kIp, args, 10s).exit_code == 0;
  }
  static bool in(const std::string& ns, const std::vector<std::string>& args) {
    std::vector<std::string> argv{"netns", "exec", ns, kIp};
    argv.insert(argv.end(), args.begin(), args.end());
    return ip(argv);
  }
  std::string suffix_, daemon_ns_, client_ns_, daemon_if_, client_if_;
  bool ok_ = false;
};

/// A Cyclone config on one interface with unicast peers (as docs/operations.md opens DDS).
std::string network_config(const TempDir& dir, const std::string& name,
                           const std::string& interface, const std::vector<std::string>& peers) {
  const std::string path = dir.file(name);
  std::ofstream out(path);
  out << "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain Id=\"any\"><General>"
      << "<Interfaces><NetworkInterface name=\"" << interface << "\"/></Interfaces>"
      << "<AllowMulticast>false</AllowMulticast></General><Discovery>"
      << "<ParticipantIndex>auto</ParticipantIndex><Peers>";
  for (const std::string& peer : peers) out << "<Peer address=\"" << peer << "\"/>";
  out << "</Peers></Discovery></Domain></CycloneDDS>";
  return path;
}

std::string tracks_file(const TempDir& dir) {
  const std::string path = dir.file("tracks.jsonl");
  std::ofstream out(path);
  for (int i = 0; i < 20; ++i) {
    out << nlohmann::json{{"header",
                           {{"stamp", {{"sec", 1 + i}, {"nanosec", 0}}}, {"frame_id", "map"}}},
                          {"tracks",
                           {{{"agent_id", 4242},
                             {"x", 0.1 * i},
                             {"y", 0.0},
                             {"vx", 1.0},
                             {"vy", 0.0}}}}}
               .dump()
        << "\n";
  }
  return path;
}

// From another namespace, a client configured for the veth and pointed at augurd's veth address
// reaches an augurd opened to the veth on purpose (the control), but not an augurd on the default
// config, which sees none of its tracks.
TEST(NetworkNamespaceSystem, DefaultConfigIsUnreachableFromAnotherInterface) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root (ip netns)";
  const NamespacePair net;
  if (!net.ok()) GTEST_SKIP() << "network namespaces or veth unavailable here";
  TempDir dir;
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 145});
  const std::string opened =
      network_config(dir, "opened.xml", net.daemon_if(), {"192.0.2.1", "192.0.2.2"});
  const std::string client =
      network_config(dir, "client.xml", net.client_if(), {"192.0.2.1", "192.0.2.2"});

  Process default_daemon(NamespacePair::inside(net.daemon_ns(), {AUGURD_PATH, "--models",
                                                                 models.path(), "--domain", "145"}),
                         dir.file("default.log"));
  Process opened_daemon(
      NamespacePair::inside(net.daemon_ns(), {AUGURD_PATH, "--models", models.path(), "--domain",
                                              "146", "--dds-config", opened}),
      dir.file("opened.log"));
  auto from_client = [&](std::vector<std::string> args) {
    args.insert(args.begin(), AUGUR_CLI_PATH);
    return NamespacePair::run_inside(net.client_ns(), args);
  };
  auto stats_inside = [&](const std::string& domain, const std::string& config) {
    std::vector<std::string> args{AUGUR_CLI_PATH, "stats", "--json", "--domain", domain};
    if (!config.empty()) args.insert(args.end(), {"--dds-config", config});
    const CommandResult stats = NamespacePair::run_inside(net.daemon_ns(), args);
    EXPECT_EQ(stats.exit_code, 0) << stats.err;
    return stats.exit_code == 0 ? nlohmann::json::parse(stats.out) : nlohmann::json::object();
  };

  const CommandResult control = from_client(
      {"models", "--domain", "146", "--dds-config", client, "--json", "--timeout", "10"});
  ASSERT_EQ(control.exit_code, 0) << control.err << opened_daemon.log();
  EXPECT_EQ(nlohmann::json::parse(control.out).at("models").size(), 1u);
  const CommandResult blocked =
      from_client({"models", "--domain", "145", "--dds-config", client, "--timeout", "5"});
  EXPECT_EQ(blocked.exit_code, 1);
  EXPECT_THAT(blocked.err, HasSubstr("no catalogue from augurd on domain 145"));

  const std::string tracks = tracks_file(dir);
  for (const char* domain : {"145", "146"}) {
    from_client({"publish-tracks", tracks, "--rate", "0", "--wait", "5", "--domain", domain,
                 "--dds-config", client});
  }
  ASSERT_TRUE(eventually(
      [&] { return stats_inside("146", opened).value("tracks_received", 0) == 20; }, 10s));
  EXPECT_EQ(stats_inside("145", "").at("tracks_received"), 0);
  EXPECT_TRUE(default_daemon.running()) << default_daemon.log();
}

}  // namespace
}  // namespace augur::test
