// render.hpp: `augur-sim render`: top-down pictures of an episode, like the paper's figures 1 and 2.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace augur::sim {

struct RenderOptions {
  std::uint64_t seed = 1;
  std::string out;             ///< FILE.png, or FILE.gif with `episode`
  bool episode = false;        ///< an animated GIF of the whole episode with live L bars
  std::string behavior;        ///< "" = a random one
  std::string setting = "paper";
  std::string world = "office";
  std::string behaviors_file;  ///< "" = the data directory's behaviors.json
  std::optional<double> noise_scale;  ///< unset: the setting's own
  std::string encoder;         ///< model set for the L bars; "" = the default set
  std::string models_dir;      ///< overrides `encoder`
};

/// Simulates one episode and draws it with matplotlib (/usr/bin/python3): the world, both robots,
/// the laser scan, the tracked agent with its 3-sigma covariance ellipse and its trail; the PNG
/// shows the moment 60 % of the lap is done. The L bars come from the model set scored in
/// process on the agent's track (the same core code augurd runs). Returns the exit code.
/// @throws SimError on bad input; 164 when the output cannot be written.
int run_render(const RenderOptions& options);

}  // namespace augur::sim
