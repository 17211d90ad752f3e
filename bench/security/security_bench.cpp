// security_bench.cpp: what DDS Security costs: observation -> estimate latency and sustained
// throughput through a real augurd, with security off and on, in one run
// (bench/security/README.md).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "bench_support.hpp"

namespace {

namespace dds = augur::dds;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1,
                         static_cast<std::size_t>(p * static_cast<double>(values.size())))];
}

/// One model on external channel "bench" with 4 symbols, so every observation is an event.
void write_model(const std::string& path) {
  const nlohmann::json model = {
      {"format", "augur.behavior/1"},
      {"name", "bench"},
      {"version", "1"},
      {"description", "security benchmark"},
      {"encoder", {{"name", "external"}, {"channel", "bench"}, {"alphabet_size", 4}}},
      {"hmm",
       {{"pi", {0.5, 0.5}},
        {"A", {{0.9, 0.1}, {0.1, 0.9}}},
        {"B", {{0.4, 0.3, 0.2, 0.1}, {0.1, 0.2, 0.3, 0.4}}}}},
      {"expected_length", 4},
      {"threshold", 0.5}};
  std::ofstream(path) << model.dump(2);
}

struct Result {
  double p50_us = NAN;
  double p99_us = NAN;
  double estimates_per_s = NAN;
  std::size_t sent = 0;
  std::size_t received = 0;
};

/// The benchmark's client: writes observations, reads estimates (lossless), on one participant.
class Client {
 public:
  Client(std::uint32_t domain, const std::string& config) : participant_(domain, config) {
    const dds::Qos input = dds::input_stream_qos();
    const dds::Qos lossless = dds::lossless_reader_qos();
    writer_ =
        dds::check(dds_create_writer(participant_.handle(),
                                     participant_.topic(&augur_msgs_msg_dds__ObservationArray__desc,
                                                        dds::kObservationsTopic),
                                     input.get(), nullptr),
                   "dds_create_writer(observations)");
    reader_ = dds::check(
        dds_create_reader(
            participant_.handle(),
            participant_.topic(&augur_msgs_msg_dds__BehaviorEstimate__desc, dds::kLikelihoodsTopic),
            lossless.get(), nullptr),
        "dds_create_reader(likelihoods)");
  }

  bool wait_matched(std::chrono::seconds timeout) const {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      dds_publication_matched_status_t publication{};
      dds_subscription_matched_status_t subscription{};
      dds_get_publication_matched_status(writer_, &publication);
      dds_get_subscription_matched_status(reader_, &subscription);
      if (publication.current_count > 0 && subscription.current_count > 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

  /// One ObservationArray of `agents` agents, symbol `symbol`, sequence number `sequence`.
  void publish(std::uint64_t first_agent, std::size_t agents, std::uint64_t sequence) {
    std::vector<dds::Observation> observations(agents);
    const dds::Time stamp{static_cast<int32_t>(sequence), 0};
    for (std::size_t i = 0; i < agents; ++i) {
      observations[i] = dds::Observation{};
      observations[i].agent_id = first_agent + i;
      observations[i].encoder = const_cast<char*>("bench");
      observations[i].symbol = static_cast<std::uint32_t>((sequence + i) % 4);
      observations[i].sequence_number = sequence;
      observations[i].stamp = stamp;
    }
    dds::ObservationArray batch{};
    batch.header.stamp = stamp;
    batch.header.frame_id = const_cast<char*>("bench");
    batch.observations._buffer = observations.data();
    batch.observations._length = static_cast<uint32_t>(agents);
    batch.observations._maximum = batch.observations._length;
    dds::check_status(dds_write(writer_, &batch), "dds_write(observations)");
  }

  /// Takes what has arrived; returns how many estimates.
  std::size_t take() {
    constexpr int kBatch = 256;
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int count = dds_take(reader_, samples, infos, kBatch, kBatch);
    std::size_t valid = 0;
    for (int i = 0; i < count; ++i) valid += infos[i].valid_data ? 1 : 0;
    if (count > 0) dds_return_loan(reader_, samples, count);
    return valid;
  }

 private:
  dds::Participant participant_;
  dds_entity_t writer_ = 0;
  dds_entity_t reader_ = 0;
};

Result measure(std::uint32_t domain, const std::string& daemon_config,
               const std::string& client_config, const std::string& models, const std::string& dir,
               std::size_t events, std::size_t frames, std::size_t agents_per_frame) {
  std::vector<std::string> argv{AUGURD_PATH, "--models", models, "--domain", std::to_string(domain),
                                "--workers", "0"};
  if (!daemon_config.empty()) argv.insert(argv.end(), {"--dds-config", daemon_config});
  const augur::bench::ChildProcess daemon =
      augur::bench::spawn(argv, dir + "/augurd-" + std::to_string(domain) + ".log");
  Result result;
  {
    Client client(domain, client_config);
    if (!client.wait_matched(std::chrono::seconds(20))) {
      std::fprintf(stderr, "security_bench: augurd on domain %u did not match\n", domain);
      std::exit(1);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // key exchange of every endpoint
    // Latency: ping-pong, one agent, the next observation when the previous estimate arrived.
    std::vector<double> latencies_us;
    std::uint64_t sequence = 1;
    for (std::size_t i = 0; i < events; ++i, ++sequence) {
      const auto sent = Clock::now();
      client.publish(1, 1, sequence);
      while (client.take() == 0) {
        if (Clock::now() - sent > std::chrono::seconds(5)) break;
      }
      latencies_us.push_back(
          std::chrono::duration<double, std::micro>(Clock::now() - sent).count());
    }
    std::fprintf(stderr, "security_bench: domain %u: %zu ping-pong events done\n", domain, events);
    result.p50_us = percentile(latencies_us, 0.5);
    result.p99_us = percentile(latencies_us, 0.99);
    // Throughput: frames of `agents_per_frame` agents as fast as flow control allows.
    const auto start = Clock::now();
    for (std::size_t frame = 0; frame < frames; ++frame, ++sequence) {
      client.publish(1000, agents_per_frame, sequence);
      result.received += client.take();
    }
    result.sent = frames * agents_per_frame;
    auto last = Clock::now();
    while (result.received < result.sent && Clock::now() - last < std::chrono::seconds(3)) {
      const std::size_t got = client.take();
      if (got > 0) last = Clock::now();
      result.received += got;
    }
    result.estimates_per_s =
        static_cast<double>(result.received) / std::chrono::duration<double>(last - start).count();
  }
  augur::bench::finish(daemon, true);
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t events = argc > 1 ? std::stoul(argv[1]) : 2000;
  const std::size_t frames = argc > 2 ? std::stoul(argv[2]) : 400;
  const std::size_t agents = argc > 3 ? std::stoul(argv[3]) : 250;
  char pattern[] = "/tmp/augur-security-bench-XXXXXX";
  const std::string dir = mkdtemp(pattern);
  fs::create_directories(dir + "/models");
  write_model(dir + "/models/bench.json");
  if (augur::bench::run_to_exit({AUGUR_CLI_PATH, "security", "init", dir + "/dds"},
                                dir + "/init.log") != 0) {
    std::fprintf(stderr, "security_bench: augur security init failed (see %s/init.log)\n",
                 dir.c_str());
    return 1;
  }
  const Result off = measure(152, "", "", dir + "/models", dir, events, frames, agents);
  const Result on =
      measure(153, dir + "/dds/augurd/cyclonedds.xml", dir + "/dds/admin/cyclonedds.xml",
              dir + "/models", dir, events, frames, agents);
  std::printf("security_bench: %zu ping-pong events, %zu frames x %zu agents, augurd --workers 0\n",
              events, frames, agents);
  std::printf("%-10s %12s %12s %16s %14s\n", "security", "p50 (us)", "p99 (us)", "estimates/s",
              "received");
  for (const auto& [name, r] : {std::pair<const char*, Result>{"off", off}, {"on", on}}) {
    std::printf("%-10s %12.1f %12.1f %16.0f %7zu/%zu\n", name, r.p50_us, r.p99_us,
                r.estimates_per_s, r.received, r.sent);
  }
  std::printf("ratio on/off: p50 %.2f, p99 %.2f, throughput %.2f\n", on.p50_us / off.p50_us,
              on.p99_us / off.p99_us, on.estimates_per_s / off.estimates_per_s);
  fs::remove_all(dir);
  return off.received == off.sent && on.received == on.sent ? 0 : 1;
}
