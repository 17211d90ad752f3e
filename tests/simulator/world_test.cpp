// world_test.cpp: floor plan loading, its error messages, and free-space and line-of-sight queries.
#include "augur/sim/world.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "augur/sim/error.hpp"

namespace augur::sim {
namespace {

using ::testing::HasSubstr;

nlohmann::json minimal() {
  return nlohmann::json::parse(R"({
    "format": "augur.world/1", "name": "t",
    "bounds": {"min": [-5, -5], "max": [5, 5]},
    "boxes": [{"center": [2, 0], "size": [1, 2]}],
    "circles": [{"center": [-2, 0], "radius": 0.5}],
    "observer": {"x": 0, "y": 0}})");
}

std::string error_of(const nlohmann::json& j) {
  try {
    World::from_json(j, "w.json");
  } catch (const SimError& e) {
    return e.what();
  }
  return "";
}

// The shipped worlds load, with the observer at the centre of the office.
TEST(World, ShippedWorldsLoad) {
  const World office = World::load(AUGUR_SIM_DIR "/worlds/office.json");
  EXPECT_EQ(office.name(), "office");
  EXPECT_DOUBLE_EQ(office.observer().x, 0.0);
  EXPECT_GT(office.segments().size(), 10u);
  const World clutter = World::load(AUGUR_SIM_DIR "/worlds/cluttered.json");
  EXPECT_GT(clutter.segments().size() + clutter.circles().size(), office.segments().size() + office.circles().size());
}

// A box becomes four segments and is solid: its inside is not free even far from its edges.
TEST(World, BoxesAreSolidAndCirclesBlock) {
  const World w = World::from_json(minimal(), "t");
  EXPECT_EQ(w.segments().size(), 4u);
  EXPECT_FALSE(w.is_free({2.0, 0.0}, 0.1));   // inside the box
  EXPECT_FALSE(w.is_free({2.6, 0.0}, 0.2));   // 0.1 from its edge
  EXPECT_TRUE(w.is_free({2.8, 0.0}, 0.2));
  EXPECT_FALSE(w.is_free({-2.6, 0.0}, 0.2));  // 0.1 from the circle
  EXPECT_FALSE(w.is_free({4.9, 0.0}, 0.2));   // outside the bounds with its radius
  EXPECT_FALSE(w.line_of_sight({0, 0}, {4, 0}));
  EXPECT_FALSE(w.line_of_sight({0, 0}, {-4, 0}));
  EXPECT_TRUE(w.line_of_sight({0, 0}, {0, 4}));
}

// Errors carry a stable id, the file and the JSON path.
TEST(World, ErrorsNameFileAndPath) {
  auto j = minimal();
  j["format"] = "other/1";
  EXPECT_EQ(error_of(j), "[augur.sim.107] w.json: /format: expected \"augur.world/1\", got \"other/1\"");
  j = minimal();
  j["boxes"][0]["size"] = {1};
  EXPECT_EQ(error_of(j), "[augur.sim.104] w.json: /boxes/0/size: expected [x, y], got [1]");
  j = minimal();
  j.erase("observer");
  EXPECT_EQ(error_of(j), "[augur.sim.102] w.json: /observer: missing, expected a value");
  j = minimal();
  j["observer"]["x"] = 2.0;
  EXPECT_EQ(error_of(j), "[augur.sim.109] w.json: /observer: the observer is not in free space");
  EXPECT_THAT(std::string([] {
                try {
                  World::load("/nonexistent/w.json");
                } catch (const SimError& e) {
                  return std::string(e.what());
                }
                return std::string();
              }()),
              HasSubstr("[augur.sim.101] /nonexistent/w.json: cannot open the world file"));
}

}  // namespace
}  // namespace augur::sim
