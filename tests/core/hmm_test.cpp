// hmm_test.cpp: every validation rule of Hmm, with its pinned message.
#include "augur/core/hmm.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

namespace augur {
namespace {

using ::testing::HasSubstr;

Eigen::MatrixXd matrix(std::initializer_list<std::initializer_list<double>> rows) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()),
                    static_cast<Eigen::Index>(rows.begin()->size()));
  Eigen::Index i = 0;
  for (const auto& row : rows) {
    Eigen::Index k = 0;
    for (double v : row) m(i, k++) = v;
    ++i;
  }
  return m;
}

std::string failure(const Eigen::VectorXd& pi, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  try {
    Hmm hmm(pi, A, B);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

const Eigen::MatrixXd kA = matrix({{0.5, 0.5}, {0.25, 0.75}});
const Eigen::MatrixXd kB = matrix({{0.5, 0.5, 0.0}, {0.1, 0.2, 0.7}});

// A valid model constructs and reports its dimensions.
TEST(Hmm, ValidModelConstructs) {
  const Hmm hmm(Eigen::Vector2d(0.5, 0.5), kA, kB);
  EXPECT_EQ(hmm.num_states(), 2);
  EXPECT_EQ(hmm.num_symbols(), 3);
}

// Each broken rule is reported with its JSON-pointer location, the rule, and its id.
TEST(Hmm, EveryValidationRuleHasASpecificMessage) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(failure(Eigen::VectorXd(0), kA, kB),
            "<input>: /pi: pi is empty, expected at least 1 state [augur.model.201]");
  EXPECT_EQ(failure(Eigen::Vector3d(0.2, 0.3, 0.5), kA, kB),
            "<input>: /A: A is 2x2, expected 3x3 (N = size of pi) [augur.model.201]");
  EXPECT_EQ(failure(Eigen::Vector2d(0.5, 0.5), kA, matrix({{1.0}})),
            "<input>: /B: B has 1 rows, expected 2 (N = size of pi) [augur.model.201]");
  EXPECT_EQ(failure(Eigen::Vector2d(0.5, 0.6), kA, kB),
            "<input>: /pi: pi sums to 1.1, expected 1 ± 1e-6 [augur.model.204]");
  EXPECT_EQ(failure(Eigen::Vector2d(0.5, 0.5), matrix({{0.5, 0.5}, {0.5, 0.7}}), kB),
            "<input>: /A/1: A row 1 sums to 1.2, expected 1 ± 1e-6 [augur.model.204]");
  EXPECT_EQ(
      failure(Eigen::Vector2d(0.5, 0.5), matrix({{1.5, -0.5}, {0.5, 0.5}}), kB),
      "<input>: /A/0/1: A[0][1] = -0.5 is negative, expected a probability >= 0 [augur.model.203]");
  EXPECT_EQ(failure(Eigen::Vector2d(0.5, 0.5), kA, matrix({{0.5, 0.5, 0.0}, {nan, 0.5, 0.5}})),
            "<input>: /B/1/0: B[1][0] is not a finite number [augur.model.202]");
  EXPECT_EQ(failure(Eigen::Vector2d(0.5, 0.5), kA, matrix({{0.5, 0.5, 0.0}, {0.2, 0.2, 0.2}})),
            "<input>: /B/1: B row 1 sums to 0.6, expected 1 ± 1e-6 [augur.model.204]");
}

// Row sums within 1e-6 are accepted; just beyond are not.
TEST(Hmm, RowSumToleranceIsOneInAMillion) {
  EXPECT_EQ(failure(Eigen::Vector2d(0.5, 0.5 + 0.9e-6), kA, kB), "no error");
  EXPECT_THAT(failure(Eigen::Vector2d(0.5, 0.5 + 1.1e-6), kA, kB), HasSubstr("pi sums to"));
}

// log_space_states names the states with a transition the linear step could round to 0:
// a_01 = 1e-323 (subnormal) times b = 0.25 is below 2^-1070; 1e-300 is not.
TEST(Hmm, LogSpaceStatesAreThoseWithTransitionsTooSmallForLinearSteps) {
  const Eigen::Vector2d pi(0.5, 0.5);
  Eigen::MatrixXd B = Eigen::MatrixXd::Constant(2, 4, 0.25);
  Eigen::MatrixXd A(2, 2);
  A << 1.0, 1e-323, 0.5, 0.5;
  EXPECT_EQ(Hmm(pi, A, B).log_space_states(), std::vector<int>{0});
  A << 1.0 - 1e-300, 1e-300, 1e-323, 1.0;
  EXPECT_EQ(Hmm(pi, A, B).log_space_states(), std::vector<int>{1});
  A << 0.5, 0.5, 0.5, 0.5;
  EXPECT_TRUE(Hmm(pi, A, B).log_space_states().empty());
}

}  // namespace
}  // namespace augur
