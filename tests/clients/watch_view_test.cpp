// watch_view_test.cpp: `augur watch`'s per-agent blocks, from hand-written estimates, detections
// and truth in the JSON that augur::dds::to_json writes.
#include "watch_view.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

namespace augur::cli {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

json estimate(std::uint64_t agent_id, const std::string& most_likely, double likelihood) {
  return {{"agent_id", agent_id},
          {"encoder", "heading_change"},
          {"episode", 1},
          {"t", 2},
          {"symbol", 20},
          {"most_likely", most_likely},
          {"scores",
           {{{"model", "square"},
             {"likelihood", likelihood},
             {"posterior", 1.0},
             {"fraction", 0.25},
             {"occurring", true}}}}};
}

json detection(std::uint64_t agent_id, const std::string& behavior, std::uint64_t hypothesis,
               const std::string& state, int start_sec, int end_sec) {
  return {{"agent_id", agent_id},
          {"behavior", behavior},
          {"hypothesis", hypothesis},
          {"state", state},
          {"start", {{"sec", start_sec}, {"nanosec", 500000000}}},
          {"end", {{"sec", end_sec}, {"nanosec", 0}}},
          {"t", 4},
          {"likelihood", 0.5},
          {"posterior", 0.75},
          {"confidence", 0.9}};
}

TEST(WatchView, BarIsEighthsOfCells) {
  EXPECT_EQ(bar(1.0, 2), "██");
  EXPECT_EQ(bar(0.5, 2), "█ ");
  EXPECT_EQ(bar(1.0 / 16, 2), "▏ ");  // one eighth of one of the two cells
  EXPECT_EQ(bar(0.0, 2), "  ");
}

// One block per agent, sorted by id: its estimate's bars, its live detections (since their
// start), the finished ones, and the truth when augur-sim sent it.
TEST(WatchView, OneBlockPerAgentWithDetectionsAndTruth) {
  WatchView view(4);
  view.add_estimate(estimate(9, "square", 0.5));
  view.add_estimate(estimate(3, "", 0.0));
  view.add_detection(detection(9, "square", 11, "started", 10, 11));
  view.add_detection(detection(9, "square", 11, "confirmed", 10, 12));
  view.add_detection(detection(9, "triangle", 12, "started", 11, 12));
  view.add_detection(detection(9, "triangle", 12, "abandoned", 11, 13));
  view.add_ground_truth(9, "square");
  view.add_ground_truth(3, "");
  view.add_ground_truth(0, "square");  // no track follows that agent: not shown
  view.add_truth_segment({{"track_id", 9},
                          {"agent", 1},
                          {"behavior", "none"},
                          {"start", {{"sec", 2}, {"nanosec", 0}}},
                          {"end", {{"sec", 10}, {"nanosec", 250000000}}}});
  view.add_truth_segment({{"track_id", 0}, {"behavior", "none"}});  // no track: not an agent
  const std::string screen = view.render(7);
  EXPECT_THAT(screen, HasSubstr("augur watch  domain 7  2 agents   (Ctrl-C to quit)\n"));
  const auto agent3 = screen.find("agent 3  truth: none\n");
  const auto agent9 = screen.find("agent 9  truth: square\n");
  ASSERT_NE(agent3, std::string::npos) << screen;
  ASSERT_NE(agent9, std::string::npos) << screen;
  EXPECT_LT(agent3, agent9);
  EXPECT_THAT(screen,
              HasSubstr("  heading_change  episode 1  t 2  symbol 20  most likely: (none fits)\n"));
  EXPECT_THAT(screen,
              HasSubstr("  heading_change  episode 1  t 2  symbol 20  most likely: square\n"));
  // L 0.5 is 8 of 16 cells; posterior 1 all 16; fraction 0.25 is 25 %.
  EXPECT_THAT(screen,
              HasSubstr("* square          ████████         0.50  ████████████████ 1.00  25  %\n"));
  EXPECT_THAT(screen.substr(agent9),
              HasSubstr("  detections: square confirmed since 10.50 s  (t 4, L 0.50, posterior "
                        "0.75, confidence 0.90)\n"));
  EXPECT_THAT(screen.substr(agent9),
              HasSubstr("  finished:   triangle abandoned 11.50–13.00 s  (confidence 0.90)\n"));
  EXPECT_THAT(screen.substr(agent9), HasSubstr("  truth segments: none 2.00–10.25 s;\n"));
  EXPECT_THAT(screen.substr(agent3, agent9 - agent3), HasSubstr("  detections: none under way\n"));
  EXPECT_THAT(screen, Not(HasSubstr("agent 0")));
}

// With more agents than fit, the most recently updated are shown, still sorted by id.
TEST(WatchView, ShowsTheMostRecentAgents) {
  WatchView view(2);
  view.add_estimate(estimate(1, "square", 0.5));
  view.add_estimate(estimate(5, "square", 0.5));
  view.add_estimate(estimate(2, "square", 0.5));
  view.add_detection(detection(1, "square", 1, "started", 0, 1));  // 1 is recent again
  const std::string screen = view.render(0);
  EXPECT_THAT(screen, HasSubstr("3 agents (the 2 most recent shown)"));
  EXPECT_THAT(screen, HasSubstr("agent 1\n"));
  EXPECT_THAT(screen, HasSubstr("agent 2\n"));
  EXPECT_THAT(screen, Not(HasSubstr("agent 5\n")));
  EXPECT_LT(screen.find("agent 1\n"), screen.find("agent 2\n"));
}

}  // namespace
}  // namespace augur::cli
