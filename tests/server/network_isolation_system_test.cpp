// network_isolation_system_test.cpp: augurd's default DDS config stays on loopback, tested across
// two network namespaces the test makes and removes itself (NamespaceNetwork, netns_support.hpp:
// a bridge and veth pairs with documentation-range addresses, 198.51.100.0/24, that exist only
// inside them; domains 168-169). Needs root and iproute2; skipped otherwise.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "netns_support.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

using ::testing::HasSubstr;

constexpr const char* kIp = "/usr/sbin/ip";

// A control augurd whose config opens it to the veth address is reached from the other
// namespace; an augurd with the default config (loopback only) is not, although it serves
// clients on its own loopback.
TEST(NetworkIsolationSystem, DefaultConfigIsNotReachableFromAnotherNamespace) {
  if (const std::string why = NamespaceNetwork::unavailable(); !why.empty()) GTEST_SKIP() << why;
  // Host 0 runs augurd, host 1 the client.
  const NamespaceNetwork network("iso", 2);
  if (!network.failure().empty())
    GTEST_SKIP() << "cannot make network namespaces here: " << network.failure();

  TempDir models;
  TempDir dir;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 201});
  // Opened on purpose to one veth interface and the other host as a unicast peer (no
  // multicast): what an operator writes to let a client on another host in (docs/operations.md).
  const std::string daemon_config = network.dds_config(dir, 0);
  const std::string client_config = network.dds_config(dir, 1);

  {
    // Opened on purpose: reached from namespace b.
    Process opened(network.inside(0, {AUGURD_PATH, "--models", models.path(), "--domain", "168",
                                      "--dds-config", daemon_config}),
                   dir.file("open.log"));
    const CommandResult reached =
        run_program(kIp,
                    {"netns", "exec", network.host(1), AUGUR_CLI_PATH, "models", "--domain", "168",
                     "--dds-config", client_config, "--timeout", "20", "--json"},
                    40s);
    ASSERT_EQ(reached.exit_code, 0) << reached.err << "\n" << opened.log();
    EXPECT_THAT(reached.out, HasSubstr("\"name\":\"alpha\""));
    EXPECT_THAT(opened.log(), HasSubstr("DDS config " + daemon_config));
  }
  {
    // The default config: serves its own namespace's loopback, and nothing over the veth.
    Process closed(network.inside(0, {AUGURD_PATH, "--models", models.path(), "--domain", "169"}),
                   dir.file("default.log"));
    const CommandResult local =
        run_program(kIp,
                    {"netns", "exec", network.host(0), AUGUR_CLI_PATH, "models", "--domain", "169",
                     "--timeout", "20", "--json"},
                    40s);
    ASSERT_EQ(local.exit_code, 0) << local.err << "\n" << closed.log();
    EXPECT_THAT(closed.log(), HasSubstr("DDS on loopback only (built-in config)"));
    const CommandResult unreached =
        run_program(kIp,
                    {"netns", "exec", network.host(1), AUGUR_CLI_PATH, "models", "--domain", "169",
                     "--dds-config", client_config, "--timeout", "5", "--json"},
                    30s);
    EXPECT_NE(unreached.exit_code, 0) << "the default augurd was reached over the veth:\n"
                                      << unreached.out;
    EXPECT_THAT(unreached.err, HasSubstr("no catalogue from augurd on domain 169"));
    EXPECT_TRUE(closed.running()) << closed.log();
  }
}

}  // namespace
}  // namespace augur::test
