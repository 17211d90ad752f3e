// config_test.cpp: augurd's config: defaults, "_comment" keys, error ids and messages, the shipped
// example.
#include "config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "augur/core/error.hpp"

namespace augur::server {
namespace {

using ::testing::HasSubstr;

std::string error_of(const nlohmann::json& json) {
  try {
    config_from_json(json, "augurd.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// The defaults are safe: loopback-only DDS (no dds_config), bounded agents.
TEST(Config, DefaultsAreSafe) {
  const DaemonConfig config;
  EXPECT_EQ(config.dds_config, "");
  EXPECT_EQ(config.max_agents, 10000u);
  EXPECT_EQ(config.workers, 2);
  EXPECT_NO_THROW(validate(config, "<defaults>"));
}

// Keys starting with "_" document the file and are ignored; every setting is read.
TEST(Config, ReadsSettingsAndIgnoresCommentKeys) {
  const auto config = config_from_json(
      {{"_comment", "hello"},
       {"models_dir", "/m"},
       {"domain", 7},
       {"workers", 3},
       {"listener_intake", false},
       {"episode",
        {{"_comment", "x"}, {"standstill_time_s", 1.5}, {"restart_when_no_model_fits", false}}}},
      "augurd.json");
  EXPECT_EQ(config.models_dir, "/m");
  EXPECT_FALSE(config.listener_intake);
  EXPECT_TRUE(DaemonConfig{}.listener_intake);
  EXPECT_EQ(config.domain, 7u);
  EXPECT_EQ(config.workers, 3);
  EXPECT_EQ(config.episode.standstill_time_s, 1.5);
  EXPECT_FALSE(config.episode.restart_when_no_model_fits);
  EXPECT_EQ(config.episode.track_lost_timeout_s, 2.0);
}

// Unknown keys, wrong types and bad values name the file, the JSON pointer and the rule.
TEST(Config, ErrorsNameTheSettingAndTheRule) {
  EXPECT_EQ(error_of({{"max_agentz", 1}}),
            "augurd.json: /max_agentz: unknown setting [augur.server.103]");
  EXPECT_EQ(error_of({{"episode", {{"standstill", 1}}}}),
            "augurd.json: /episode/standstill: unknown setting [augur.server.103]");
  EXPECT_EQ(error_of({{"workers", "two"}}),
            "augurd.json: /workers: has the wrong type (string) [augur.server.104]");
  EXPECT_EQ(
      error_of({{"workers", -1}}),
      "augurd.json: /workers: must be in 0..64 (0: score on the DDS thread) [augur.server.104]");
  EXPECT_EQ(error_of({{"idle_timeout_s", -1}}),
            "augurd.json: /idle_timeout_s: must be a positive number [augur.server.104]");
  EXPECT_EQ(
      error_of({{"log_level", "loud"}}),
      "augurd.json: /log_level: must be debug, info, notice, warning or error [augur.server.104]");
  EXPECT_EQ(error_of({{"domain", 231}}),
            "augurd.json: /domain: must be a DDS domain id in 0..230 [augur.server.104]");
  EXPECT_EQ(error_of({{"spin_us", 10001}}),
            "augurd.json: /spin_us: must be in 0..10000 (microseconds) [augur.server.104]");
  EXPECT_EQ(
      error_of({{"recognition", {{"mode", "spotting"}}}}),
      "augurd.json: /recognition/mode: must be \"continuous\" or \"episodes\" [augur.server.104]");
  EXPECT_EQ(error_of({{"recognition", {{"min_fraction", 1.5}}}}),
            "augurd.json: /recognition/min_fraction: must be in [0, 1] [augur.server.104]");
  EXPECT_EQ(error_of({{"recognition", {{"density_confirm_llr", "high"}}}}),
            "augurd.json: /recognition/density_confirm_llr: has the wrong type (string) "
            "[augur.server.104]");
  EXPECT_EQ(error_of({{"recognition", {{"max_hypotheses", 0}}}}),
            "augurd.json: /recognition/max_hypotheses: must be in 1..1024 [augur.server.104]");
  EXPECT_EQ(error_of({{"recognition", {{"threshold", 1}}}}),
            "augurd.json: /recognition/threshold: unknown setting [augur.server.103]");
}

// "estimate_topics" picks the estimate topics: single (the default, today's), array or both; any
// other value, or another type, is refused naming the file and the key.
TEST(Config, EstimateTopicsIsSingleArrayOrBoth) {
  const DaemonConfig defaults;
  EXPECT_EQ(defaults.estimate_topics, "single");
  EXPECT_TRUE(defaults.publishes_single_estimates());
  EXPECT_FALSE(defaults.publishes_estimate_arrays());
  const auto array = config_from_json({{"estimate_topics", "array"}}, "augurd.json");
  EXPECT_FALSE(array.publishes_single_estimates());
  EXPECT_TRUE(array.publishes_estimate_arrays());
  const auto both = config_from_json({{"estimate_topics", "both"}}, "augurd.json");
  EXPECT_TRUE(both.publishes_single_estimates());
  EXPECT_TRUE(both.publishes_estimate_arrays());
  EXPECT_EQ(to_json(both).at("estimate_topics"), "both");
  const std::string rule =
      ": /estimate_topics: must be \"single\" (rt/augur/likelihoods), \"array\" "
      "(rt/augur/likelihood_arrays) or \"both\" [augur.server.104]";
  EXPECT_EQ(error_of({{"estimate_topics", "arrays"}}), "augurd.json" + rule);
  EXPECT_EQ(error_of({{"estimate_topics", ""}}), "augurd.json" + rule);
  EXPECT_EQ(error_of({{"estimate_topics", true}}),
            "augurd.json: /estimate_topics: has the wrong type (boolean) [augur.server.104]");
  const std::string path = ::testing::TempDir() + "/augurd-estimate-topics.json";
  std::ofstream(path) << R"({"estimate_topics": "Single"})";
  try {
    load_config_file(path);
    FAIL() << "\"Single\" was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.what(), path + rule);
  }
}

// "shard" {"index", "count"} picks this instance's share of the agents (default 0 of 1: all of
// them); a count below 1 or an index not below the count is refused naming the key and the rule.
TEST(Config, ShardIsAnIndexBelowTheCount) {
  const DaemonConfig defaults;
  EXPECT_EQ(defaults.shard.index, 0u);
  EXPECT_EQ(defaults.shard.count, 1u);
  EXPECT_FALSE(defaults.shard.sharded());
  const auto second = config_from_json({{"shard", {{"index", 1}, {"count", 3}}}}, "augurd.json");
  EXPECT_EQ(second.shard.index, 1u);
  EXPECT_EQ(second.shard.count, 3u);
  EXPECT_TRUE(second.shard.sharded());
  EXPECT_EQ(to_json(second).at("shard"), (nlohmann::json{{"index", 1}, {"count", 3}}));
  EXPECT_EQ(config_from_json({{"shard", {{"count", 2}}}}, "augurd.json").shard.index, 0u);
  EXPECT_EQ(error_of({{"shard", {{"index", 3}, {"count", 3}}}}),
            "augurd.json: /shard/index: must be in 0..2 (below /shard/count, 3) "
            "[augur.server.104]");
  EXPECT_EQ(error_of({{"shard", {{"index", 1}}}}),
            "augurd.json: /shard/index: must be in 0..0 (below /shard/count, 1) "
            "[augur.server.104]");
  EXPECT_EQ(error_of({{"shard", {{"count", 0}}}}),
            "augurd.json: /shard/count: must be at least 1 (1: no sharding) [augur.server.104]");
  EXPECT_EQ(error_of({{"shard", {{"index", -1}, {"count", 3}}}}),
            "augurd.json: /shard/index: must not be negative [augur.server.104]");
  EXPECT_EQ(error_of({{"shard", {{"index", 0}, {"count", 1.5}}}}),
            "augurd.json: /shard/count: must be a whole number [augur.server.104]");
  EXPECT_EQ(error_of({{"shard", {{"count", 5000000000}}}}),
            "augurd.json: /shard/count: is too large [augur.server.104]");
  EXPECT_EQ(error_of({{"shard", "1/3"}}),
            "augurd.json: /shard: must be an object {\"index\": K, \"count\": N} "
            "[augur.server.104]");
  EXPECT_EQ(error_of({{"shard", {{"index", 0}, {"count", 2}, {"of", 2}}}}),
            "augurd.json: /shard/of: unknown setting [augur.server.103]");
}

// "standby" (default false) and "standby_lease_s" (default 0.5 s, in 0.05..60): a bad lease names
// the setting and the range; the effective config shows both.
TEST(Config, StandbyAndItsLease) {
  const DaemonConfig defaults;
  EXPECT_FALSE(defaults.standby);
  EXPECT_DOUBLE_EQ(defaults.standby_lease_s, 0.5);
  const auto standby = config_from_json(
      {{"shard", {{"index", 1}, {"count", 3}}}, {"standby", true}, {"standby_lease_s", 0.25}},
      "augurd.json");
  EXPECT_TRUE(standby.standby);
  EXPECT_DOUBLE_EQ(standby.standby_lease_s, 0.25);
  EXPECT_EQ(to_json(standby).at("standby"), true);
  EXPECT_DOUBLE_EQ(to_json(standby).at("standby_lease_s").get<double>(), 0.25);
  const std::string rule =
      "augurd.json: /standby_lease_s: must be a number of seconds in 0.05..60 (the heartbeat "
      "lease of a primary and its standby) [augur.server.104]";
  EXPECT_EQ(error_of({{"standby_lease_s", 0.0}}), rule);
  EXPECT_EQ(error_of({{"standby_lease_s", 0.01}}), rule);
  EXPECT_EQ(error_of({{"standby_lease_s", 61}}), rule);
  EXPECT_EQ(error_of({{"standby_lease_s", -1}}), rule);
  EXPECT_EQ(error_of({{"standby_lease_s", "0.5"}}),
            "augurd.json: /standby_lease_s: has the wrong type (string) [augur.server.104]");
  EXPECT_EQ(error_of({{"standby", "yes"}}),
            "augurd.json: /standby: has the wrong type (string) [augur.server.104]");
}

// --shard K/N: two whole numbers, K below N; anything else is refused with the expected form.
TEST(Config, ShardFlagIsKOfN) {
  const InstanceShard second = parse_shard("1/3", "<command line>");
  EXPECT_EQ(second.index, 1u);
  EXPECT_EQ(second.count, 3u);
  const InstanceShard only = parse_shard("0/1", "<command line>");
  EXPECT_FALSE(only.sharded());
  const auto flag_error = [](const std::string& text) {
    try {
      parse_shard(text, "<command line>");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  for (const char* bad : {"1", "1/", "/3", "a/3", "1/3/4", "-1/3", "1 /3", "", "1/9999999999"}) {
    EXPECT_EQ(flag_error(bad),
              std::string("<command line>: /shard: --shard must be K/N, this instance's shard K "
                          "of N instances (0 <= K < N), e.g. 1/3; got \"") +
                  bad + "\" [augur.server.104]")
        << bad;
  }
  EXPECT_EQ(flag_error("3/3"),
            "<command line>: /shard/index: must be in 0..2 (below /shard/count, 3) "
            "[augur.server.104]");
  EXPECT_EQ(flag_error("0/0"),
            "<command line>: /shard/count: must be at least 1 (1: no sharding) "
            "[augur.server.104]");
}

// A file that is not JSON says so, and that JSON has no comments.
TEST(Config, NonJsonFileIsRejected) {
  const std::string path = ::testing::TempDir() + "/augurd-bad.json";
  std::ofstream(path) << "{ // comment\n}";
  try {
    load_config_file(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.id(), "augur.server.102");
    EXPECT_THAT(e.what(), HasSubstr("JSON has no comments; use \"_comment\" keys"));
  }
  EXPECT_THROW(load_config_file("/nonexistent/augurd.json"), Error);
}

// The shipped example config is valid and spells out every default.
TEST(Config, ShippedExampleIsValidAndMatchesTheDefaults) {
  const std::string path = std::string(AUGUR_SOURCE_DIR) + "/packaging/augurd.json";
  ASSERT_TRUE(std::filesystem::exists(path));
  const DaemonConfig example = load_config_file(path);
  DaemonConfig defaults;
  defaults.models_dir = example.models_dir;
  EXPECT_EQ(to_json(example), to_json(defaults));
}

}  // namespace
}  // namespace augur::server
