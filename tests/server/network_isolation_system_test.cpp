// network_isolation_system_test.cpp: augurd's default DDS config stays on loopback, tested across
// two network namespaces the test makes and removes itself, joined by a veth pair with
// documentation-range addresses (198.51.100.0/24) that exist only inside them (domains 168-169).
// Needs root and iproute2; skipped otherwise.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "system_support.hpp"

namespace augur::test {
namespace {

using ::testing::HasSubstr;

constexpr const char* kIp = "/usr/sbin/ip";

/// Two network namespaces joined by a veth pair: `a` holds 198.51.100.1, `b` 198.51.100.2, each
/// with its own loopback. There is no route out of either: nothing reaches the host's networks.
/// Both are removed at destruction (with them the veth pair), also when the test fails.
class NamespacePair {
 public:
  NamespacePair() {
    const std::string tag = std::to_string(getpid());
    a_ = "augur-iso-a-" + tag;
    b_ = "augur-iso-b-" + tag;
    veth_a_ = "augva" + tag.substr(0, 9);
    veth_b_ = "augvb" + tag.substr(0, 9);
    if (!ip({"netns", "add", a_})) {
      failure_ = "ip netns add failed: " + last_error_;
      return;
    }
    created_a_ = true;
    if (!ip({"netns", "add", b_})) {
      failure_ = "ip netns add failed: " + last_error_;
      return;
    }
    created_b_ = true;
    const std::vector<std::vector<std::string>> steps = {
        {"link", "add", veth_a_, "netns", a_, "type", "veth", "peer", "name", veth_b_, "netns", b_},
        {"-n", a_, "link", "set", "lo", "up"},
        {"-n", b_, "link", "set", "lo", "up"},
        {"-n", a_, "addr", "add", "198.51.100.1/24", "dev", veth_a_},
        {"-n", b_, "addr", "add", "198.51.100.2/24", "dev", veth_b_},
        {"-n", a_, "link", "set", veth_a_, "up"},
        {"-n", b_, "link", "set", veth_b_, "up"},
    };
    for (const auto& step : steps) {
      if (!ip(step)) {
        failure_ = "ip " + step[0] + " " + step[1] + " failed: " + last_error_;
        return;
      }
    }
  }
  ~NamespacePair() {
    if (created_a_) ip({"netns", "del", a_});
    if (created_b_) ip({"netns", "del", b_});
  }
  NamespacePair(const NamespacePair&) = delete;
  NamespacePair& operator=(const NamespacePair&) = delete;

  /// Why the pair could not be made ("" when it was).
  const std::string& failure() const { return failure_; }
  const std::string& a() const { return a_; }
  const std::string& b() const { return b_; }
  const std::string& veth_a() const { return veth_a_; }
  const std::string& veth_b() const { return veth_b_; }
  /// `argv` run inside namespace `name` (through `ip netns exec`).
  static std::vector<std::string> inside(const std::string& name, std::vector<std::string> argv) {
    argv.insert(argv.begin(), {kIp, "netns", "exec", name});
    return argv;
  }

 private:
  bool ip(const std::vector<std::string>& args) {
    const CommandResult result = run_program(kIp, args, 20s);
    last_error_ = result.err;
    return result.exit_code == 0;
  }

  std::string a_, b_, veth_a_, veth_b_;
  bool created_a_ = false;
  bool created_b_ = false;
  std::string failure_;
  std::string last_error_;
};

/// A Cyclone DDS config opened, on purpose, to one veth interface and one unicast peer (and no
/// multicast): what an operator writes to let a client on another host in (docs/operations.md).
std::string veth_config(const TempDir& dir, const std::string& name, const std::string& interface,
                        const std::string& peer) {
  const std::string path = dir.file(name);
  std::ofstream(path) << R"(<?xml version="1.0" encoding="UTF-8"?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name=")" << interface << R"("/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers><Peer address=")" << peer << R"("/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
)";
  return path;
}

// A control augurd whose config opens it to the veth address is reached from the other
// namespace; an augurd with the default config (loopback only) is not, although it serves
// clients on its own loopback.
TEST(NetworkIsolationSystem, DefaultConfigIsNotReachableFromAnotherNamespace) {
  if (geteuid() != 0) GTEST_SKIP() << "network namespaces need root";
  if (!std::filesystem::exists(kIp)) GTEST_SKIP() << "no " << kIp << " (iproute2)";
  const NamespacePair pair;
  if (!pair.failure().empty()) GTEST_SKIP() << "cannot make network namespaces here: " << pair.failure();

  TempDir models;
  TempDir dir;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 201});
  const std::string daemon_config = veth_config(dir, "a.xml", pair.veth_a(), "198.51.100.2");
  const std::string client_config = veth_config(dir, "b.xml", pair.veth_b(), "198.51.100.1");

  {
    // Opened on purpose: reached from namespace b.
    Process opened(NamespacePair::inside(pair.a(), {AUGURD_PATH, "--models", models.path(), "--domain",
                                                  "168", "--dds-config", daemon_config}),
                 dir.file("open.log"));
    const CommandResult reached = run_program(
        kIp, {"netns", "exec", pair.b(), AUGUR_CLI_PATH, "models", "--domain", "168", "--dds-config",
              client_config, "--timeout", "20", "--json"},
        40s);
    ASSERT_EQ(reached.exit_code, 0) << reached.err << "\n" << opened.log();
    EXPECT_THAT(reached.out, HasSubstr("\"name\":\"alpha\""));
    EXPECT_THAT(opened.log(), HasSubstr("DDS config " + daemon_config));
  }
  {
    // The default config: serves its own namespace's loopback, and nothing over the veth.
    Process closed(NamespacePair::inside(pair.a(), {AUGURD_PATH, "--models", models.path(),
                                                    "--domain", "169"}),
                   dir.file("default.log"));
    const CommandResult local = run_program(
        kIp, {"netns", "exec", pair.a(), AUGUR_CLI_PATH, "models", "--domain", "169", "--timeout",
              "20", "--json"},
        40s);
    ASSERT_EQ(local.exit_code, 0) << local.err << "\n" << closed.log();
    EXPECT_THAT(closed.log(), HasSubstr("DDS on loopback only (built-in config)"));
    const CommandResult unreached = run_program(
        kIp, {"netns", "exec", pair.b(), AUGUR_CLI_PATH, "models", "--domain", "169", "--dds-config",
              client_config, "--timeout", "5", "--json"},
        30s);
    EXPECT_NE(unreached.exit_code, 0) << "the default augurd was reached over the veth:\n"
                                      << unreached.out;
    EXPECT_THAT(unreached.err, HasSubstr("no catalogue from augurd on domain 169"));
    EXPECT_TRUE(closed.running()) << closed.log();
  }
}

}  // namespace
}  // namespace augur::test
