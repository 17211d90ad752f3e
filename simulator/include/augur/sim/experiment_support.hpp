// experiment_support.hpp: what both experiments share: waiting, a DDS domain of their own, writing
// outputs.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace augur::sim {

/// Polls `pred` every 20 ms for at most `seconds`; true as soon as it holds.
template <typename Pred>
bool wait_until(Pred pred, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
}

/// True when some participant other than a fresh probe's own shows up on `domain` (loopback)
/// within `seconds`: another experiment, augurd or simulator that would mix with this one.
bool domain_in_use(std::uint32_t domain, double seconds);

/// The experiment's domain: `requested` if no one else is on it; by default a free one of
/// 201-230, tried in random order, so experiments run side by side never mix.
/// @throws SimError 165 when the named domain, or every domain tried, is in use.
std::uint32_t choose_domain(const std::optional<std::uint32_t>& requested);

/// Writes `text` to `path`. @throws SimError 164 when it cannot.
void write_file(const std::filesystem::path& path, const std::string& text);

/// Runs the data directory's scripts/`script` with /usr/bin/python3 and `arguments` as its
/// argument vector (posix_spawn, never a shell, so any path is safe) and waits for it. True when
/// it exists, ran and exited 0.
bool run_plot_script(const std::string& script, const std::vector<std::string>& arguments);

}  // namespace augur::sim
