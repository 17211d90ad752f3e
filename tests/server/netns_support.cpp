// netns_support.cpp: network namespaces joined by a bridge, for tests on separate "hosts".
#include "netns_support.hpp"

#include <fcntl.h>
#include <sched.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace augur::test {
namespace {

constexpr const char* kIpProgram = "/usr/sbin/ip";
constexpr const char* kBridge = "augbr0";

}  // namespace

std::string NamespaceNetwork::unavailable() {
  if (geteuid() != 0) return "network namespaces need root";
  if (!std::filesystem::exists(kIpProgram)) return std::string("no ") + kIpProgram + " (iproute2)";
  return "";
}

NamespaceNetwork::NamespaceNetwork(const std::string& label, std::size_t hosts, int mtu) {
  const std::string link_mtu = std::to_string(mtu);
  const std::string tag = std::to_string(getpid());
  const std::string prefix = "augur-" + label + "-" + tag;
  bridge_namespace_ = prefix + "-br";
  if (!ip({"netns", "add", bridge_namespace_})) {
    failure_ = "ip netns add failed: " + last_error_;
    return;
  }
  bridge_created_ = true;
  for (const std::vector<std::string>& step :
       {std::vector<std::string>{"-n", bridge_namespace_, "link", "set", "lo", "up"},
        std::vector<std::string>{"-n", bridge_namespace_, "link", "add", kBridge, "mtu", link_mtu,
                                 "type", "bridge"},
        std::vector<std::string>{"-n", bridge_namespace_, "link", "set", kBridge, "up"}}) {
    if (!ip(step)) {
      failure_ = "making the bridge failed: " + last_error_;
      return;
    }
  }
  // Where br_netfilter is loaded, its hooks are on in every new namespace; off in this one (the
  // files are absent without the module, and nothing else depends on it).
  ip({"netns", "exec", bridge_namespace_, "/bin/sh", "-c",
      "for f in /proc/sys/net/bridge/bridge-nf-call-*; do [ -e \"$f\" ] && echo 0 > \"$f\"; "
      "done; true"});
  // Interface names have at most 15 characters: "ah" / "ab", the last 8 digits of the pid, the
  // host's number.
  const std::string short_tag = tag.size() > 8 ? tag.substr(tag.size() - 8) : tag;
  for (std::size_t i = 0; i < hosts; ++i) {
    const std::string name = prefix + "-h" + std::to_string(i);
    const std::string host_link = "ah" + short_tag + "x" + std::to_string(i);
    const std::string bridge_link = "ab" + short_tag + "x" + std::to_string(i);
    if (!ip({"netns", "add", name})) {
      failure_ = "ip netns add failed: " + last_error_;
      return;
    }
    hosts_.push_back(name);
    host_links_.push_back(host_link);
    created_.push_back(true);
    const std::vector<std::vector<std::string>> steps = {
        {"link", "add", host_link, "netns", name, "mtu", link_mtu, "type", "veth", "peer", "name",
         bridge_link, "netns", bridge_namespace_, "mtu", link_mtu},
        {"-n", bridge_namespace_, "link", "set", bridge_link, "master", kBridge},
        {"-n", bridge_namespace_, "link", "set", bridge_link, "up"},
        {"-n", name, "link", "set", "lo", "up"},
        {"-n", name, "addr", "add", address(i) + "/24", "dev", host_link},
        {"-n", name, "link", "set", host_link, "up"},
    };
    for (const auto& step : steps) {
      if (!ip(step)) {
        failure_ = "ip";
        for (const auto& arg : step) failure_ += " " + arg;
        failure_ += " failed: " + last_error_;
        return;
      }
    }
  }
}

NamespaceNetwork::~NamespaceNetwork() {
  for (std::size_t i = 0; i < hosts_.size(); ++i) {
    if (created_[i]) ip({"netns", "del", hosts_[i]});
  }
  if (bridge_created_) ip({"netns", "del", bridge_namespace_});
}

std::string NamespaceNetwork::address(std::size_t i) const {
  return "198.51.100." + std::to_string(i + 1);
}

std::vector<std::string> NamespaceNetwork::inside(std::size_t i,
                                                  std::vector<std::string> argv) const {
  argv.insert(argv.begin(), {kIpProgram, "netns", "exec", host(i)});
  return argv;
}

bool NamespaceNetwork::set_link(std::size_t i, bool up) {
  if (ip({"-n", host(i), "link", "set", interface(i), up ? "up" : "down"})) return true;
  failure_ = "ip link set " + interface(i) + " failed: " + last_error_;
  return false;
}

NamespaceNetwork::ThreadInside::ThreadInside(const NamespaceNetwork& network, std::size_t i) {
  original_ = open("/proc/thread-self/ns/net", O_RDONLY | O_CLOEXEC);
  const std::string target_path = "/var/run/netns/" + network.host(i);
  const int target = open(target_path.c_str(), O_RDONLY | O_CLOEXEC);
  const bool entered = original_ >= 0 && target >= 0 && setns(target, CLONE_NEWNET) == 0;
  if (target >= 0) close(target);
  if (!entered) {
    if (original_ >= 0) close(original_);
    throw std::runtime_error("cannot enter network namespace " + network.host(i));
  }
}

NamespaceNetwork::ThreadInside::~ThreadInside() {
  setns(original_, CLONE_NEWNET);
  close(original_);
}

std::string NamespaceNetwork::dds_config(const TempDir& dir, std::size_t i) const {
  const std::string path = dir.file("dds-host" + std::to_string(i) + ".xml");
  std::ofstream out(path);
  out << R"(<?xml version="1.0" encoding="UTF-8"?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name=")"
      << interface(i) << R"("/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <SPDPInterval>1s</SPDPInterval>
      <LeaseDuration>3s</LeaseDuration>
      <Peers>)";
  for (std::size_t peer = 0; peer < size(); ++peer) {
    if (peer != i) out << "<Peer address=\"" << address(peer) << "\"/>";
  }
  out << R"(</Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
)";
  return path;
}

bool NamespaceNetwork::ip(const std::vector<std::string>& args) {
  const CommandResult result = run_program(kIpProgram, args, 20s);
  last_error_ = result.err;
  return result.exit_code == 0;
}

}  // namespace augur::test
