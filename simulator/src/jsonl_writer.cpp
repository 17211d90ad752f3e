// jsonl_writer.cpp: JSON Lines serialisation of a recording.
#include "augur/sim/jsonl_writer.hpp"

namespace augur::sim {

void JsonlWriter::line(const nlohmann::json& j) { *out_ << j.dump() << '\n'; }

void JsonlWriter::write_header(const nlohmann::json& header) {
  nlohmann::json j = header;
  j["type"] = "header";
  j["format"] = "augur.sim.record/1";
  line(j);
}

void JsonlWriter::begin_episode(const EpisodeSpec& spec, double t) {
  nlohmann::json waypoints = nlohmann::json::array();
  for (const auto& w : spec.path.waypoints) waypoints.push_back({w.x, w.y});
  line({{"type", "episode"},
        {"t", t},
        {"episode", spec.index},
        {"behavior", spec.behavior},
        {"heading", spec.params.heading},
        {"scale", spec.params.scale},
        {"direction", spec.params.clockwise ? "cw" : "ccw"},
        {"origin", {spec.params.origin.x, spec.params.origin.y}},
        {"start_vertex", spec.params.start_vertex},
        {"path_length", spec.path.length()},
        {"perimeter", spec.path.perimeter},
        {"waypoints", waypoints},
        {"seed", spec.seed}});
}

void JsonlWriter::frame(const Frame& f) {
  // The truth line of one agent; continuous runs add which agent and which of its instances.
  const auto truth_line = [&](const auto& truth) {
    return nlohmann::json{{"type", "truth"},
                          {"t", f.t},
                          {"episode", f.episode},
                          {"agent_id", truth.agent_id},
                          {"x", truth.pose.x},
                          {"y", truth.pose.y},
                          {"theta", truth.pose.theta},
                          {"vx", truth.velocity.x},
                          {"vy", truth.velocity.y},
                          {"behavior", truth.behavior},
                          {"fraction", truth.fraction}};
  };
  if (f.agents == nullptr) {
    line(truth_line(f.truth));
  } else {
    for (const auto& truth : *f.agents) {
      nlohmann::json j = truth_line(truth);
      j["agent"] = truth.agent;
      j["instance"] = truth.instance;
      line(j);
    }
  }
  for (const auto& tr : *f.tracks) {
    line({{"type", "track"},
          {"t", f.t},
          {"episode", f.episode},
          {"agent_id", tr.id},
          {"x", tr.x},
          {"y", tr.y},
          {"vx", tr.vx},
          {"vy", tr.vy},
          {"cov", tr.covariance},
          {"coasting", tr.coasting},
          {"frame_id", "map"}});
  }
}

void JsonlWriter::begin_instance(std::uint32_t agent, const EpisodeSpec& spec, double t) {
  nlohmann::json waypoints = nlohmann::json::array();
  for (const auto& w : spec.path.waypoints) waypoints.push_back({w.x, w.y});
  line({{"type", "instance"},
        {"t", t},
        {"agent", agent},
        {"instance", spec.index},
        {"behavior", spec.behavior},
        {"heading", spec.params.heading},
        {"scale", spec.params.scale},
        {"direction", spec.params.clockwise ? "cw" : "ccw"},
        {"origin", {spec.params.origin.x, spec.params.origin.y}},
        {"start_vertex", spec.params.start_vertex},
        {"path_length", spec.path.length()},
        {"perimeter", spec.path.perimeter},
        {"waypoints", waypoints}});
}

void JsonlWriter::segment(const TruthSegment& s) {
  line({{"type", "segment"},
        {"agent", s.agent},
        {"track_id", s.track_id},
        {"behavior", s.behavior},
        {"start", s.start},
        {"end", s.end}});
}

void JsonlWriter::end_run(const ContinuousSummary& summary) {
  line({{"type", "summary"}, {"t", summary.t_end}, {"summary", summary_json(summary)}});
  out_->flush();
}

nlohmann::json summary_json(const ContinuousSummary& summary) {
  nlohmann::json agents = nlohmann::json::array();
  for (const auto& a : summary.agents) {
    agents.push_back({{"agent", a.agent},
                      {"behaviors_completed", a.behaviors_completed},
                      {"behaviors_abandoned", a.behaviors_abandoned},
                      {"placement_retries", a.placement_retries},
                      {"identity_switches", a.identity_switches},
                      {"tracks_lost", a.tracks_lost},
                      {"frames", a.frames},
                      {"frames_tracked", a.frames_tracked},
                      {"track_ids", a.track_ids}});
  }
  return {{"duration", summary.t_end - summary.t_start},
          {"frames", summary.frames},
          {"identity_switches", summary.identity_switches()},
          {"agents", agents}};
}

void JsonlWriter::end_episode(const EpisodeSpec& spec, const EpisodeResult& r) {
  line({{"type", "episode_end"},
        {"t", r.t_end},
        {"episode", spec.index},
        {"behavior", spec.behavior},
        {"completed", r.completed},
        {"duration", r.t_end - r.t_start},
        {"distance", r.distance},
        {"frames", r.frames},
        {"frames_tracked", r.frames_tracked},
        {"track_ids", r.track_ids}});
  out_->flush();
}

}  // namespace augur::sim
