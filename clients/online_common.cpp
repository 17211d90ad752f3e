// online_common.cpp: shared DDS options and helpers of the online commands.
#include "online_common.hpp"

#include <csignal>

namespace augur::cli {

void add_online_options(CLI::App& command, OnlineOptions& options) {
  command.add_option("--domain", options.domain, "DDS domain id of augurd (default 0)");
  command.add_option("--dds-config", options.dds_config,
                     "Cyclone DDS XML config; default: built-in loopback-only config");
  command.add_flag("--json", options.json, "print JSON for scripts");
  command.add_option("--timeout", options.timeout_s, "seconds to wait for augurd (default 5)");
}

dds_entity_t make_reader(const dds::Participant& participant, const dds_topic_descriptor_t* descriptor,
                         const char* topic_name, const dds::Qos& qos) {
  const dds_entity_t topic = participant.topic(descriptor, topic_name);
  return dds::check(dds_create_reader(participant.handle(), topic, qos.get(), nullptr), "dds_create_reader");
}

dds_entity_t make_writer(const dds::Participant& participant, const dds_topic_descriptor_t* descriptor,
                         const char* topic_name, const dds::Qos& qos) {
  const dds_entity_t topic = participant.topic(descriptor, topic_name);
  return dds::check(dds_create_writer(participant.handle(), topic, qos.get(), nullptr), "dds_create_writer");
}

void exit_with(int code) {
  throw CLI::RuntimeError(code);
}

namespace {
volatile std::sig_atomic_t g_stop_requested = 0;
extern "C" void request_stop(int) {
  g_stop_requested = 1;
}
}  // namespace

void install_stop_handlers() {
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
}

bool stop_requested() {
  return g_stop_requested != 0;
}

}  // namespace augur::cli
