// constants.hpp: constants shared by the simulator tests.
#pragma once

namespace augur::sim::test {

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace augur::sim::test
