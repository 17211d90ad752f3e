// participant.cpp: DDS error checks and a participant on an explicitly created domain.
#include "augur/dds/participant.hpp"

#include <chrono>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "augur/dds/input_limits.hpp"
#include "loopback_config.hpp"

namespace augur::dds {

dds_entity_t check(dds_entity_t result, const char* call) {
  if (result < 0) {
    throw Error("augur.dds.101", "dds", call, std::string("failed: ") + dds_strretcode(result));
  }
  return result;
}

void check_status(dds_return_t status, const char* call) {
  check(status, call);
}

bool wait_for_readers(dds_entity_t writer, double wait_s, std::uint32_t readers) {
  constexpr auto kReaderSideDiscovery = std::chrono::milliseconds(500);
  constexpr auto kPoll = std::chrono::milliseconds(10);
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration<double>(wait_s);
  while (Clock::now() < deadline) {
    dds_publication_matched_status_t status{};
    dds_get_publication_matched_status(writer, &status);
    if (status.current_count >= readers) {
      std::this_thread::sleep_for(kReaderSideDiscovery);
      return true;
    }
    std::this_thread::sleep_for(kPoll);
  }
  return false;
}

std::string dds_config_xml(const std::string& config_file) {
  if (config_file.empty()) return kLoopbackConfigXml;
  std::ifstream in(config_file, std::ios::binary);
  if (!in) {
    throw Error("augur.dds.102", config_file, "file", "cannot read the DDS config file");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

namespace {

/// The domains this process created, shared by every Participant on them: a domain is deleted
/// with its last Participant, never while another one still uses it (deleting a domain deletes
/// every participant on it).
struct OpenDomain {
  dds_entity_t handle = 0;  // 0 when someone else in the process created it
  std::string config_xml;
  int users = 0;
};
std::mutex open_domains_mutex;
std::map<std::uint32_t, OpenDomain>& open_domains() {
  static std::map<std::uint32_t, OpenDomain> domains;
  return domains;
}

/// What set_config_overlay laid over every new domain's config (guarded by open_domains_mutex).
std::string& config_overlay() {
  static std::string overlay;
  return overlay;
}

std::string config_name(const std::string& config_file) {
  return config_file.empty() ? "<built-in loopback config>" : config_file;
}

/// Creates the domain, or joins the one this process already has with the same config.
void acquire_domain(std::uint32_t domain_id, const std::string& config_file) {
  std::string xml = dds_config_xml(config_file);
  std::lock_guard<std::mutex> lock(open_domains_mutex);
  if (!config_overlay().empty()) xml += "," + config_overlay();
  auto found = open_domains().find(domain_id);
  if (found != open_domains().end()) {
    if (found->second.config_xml != xml) {
      throw Error("augur.dds.104", config_name(config_file), "domain " + std::to_string(domain_id),
                  "this process already uses the domain with another DDS config (Cyclone has one "
                  "config per domain and process)");
    }
    ++found->second.users;
    return;
  }
  const dds_entity_t domain = dds_create_domain(domain_id, xml.c_str());
  if (domain < 0 && domain != DDS_RETCODE_PRECONDITION_NOT_MET) {
    // PRECONDITION_NOT_MET: code outside Participant created the domain (with its config).
    throw Error("augur.dds.103", config_name(config_file), "domain " + std::to_string(domain_id),
                std::string("dds_create_domain failed: ") + dds_strretcode(domain) +
                    " (is the XML a valid Cyclone DDS config?)");
  }
  open_domains()[domain_id] = OpenDomain{domain > 0 ? domain : 0, xml, 1};
}

void release_domain(std::uint32_t domain_id) {
  std::lock_guard<std::mutex> lock(open_domains_mutex);
  auto found = open_domains().find(domain_id);
  if (found == open_domains().end() || --found->second.users > 0) return;
  if (found->second.handle > 0) dds_delete(found->second.handle);
  open_domains().erase(found);
}

}  // namespace

void set_config_overlay(const std::string& overlay_xml) {
  std::lock_guard<std::mutex> lock(open_domains_mutex);
  config_overlay() = overlay_xml;
}

Participant::Participant(std::uint32_t domain_id, const std::string& config_file)
    : domain_id_(domain_id) {
  acquire_domain(domain_id, config_file);
  participant_ = dds_create_participant(domain_id, nullptr, nullptr);
  if (participant_ < 0) {
    const dds_entity_t failed = participant_;
    participant_ = 0;
    release_domain(domain_id);
    check(failed, "dds_create_participant");
  }
}

Participant::~Participant() {
  if (participant_ > 0) dds_delete(participant_);
  release_domain(domain_id_);
}

dds_entity_t Participant::topic(const dds_topic_descriptor_t* descriptor, const char* name) const {
  return check(dds_create_topic(participant_, descriptor, name, nullptr, nullptr),
               "dds_create_topic");
}

}  // namespace augur::dds
