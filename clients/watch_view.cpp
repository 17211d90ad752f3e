// watch_view.cpp: the per-agent blocks of `augur watch` (estimates, detections, truth) as text.
#include "watch_view.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <vector>

namespace augur::cli {
namespace {

using nlohmann::json;

/// Finished detections and truth segments kept per agent.
constexpr std::size_t kRecentPerAgent = 3;
/// Agents remembered at least (the least recently updated beyond it are forgotten).
constexpr std::size_t kRememberedAgents = 64;

double number_or_zero(const json& value) {
  return value.is_number() ? value.get<double>() : 0.0;
}

double field(const json& object, const char* key) {
  const auto it = object.find(key);
  return it == object.end() ? 0.0 : number_or_zero(*it);
}

std::string text(const json& object, const char* key) {
  const auto it = object.find(key);
  return it == object.end() || !it->is_string() ? std::string() : it->get<std::string>();
}

/// {"sec", "nanosec"} in seconds.
double time_s(const json& time) {
  return field(time, "sec") + field(time, "nanosec") * 1e-9;
}

/// {"sec", "nanosec"} as seconds with two decimals.
std::string seconds(const json& time) {
  const double value = time_s(time);
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << value;
  return out.str();
}

std::string two_decimals(double value) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << value;
  return out.str();
}

void render_estimate(std::ostream& out, const std::string& encoder, const json& estimate) {
  const std::string best = text(estimate, "most_likely");
  out << "  " << encoder << "  episode " << estimate.value("episode", 0) << "  t "
      << estimate.value("t", 0) << "  symbol " << estimate.value("symbol", 0)
      << "  most likely: " << (best.empty() ? "(none fits)" : best) << "\n";
  out << "  " << std::left << std::setw(16) << "model" << std::setw(24) << "L (non-exclusive)"
      << std::setw(24) << "posterior"
      << "done\n";
  for (const json& score : estimate.value("scores", json::array())) {
    const double likelihood = field(score, "likelihood");
    const double posterior = field(score, "posterior");
    const double fraction = field(score, "fraction");
    out << (score.value("occurring", false) ? "* " : "  ") << std::left << std::setw(16)
        << text(score, "model").substr(0, 15) << bar(likelihood, 16) << " " << std::fixed
        << std::setprecision(2) << std::setw(6) << likelihood << bar(posterior, 16) << " "
        << std::setw(6) << posterior << std::setprecision(0) << std::setw(4) << fraction * 100
        << "%\n";
  }
}

}  // namespace

std::string bar(double value, int width) {
  if (!std::isfinite(value)) value = 0.0;
  const double clamped = std::clamp(value, 0.0, 1.0);
  const int eighths = static_cast<int>(std::lround(clamped * width * 8));
  static const char* const partial[] = {"", "▏", "▎", "▍", "▌", "▋", "▊", "▉"};
  std::string out;
  for (int i = 0; i < eighths / 8; ++i) out += "█";
  if (eighths % 8 != 0) out += partial[eighths % 8];
  const int used = eighths / 8 + (eighths % 8 != 0 ? 1 : 0);
  out += std::string(static_cast<std::size_t>(std::max(0, width - used)), ' ');
  return out;
}

WatchView::WatchView(std::size_t shown_agents)
    : shown_agents_(std::max<std::size_t>(1, shown_agents)) {}

WatchView::Agent& WatchView::touch(std::uint64_t agent_id) {
  Agent& agent = agents_[agent_id];
  agent.last_update = ++updates_;
  const std::size_t remembered = std::max(kRememberedAgents, 4 * shown_agents_);
  if (agents_.size() > remembered) {
    auto oldest = agents_.begin();
    for (auto it = agents_.begin(); it != agents_.end(); ++it) {
      if (it->second.last_update < oldest->second.last_update) oldest = it;
    }
    agents_.erase(oldest);  // never the one just touched: it is the most recent
  }
  return agents_.at(agent_id);
}

void WatchView::add_estimate(const json& estimate) {
  Agent& agent = touch(estimate.value("agent_id", std::uint64_t{0}));
  agent.estimates[text(estimate, "encoder")] = estimate;
}

void WatchView::add_detection(const json& detection) {
  Agent& agent = touch(detection.value("agent_id", std::uint64_t{0}));
  const auto key =
      std::make_pair(text(detection, "behavior"), detection.value("hypothesis", std::uint64_t{0}));
  const std::string state = text(detection, "state");
  if (state == "ended" || state == "abandoned") {
    agent.live.erase(key);
    agent.finished.push_back(detection);
    if (agent.finished.size() > kRecentPerAgent) agent.finished.pop_front();
  } else {
    agent.live[key] = detection;
  }
}

void WatchView::add_ground_truth(std::uint64_t track_id, const std::string& behavior) {
  if (track_id == 0) return;
  Agent& agent = touch(track_id);
  agent.has_truth_now = true;
  agent.truth_now = behavior;
}

void WatchView::add_truth_segment(const json& segment) {
  const auto track_id = segment.value("track_id", std::uint64_t{0});
  if (track_id == 0) return;
  Agent& agent = touch(track_id);
  agent.truth_segments.push_back(segment);
  if (agent.truth_segments.size() > kRecentPerAgent) agent.truth_segments.pop_front();
}

void WatchView::render_agent(std::ostream& out, std::uint64_t agent_id, const Agent& agent) const {
  out << "agent " << agent_id;
  if (agent.has_truth_now) {
    out << "  truth: " << (agent.truth_now.empty() ? "none" : agent.truth_now);
  }
  out << "\n";
  for (const auto& [encoder, estimate] : agent.estimates) render_estimate(out, encoder, estimate);

  std::vector<const json*> live;
  for (const auto& [key, detection] : agent.live) live.push_back(&detection);
  std::sort(live.begin(), live.end(), [](const json* a, const json* b) {
    return time_s(a->value("start", json::object())) < time_s(b->value("start", json::object()));
  });
  if (live.empty()) out << "  detections: none under way\n";
  for (std::size_t i = 0; i < live.size(); ++i) {
    const json& detection = *live[i];
    out << (i == 0 ? "  detections: " : "              ") << text(detection, "behavior") << " "
        << text(detection, "state") << " since "
        << seconds(detection.value("start", json::object())) << " s  (t " << detection.value("t", 0)
        << ", L " << two_decimals(field(detection, "likelihood")) << ", posterior "
        << two_decimals(field(detection, "posterior")) << ", confidence "
        << two_decimals(field(detection, "confidence")) << ")\n";
  }
  for (std::size_t i = 0; i < agent.finished.size(); ++i) {
    const json& detection = agent.finished[agent.finished.size() - 1 - i];  // newest first
    out << (i == 0 ? "  finished:   " : "              ") << text(detection, "behavior") << " "
        << text(detection, "state") << " " << seconds(detection.value("start", json::object()))
        << "–" << seconds(detection.value("end", json::object())) << " s  (confidence "
        << two_decimals(field(detection, "confidence")) << ")\n";
  }
  if (!agent.truth_segments.empty()) {
    out << "  truth segments:";
    for (const json& segment : agent.truth_segments) {
      out << " " << text(segment, "behavior") << " "
          << seconds(segment.value("start", json::object())) << "–"
          << seconds(segment.value("end", json::object())) << " s;";
    }
    out << "\n";
  }
}

std::string WatchView::render(std::uint32_t domain) const {
  std::vector<std::pair<std::uint64_t, const Agent*>> shown;
  for (const auto& [agent_id, agent] : agents_) shown.emplace_back(agent_id, &agent);
  if (shown.size() > shown_agents_) {
    std::nth_element(
        shown.begin(), shown.begin() + static_cast<std::ptrdiff_t>(shown_agents_), shown.end(),
        [](const auto& a, const auto& b) { return a.second->last_update > b.second->last_update; });
    shown.resize(shown_agents_);
    std::sort(shown.begin(), shown.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
  }
  std::ostringstream out;
  out << "augur watch  domain " << domain << "  " << agents_.size() << " agents";
  if (shown.size() < agents_.size()) out << " (the " << shown.size() << " most recent shown)";
  out << "   (Ctrl-C to quit)\n\n";
  for (const auto& [agent_id, agent] : shown) {
    render_agent(out, agent_id, *agent);
    out << "\n";
  }
  return out.str();
}

}  // namespace augur::cli
