// json_numbers_test.cpp: -inf is written as null and doubles round-trip at 17 digits.
#include <gtest/gtest.h>

#include <limits>

#include "augur/core/json_numbers.hpp"

namespace augur {
namespace {

// -inf becomes null, and null reads back as -inf.
TEST(JsonNumbers, MinusInfinityIsNull) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(dump_json(json_numbers({-inf, 1.5})), "[null,1.5]");
  EXPECT_EQ(number_or_neg_inf(nullptr), -inf);
}

// Doubles are printed with 17 significant digits and parse back to the same bits.
TEST(JsonNumbers, SeventeenSignificantDigitsRoundTrip) {
  const double value = 0.1 + 0.2;
  const std::string text = dump_json(nlohmann::json{{"x", value}});
  EXPECT_EQ(text, "{\"x\":0.30000000000000004}");
  EXPECT_EQ(nlohmann::json::parse(text)["x"].get<double>(), value);
  EXPECT_EQ(dump_json(nlohmann::json(-3.0)), "-3.0");
  EXPECT_EQ(dump_json(nlohmann::json(1e-300)), "1e-300");
  EXPECT_EQ(dump_json(nlohmann::json{{"a", {1, 2}}, {"b", "s"}}, 1), "{\n \"a\": [\n  1,\n  2\n ],\n \"b\": \"s\"\n}");
}

}  // namespace
}  // namespace augur
