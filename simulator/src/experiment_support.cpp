// experiment_support.cpp: a DDS domain of the experiment's own, and writing its outputs.
#include "augur/sim/experiment_support.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>

#include "augur/dds/participant.hpp"
#include "augur/sim/data_files.hpp"
#include "augur/sim/error.hpp"

extern char** environ;

namespace augur::sim {

bool domain_in_use(std::uint32_t domain, double seconds) {
  dds::Participant probe(domain, "");
  dds_guid_t own{};
  dds::check_status(dds_get_guid(probe.handle(), &own), "dds_get_guid");
  const dds_entity_t participants = dds::check(
      dds_create_reader(probe.handle(), DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
      "dds_create_reader(DCPSParticipant)");
  return wait_until(
      [&] {
        void* samples[16] = {nullptr};
        dds_sample_info_t info[16];
        const int n = dds_read(participants, samples, info, 16, 16);
        bool other = false;
        for (int i = 0; i < n; ++i) {
          const auto* p = static_cast<const dds_builtintopic_participant_t*>(samples[i]);
          other = other || (info[i].valid_data && std::memcmp(&p->key, &own, sizeof own) != 0);
        }
        if (n > 0) dds_return_loan(participants, samples, n);
        return other;
      },
      seconds);
}

std::uint32_t choose_domain(const std::optional<std::uint32_t>& requested) {
  constexpr double kDiscovery = 1.0;  // s: loopback discovery answers in well under this
  if (requested) {
    if (domain_in_use(*requested, kDiscovery)) {
      throw SimError(165, "domain " + std::to_string(*requested),
                     "other DDS participants are on it (another experiment, augurd or simulator; "
                     "one that was killed holds it until its lease ends); pass another --domain");
    }
    return *requested;
  }
  constexpr std::uint32_t kFirstAutoDomain = 201, kAutoDomains = 30;
  std::mt19937 rng(std::random_device{}());
  for (int attempt = 0; attempt < 8; ++attempt) {
    const std::uint32_t domain =
        kFirstAutoDomain + static_cast<std::uint32_t>(rng() % kAutoDomains);
    if (!domain_in_use(domain, kDiscovery)) return domain;
  }
  throw SimError(165, "domains 201-230", "8 tried, every one in use; pass a free --domain");
}

void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw SimError(164, path.string(), "cannot write");
}

bool run_plot_script(const std::string& script, const std::vector<std::string>& arguments) {
  const std::filesystem::path path = std::filesystem::path(data_dir()) / "scripts" / script;
  if (!std::filesystem::exists(path)) return false;
  std::vector<std::string> words = {"/usr/bin/python3", path.string()};
  words.insert(words.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (auto& word : words) argv.push_back(word.data());
  argv.push_back(nullptr);
  pid_t child = 0;
  if (posix_spawn(&child, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return false;
  int status = 0;
  while (waitpid(child, &status, 0) < 0) {
    if (errno != EINTR) return false;
  }
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace augur::sim
