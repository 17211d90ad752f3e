// hmm_checks.hpp (private): the validation rules that Hmm and DensityHmm share (π, A, and any
// probability row), with their error ids.
#pragma once

#include <Eigen/Core>
#include <cfloat>
#include <cmath>
#include <optional>
#include <string>

#include "augur/core/error.hpp"

namespace augur::detail {

/// `value` printed with 10 significant digits, for messages.
std::string format_number(double value);

/// An augur::Error from "<input>" (the parsers relocate it to the file and JSON path).
Error hmm_error(const char* id, const std::string& location, const std::string& rule);

/// One probability vector: finite [augur.model.202], non-negative [203], summing to 1 within
/// kRowSumTolerance [204]. `label` names the row in messages ("A row 3"), `element` one entry.
std::optional<Error> check_row(const Eigen::Ref<const Eigen::RowVectorXd>& row,
                               const std::string& location, const std::string& label,
                               const std::string& element);

/// π non-empty and A N×N [201], then every row as check_row() checks it.
std::optional<Error> check_pi_and_A(const Eigen::VectorXd& pi, const Eigen::MatrixXd& A);

/// Divides a row that passed check_row() by its sum, unless it sums to 1 but for the rounding of
/// the sum itself (then it is kept exactly as written).
template <typename Row>
void renormalise(Row&& row) {
  const double sum = row.sum();
  if (std::abs(sum - 1.0) > static_cast<double>(row.size()) * DBL_EPSILON) row /= sum;
}

}  // namespace augur::detail
