// watch_view.hpp: what `augur watch` shows, one block per agent: its latest estimates, its live
// detections and the truth when augur-sim publishes it. Pure: JSON views in, text out.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

namespace augur::cli {

/// Horizontal bar of `width` cells for a value in [0, 1] (Unicode blocks).
std::string bar(double value, int width);

/// The state of every agent seen, built from the samples as augur::dds::to_json writes them.
class WatchView {
 public:
  /// Draws at most `shown_agents` blocks: the agents updated most recently, sorted by id.
  explicit WatchView(std::size_t shown_agents);

  /// A BehaviorEstimate: replaces the agent's latest estimate on its encoder.
  void add_estimate(const nlohmann::json& estimate);
  /// A BehaviorDetection: started and confirmed instances are live; an ended or abandoned one
  /// leaves them and joins the agent's few most recent finished instances.
  void add_detection(const nlohmann::json& detection);
  /// A GroundTruth sample (augur-sim): the behavior under way now on that track ("" for none);
  /// track 0 (no track follows the agent) is skipped.
  void add_ground_truth(std::uint64_t track_id, const std::string& behavior);
  /// A TruthSegment (augur-sim): a finished stretch of one track; track 0 (no track) is skipped.
  void add_truth_segment(const nlohmann::json& segment);

  /// The whole screen: a title line, then one block per shown agent.
  std::string render(std::uint32_t domain) const;

  std::size_t agent_count() const { return agents_.size(); }

 private:
  struct Agent {
    std::uint64_t last_update = 0;                    ///< recency, for the choice of shown agents
    std::map<std::string, nlohmann::json> estimates;  ///< by encoder
    std::map<std::pair<std::string, std::uint64_t>, nlohmann::json>
        live;                             ///< by (behavior, hypothesis)
    std::deque<nlohmann::json> finished;  ///< the latest ended or abandoned instances, newest last
    bool has_truth_now = false;
    std::string truth_now;                      ///< from GroundTruth; "" when none is under way
    std::deque<nlohmann::json> truth_segments;  ///< the latest TruthSegments, newest last
  };

  Agent& touch(std::uint64_t agent_id);
  void render_agent(std::ostream& out, std::uint64_t agent_id, const Agent& agent) const;

  std::size_t shown_agents_;
  std::uint64_t updates_ = 0;
  std::map<std::uint64_t, Agent> agents_;
};

}  // namespace augur::cli
