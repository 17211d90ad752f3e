// config.cpp: parsing and validating augurd's JSON config.
#include "config.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "augur/core/error.hpp"

namespace augur::server {
namespace {

using nlohmann::json;

[[noreturn]] void bad_value(const std::string& source, const std::string& path,
                            const std::string& rule) {
  throw Error("augur.server.104", source, path, rule);
}

void reject_unknown_keys(const json& object, const std::string& source, const std::string& path,
                         std::initializer_list<const char*> known) {
  for (const auto& [key, value] : object.items()) {
    if (!key.empty() && key[0] == '_') continue;  // "_comment" and friends document the file
    bool is_known = false;
    for (const char* name : known) is_known = is_known || key == name;
    if (!is_known) {
      throw Error("augur.server.103", source, path + "/" + key, "unknown setting");
    }
  }
}

template <class T>
void read(const json& object, const char* key, T& target, const std::string& source,
          const std::string& path) {
  const auto it = object.find(key);
  if (it == object.end()) return;
  try {
    target = it->get<T>();
  } catch (const json::exception&) {
    bad_value(source, path + "/" + key,
              "has the wrong type (" + std::string(it->type_name()) + ")");
  }
}

void require_positive(double value, const std::string& source, const std::string& path) {
  if (!(std::isfinite(value) && value > 0.0)) bad_value(source, path, "must be a positive number");
}

/// "index" or "count" of "shard": a whole number in 0..2^32-1 (its range is checked by validate).
std::uint32_t read_shard_number(const json& shard, const char* key, std::uint32_t fallback,
                                const std::string& source) {
  const auto it = shard.find(key);
  if (it == shard.end()) return fallback;
  const std::string path = std::string("/shard/") + key;
  if (!it->is_number_integer()) bad_value(source, path, "must be a whole number");
  if (!it->is_number_unsigned() && it->get<std::int64_t>() < 0)
    bad_value(source, path, "must not be negative");
  const auto value = it->get<std::uint64_t>();
  if (value > UINT32_MAX) bad_value(source, path, "is too large");
  return static_cast<std::uint32_t>(value);
}

void validate_shard(const InstanceShard& shard, const std::string& source) {
  if (shard.count < 1) bad_value(source, "/shard/count", "must be at least 1 (1: no sharding)");
  if (shard.index >= shard.count) {
    bad_value(source, "/shard/index",
              "must be in 0.." + std::to_string(shard.count - 1) + " (below /shard/count, " +
                  std::to_string(shard.count) + ")");
  }
}

}  // namespace

InstanceShard parse_shard(const std::string& text, const std::string& source) {
  const auto bad = [&] {
    bad_value(source, "/shard",
              "--shard must be K/N, this instance's shard K of N instances (0 <= K < N), e.g. "
              "1/3; got \"" +
                  text + "\"");
  };
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == text.size()) bad();
  const auto number = [&](const std::string& digits) {
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) bad();
    return static_cast<std::uint32_t>(std::stoul(digits));
  };
  InstanceShard shard{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  validate_shard(shard, source);
  return shard;
}

DaemonConfig config_from_json(const json& root, const std::string& source, DaemonConfig config) {
  if (!root.is_object()) bad_value(source, "", "the config must be a JSON object");
  reject_unknown_keys(
      root, source, "",
      {"models_dir", "domain", "dds_config", "log_level", "workers", "max_agents", "idle_timeout_s",
       "status_period_s", "spin_us", "write_batch", "listener_intake", "estimate_topics", "shard",
       "standby", "standby_lease_s", "episode", "recognition"});
  read(root, "models_dir", config.models_dir, source, "");
  read(root, "domain", config.domain, source, "");
  read(root, "dds_config", config.dds_config, source, "");
  read(root, "log_level", config.log_level, source, "");
  read(root, "workers", config.workers, source, "");
  read(root, "max_agents", config.max_agents, source, "");
  read(root, "idle_timeout_s", config.idle_timeout_s, source, "");
  read(root, "status_period_s", config.status_period_s, source, "");
  read(root, "spin_us", config.spin_us, source, "");
  read(root, "write_batch", config.write_batch, source, "");
  read(root, "listener_intake", config.listener_intake, source, "");
  read(root, "estimate_topics", config.estimate_topics, source, "");
  read(root, "standby", config.standby, source, "");
  read(root, "standby_lease_s", config.standby_lease_s, source, "");
  const auto shard = root.find("shard");
  if (shard != root.end()) {
    if (!shard->is_object())
      bad_value(source, "/shard", "must be an object {\"index\": K, \"count\": N}");
    reject_unknown_keys(*shard, source, "/shard", {"index", "count"});
    config.shard.index = read_shard_number(*shard, "index", config.shard.index, source);
    config.shard.count = read_shard_number(*shard, "count", config.shard.count, source);
  }
  const auto episode = root.find("episode");
  if (episode != root.end()) {
    if (!episode->is_object()) bad_value(source, "/episode", "must be an object");
    reject_unknown_keys(*episode, source, "/episode",
                        {"track_lost_timeout_s", "standstill_speed", "standstill_time_s",
                         "restart_when_no_model_fits", "max_length_factor"});
    EpisodePolicy& policy = config.episode;
    read(*episode, "track_lost_timeout_s", policy.track_lost_timeout_s, source, "/episode");
    read(*episode, "standstill_speed", policy.standstill_speed, source, "/episode");
    read(*episode, "standstill_time_s", policy.standstill_time_s, source, "/episode");
    read(*episode, "restart_when_no_model_fits", policy.restart_when_no_model_fits, source,
         "/episode");
    read(*episode, "max_length_factor", policy.max_length_factor, source, "/episode");
  }
  const auto recognition = root.find("recognition");
  if (recognition != root.end()) {
    if (!recognition->is_object()) bad_value(source, "/recognition", "must be an object");
    reject_unknown_keys(*recognition, source, "/recognition",
                        {"mode", "start_llr", "confirm_llr", "density_confirm_llr", "min_fraction",
                         "end_llr_drop", "max_hypotheses", "exclusive"});
    RecognitionPolicy& policy = config.recognition;
    const std::string path = "/recognition";
    read(*recognition, "mode", policy.mode, source, path);
    read(*recognition, "start_llr", policy.start_llr, source, path);
    read(*recognition, "confirm_llr", policy.confirm_llr, source, path);
    read(*recognition, "density_confirm_llr", policy.density_confirm_llr, source, path);
    read(*recognition, "min_fraction", policy.min_fraction, source, path);
    read(*recognition, "end_llr_drop", policy.end_llr_drop, source, path);
    read(*recognition, "max_hypotheses", policy.max_hypotheses, source, path);
    read(*recognition, "exclusive", policy.exclusive, source, path);
  }
  validate(config, source);
  return config;
}

DaemonConfig load_config_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("augur.server.101", path, "file", "cannot read the config file");
  std::ostringstream text;
  text << in.rdbuf();
  json root;
  try {
    root = json::parse(text.str());
  } catch (const json::parse_error& e) {
    throw Error("augur.server.102", path, "byte " + std::to_string(e.byte),
                "not valid JSON (JSON has no comments; use \"_comment\" keys)");
  }
  return config_from_json(root, path);
}

void validate(const DaemonConfig& config, const std::string& source) {
  const std::string levels[] = {"debug", "info", "notice", "warning", "error"};
  bool level_known = false;
  for (const auto& level : levels) level_known = level_known || level == config.log_level;
  if (!level_known)
    bad_value(source, "/log_level", "must be debug, info, notice, warning or error");
  if (config.domain > 230) bad_value(source, "/domain", "must be a DDS domain id in 0..230");
  if (config.workers < 0 || config.workers > 64) {
    bad_value(source, "/workers", "must be in 0..64 (0: score on the DDS thread)");
  }
  if (config.max_agents < 1) bad_value(source, "/max_agents", "must be at least 1");
  if (config.spin_us > 10000) bad_value(source, "/spin_us", "must be in 0..10000 (microseconds)");
  if (config.estimate_topics != "single" && config.estimate_topics != "array" &&
      config.estimate_topics != "both") {
    bad_value(source, "/estimate_topics",
              "must be \"single\" (rt/augur/likelihoods), \"array\" "
              "(rt/augur/likelihood_arrays) or \"both\"");
  }
  validate_shard(config.shard, source);
  if (!(config.standby_lease_s >= 0.05 && config.standby_lease_s <= 60.0)) {
    bad_value(source, "/standby_lease_s",
              "must be a number of seconds in 0.05..60 (the heartbeat lease of a primary and "
              "its standby)");
  }
  require_positive(config.idle_timeout_s, source, "/idle_timeout_s");
  require_positive(config.status_period_s, source, "/status_period_s");
  require_positive(config.episode.track_lost_timeout_s, source, "/episode/track_lost_timeout_s");
  require_positive(config.episode.standstill_time_s, source, "/episode/standstill_time_s");
  if (!(config.episode.standstill_speed >= 0.0 && std::isfinite(config.episode.standstill_speed))) {
    bad_value(source, "/episode/standstill_speed", "must be a number >= 0");
  }
  const RecognitionPolicy& recognition = config.recognition;
  if (recognition.mode != "continuous" && recognition.mode != "episodes") {
    bad_value(source, "/recognition/mode", "must be \"continuous\" or \"episodes\"");
  }
  if (!std::isfinite(recognition.start_llr)) {
    bad_value(source, "/recognition/start_llr", "must be a finite number (nats)");
  }
  if (!std::isfinite(recognition.confirm_llr)) {
    bad_value(source, "/recognition/confirm_llr", "must be a finite number (nats)");
  }
  if (!std::isfinite(recognition.density_confirm_llr)) {
    bad_value(source, "/recognition/density_confirm_llr", "must be a finite number (nats)");
  }
  if (!(recognition.min_fraction >= 0.0 && recognition.min_fraction <= 1.0)) {
    bad_value(source, "/recognition/min_fraction", "must be in [0, 1]");
  }
  if (!(recognition.end_llr_drop >= 0.0 && std::isfinite(recognition.end_llr_drop))) {
    bad_value(source, "/recognition/end_llr_drop", "must be a number >= 0 (nats)");
  }
  if (recognition.max_hypotheses < 1 || recognition.max_hypotheses > 1024) {
    bad_value(source, "/recognition/max_hypotheses", "must be in 1..1024");
  }
  if (!(config.episode.max_length_factor >= 0.0 &&
        std::isfinite(config.episode.max_length_factor))) {
    bad_value(source, "/episode/max_length_factor", "must be a number >= 0 (0 disables)");
  }
}

nlohmann::json to_json(const DaemonConfig& config) {
  return {{"models_dir", config.models_dir},
          {"domain", config.domain},
          {"dds_config", config.dds_config},
          {"log_level", config.log_level},
          {"workers", config.workers},
          {"max_agents", config.max_agents},
          {"idle_timeout_s", config.idle_timeout_s},
          {"status_period_s", config.status_period_s},
          {"spin_us", config.spin_us},
          {"write_batch", config.write_batch},
          {"listener_intake", config.listener_intake},
          {"estimate_topics", config.estimate_topics},
          {"shard", {{"index", config.shard.index}, {"count", config.shard.count}}},
          {"standby", config.standby},
          {"standby_lease_s", config.standby_lease_s},
          {"episode",
           {{"track_lost_timeout_s", config.episode.track_lost_timeout_s},
            {"standstill_speed", config.episode.standstill_speed},
            {"standstill_time_s", config.episode.standstill_time_s},
            {"restart_when_no_model_fits", config.episode.restart_when_no_model_fits},
            {"max_length_factor", config.episode.max_length_factor}}},
          {"recognition",
           {{"mode", config.recognition.mode},
            {"start_llr", config.recognition.start_llr},
            {"confirm_llr", config.recognition.confirm_llr},
            {"density_confirm_llr", config.recognition.density_confirm_llr},
            {"min_fraction", config.recognition.min_fraction},
            {"end_llr_drop", config.recognition.end_llr_drop},
            {"max_hypotheses", config.recognition.max_hypotheses},
            {"exclusive", config.recognition.exclusive}}}};
}

}  // namespace augur::server
