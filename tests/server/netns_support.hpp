// netns_support.hpp: separate "hosts" for system tests: network namespaces the test makes and
// removes itself, joined by a bridge, with documentation-range addresses that exist only inside
// them, and Cyclone DDS configs that keep each host's DDS on its own interface (unicast peers, no
// multicast).
#pragma once

#include <signal.h>

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "system_support.hpp"

namespace augur::test {

/// `hosts` network namespaces, each joined by a veth pair to one bridge that lives in a namespace
/// of its own. Host i holds 198.51.100.(i+1)/24 on its end of its veth (`interface(i)`), and its
/// own loopback. Nothing is configured on the host's own network stack (the veth pairs are made
/// with both ends in namespaces) and no namespace has a route out: no traffic leaves them.
/// Everything is removed at destruction (deleting a namespace deletes its veth ends and the
/// bridge), also when the test fails. The bridge does not pass its frames through the kernel's
/// netfilter hooks (bridge-nf-call-iptables and the like are 0 in its namespace only): nothing
/// filters them, and on these 2 cores the hooks cost the sender a tenth of its CPU.
class NamespaceNetwork {
 public:
  /// `label` (a few letters) names the namespaces, e.g. "iso" gives augur-iso-PID-h0. `mtu` is
  /// every link's (the veth pairs and the bridge): 1500 as on Ethernet, 9000 for jumbo frames.
  NamespaceNetwork(const std::string& label, std::size_t hosts, int mtu = 1500);
  ~NamespaceNetwork();
  NamespaceNetwork(const NamespaceNetwork&) = delete;
  NamespaceNetwork& operator=(const NamespaceNetwork&) = delete;

  /// Why namespaces cannot be made on this machine ("" when they can: root and iproute2); the
  /// tests GTEST_SKIP with it.
  static std::string unavailable();
  /// Why this network could not be made ("" when it was).
  const std::string& failure() const { return failure_; }

  std::size_t size() const { return hosts_.size(); }
  /// Host i's namespace and its veth interface inside it.
  const std::string& host(std::size_t i) const { return hosts_.at(i); }
  const std::string& interface(std::size_t i) const { return host_links_.at(i); }
  /// Host i's address, "198.51.100.(i+1)".
  std::string address(std::size_t i) const;
  /// `argv` run inside host i's namespace (through `ip netns exec`, which execs it: the process
  /// is the program itself, so signals reach it).
  std::vector<std::string> inside(std::size_t i, std::vector<std::string> argv) const;
  /// Brings host i's link (its end of its veth) down or up: a cut cable, and its repair.
  /// @returns false (with the reason in failure()) when ip refused.
  bool set_link(std::size_t i, bool up);
  /// While it lives, the calling thread is inside host `i`'s namespace: a DDS participant created
  /// meanwhile (its sockets and its threads) stays there for good. Throws when setns fails.
  class ThreadInside {
   public:
    ThreadInside(const NamespaceNetwork& network, std::size_t i);
    ~ThreadInside();
    ThreadInside(const ThreadInside&) = delete;
    ThreadInside& operator=(const ThreadInside&) = delete;

   private:
    int original_ = -1;
  };

  /// A Cyclone DDS config for host i, written into `dir`: its veth interface only, every other
  /// host's address as a unicast peer, no multicast, discovery that notices a returning peer
  /// within about a second (SPDP every second), and a participant lease of 3 s (default 10 s), so
  /// that the readers of a killed augurd stop holding up reliable writers sooner.
  std::string dds_config(const TempDir& dir, std::size_t i) const;

 private:
  bool ip(const std::vector<std::string>& args);

  std::string bridge_namespace_;
  std::vector<std::string> hosts_;
  std::vector<std::string> host_links_;
  std::vector<bool> created_;
  bool bridge_created_ = false;
  std::string failure_;
  std::string last_error_;
};

/// A process (an augurd, usually) run inside one host of `network`: SIGTERM at destruction, and
/// SIGKILL after 10 s if it has not exited.
class HostedProcess {
 public:
  HostedProcess(const NamespaceNetwork& network, std::size_t host, std::vector<std::string> args,
                const std::string& log_path)
      : process_(network.inside(host, std::move(args)), log_path) {}
  ~HostedProcess() {
    if (process_.running()) {
      process_.send(SIGTERM);
      process_.wait(10s);
    }
  }
  HostedProcess(const HostedProcess&) = delete;
  HostedProcess& operator=(const HostedProcess&) = delete;
  Process& process() { return process_; }

 private:
  Process process_;
};

}  // namespace augur::test
