// participant.cpp: DDS error checks and a participant on an explicitly created domain.
#include "augur/dds/participant.hpp"

#include <fstream>
#include <sstream>

#include "loopback_config.hpp"

namespace augur::dds {

dds_entity_t check(dds_entity_t result, const char* call) {
  if (result < 0) {
    throw Error("augur.dds.101", "dds", call,
                std::string("failed: ") + dds_strretcode(result));
  }
  return result;
}

void check_status(dds_return_t status, const char* call) { check(status, call); }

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

Participant::Participant(std::uint32_t domain_id, const std::string& config_file)
    : domain_id_(domain_id) {
  const std::string xml = dds_config_xml(config_file);
  const dds_entity_t domain = dds_create_domain(domain_id, xml.c_str());
  if (domain < 0 && domain != DDS_RETCODE_PRECONDITION_NOT_MET) {
    // PRECONDITION_NOT_MET: this process already created the domain (with its config).
    throw Error("augur.dds.103", config_file.empty() ? "<built-in loopback config>" : config_file,
                "domain " + std::to_string(domain_id),
                std::string("dds_create_domain failed: ") + dds_strretcode(domain) +
                    " (is the XML a valid Cyclone DDS config?)");
  }
  if (domain > 0) domain_ = domain;
  participant_ = dds_create_participant(domain_id, nullptr, nullptr);
  if (participant_ < 0) {
    const dds_entity_t failed = participant_;
    participant_ = 0;
    if (domain_ > 0) dds_delete(domain_);
    check(failed, "dds_create_participant");
  }
}

Participant::~Participant() {
  if (participant_ > 0) dds_delete(participant_);
  if (domain_ > 0) dds_delete(domain_);
}

dds_entity_t Participant::topic(const dds_topic_descriptor_t* descriptor, const char* name) const {
  return check(dds_create_topic(participant_, descriptor, name, nullptr, nullptr), "dds_create_topic");
}

}  // namespace augur::dds
