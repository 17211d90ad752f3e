// jsonl_writer.hpp: writes episodes, tracks and ground truth as JSON Lines (format in docs/simulator.md).
#pragma once

#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "augur/sim/frame.hpp"

namespace augur::sim {

/// A FrameSink that writes one JSON object per line: a "header" line (write_header), then per
/// episode an "episode" line, per frame one "truth" line and one "track" line per confirmed
/// track, and an "episode_end" line. Continuous mode writes per frame one "truth" line per agent
/// and the tracks, an "instance" line per behavior placed, a "segment" line per truth segment as
/// it ends, and a closing "summary" line. Every line carries "type", and every track and truth
/// line carries "t" and "episode", so each line stands on its own.
/// The run summary of continuous mode as JSON (the recording's "summary" line, the experiment).
nlohmann::json summary_json(const ContinuousSummary& summary);

class JsonlWriter : public FrameSink {
 public:
  explicit JsonlWriter(std::ostream& out) : out_(&out) {}

  /// The first line: format id, seed, world, config.
  void write_header(const nlohmann::json& header);
  void begin_episode(const EpisodeSpec& spec, double t) override;
  void frame(const Frame& frame) override;
  void end_episode(const EpisodeSpec& spec, const EpisodeResult& result) override;
  void begin_instance(std::uint32_t agent, const EpisodeSpec& spec, double t) override;
  void segment(const TruthSegment& segment) override;
  void end_run(const ContinuousSummary& summary) override;

 private:
  void line(const nlohmann::json& j);
  std::ostream* out_;  // not owned; outlives the writer
};

}  // namespace augur::sim
