// hmm.cpp: validation of (π, A, B).
#include "augur/core/hmm.hpp"

#include <cfloat>
#include <cmath>
#include <sstream>
#include <utility>

#include "forward_step.hpp"
#include "hmm_checks.hpp"

namespace augur {
namespace detail {

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

Error hmm_error(const char* id, const std::string& location, const std::string& rule) {
  return Error(id, "<input>", location, rule);
}

std::optional<Error> check_row(const Eigen::Ref<const Eigen::RowVectorXd>& row,
                               const std::string& location, const std::string& label,
                               const std::string& element) {
  double sum = 0.0;
  for (Eigen::Index k = 0; k < row.size(); ++k) {
    const double value = row(k);
    const std::string cell = location + "/" + std::to_string(k);
    if (!std::isfinite(value)) {
      return hmm_error("augur.model.202", cell,
                       element + "[" + std::to_string(k) + "] is not a finite number");
    }
    if (value < 0.0) {
      return hmm_error("augur.model.203", cell,
                       element + "[" + std::to_string(k) + "] = " + format_number(value) +
                           " is negative, expected a probability >= 0");
    }
    sum += value;
  }
  if (std::abs(sum - 1.0) > kRowSumTolerance) {
    return hmm_error("augur.model.204", location,
                     label + " sums to " + format_number(sum) + ", expected 1 ± 1e-6");
  }
  return std::nullopt;
}

std::optional<Error> check_pi_and_A(const Eigen::VectorXd& pi, const Eigen::MatrixXd& A) {
  const Eigen::Index n = pi.size();
  if (n < 1) return hmm_error("augur.model.201", "/pi", "pi is empty, expected at least 1 state");
  if (A.rows() != n || A.cols() != n) {
    return hmm_error("augur.model.201", "/A",
                     "A is " + std::to_string(A.rows()) + "x" + std::to_string(A.cols()) +
                         ", expected " + std::to_string(n) + "x" + std::to_string(n) +
                         " (N = size of pi)");
  }
  if (auto error = check_row(pi.transpose(), "/pi", "pi", "pi")) return error;
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::string index = std::to_string(i);
    if (auto error = check_row(A.row(i), "/A/" + index, "A row " + index, "A[" + index + "]")) {
      return error;
    }
  }
  return std::nullopt;
}

}  // namespace detail

std::optional<Error> Hmm::check(const Eigen::VectorXd& pi, const Eigen::MatrixXd& A,
                                const Eigen::MatrixXd& B) {
  using detail::check_row;
  using detail::hmm_error;
  const Eigen::Index n = pi.size();
  if (auto error = detail::check_pi_and_A(pi, A)) return error;
  if (B.rows() != n) {
    return hmm_error("augur.model.201", "/B",
                     "B has " + std::to_string(B.rows()) + " rows, expected " + std::to_string(n) +
                         " (N = size of pi)");
  }
  if (B.cols() < 1)
    return hmm_error("augur.model.201", "/B/0", "B rows are empty, expected M >= 1");
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::string index = std::to_string(i);
    if (auto error = check_row(B.row(i), "/B/" + index, "B row " + index, "B[" + index + "]")) {
      return error;
    }
  }
  return std::nullopt;
}

Hmm::Hmm(Eigen::VectorXd pi, Eigen::MatrixXd A, Eigen::MatrixXd B)
    : pi_(std::move(pi)), A_(std::move(A)), B_(std::move(B)) {
  if (auto error = check(pi_, A_, B_)) throw *error;
  // Rows within the tolerance are made to sum to 1 (to rounding), so that every bound derived
  // from "a row sums to 1" (the normaliser's, the forward scales' c_t <= 1) holds. A row whose
  // sum is 1 but for the rounding of the sum itself is left exactly as written.
  using detail::renormalise;
  renormalise(pi_);
  for (Eigen::Index i = 0; i < A_.rows(); ++i) renormalise(A_.row(i));
  for (Eigen::Index i = 0; i < B_.rows(); ++i) renormalise(B_.row(i));
  tables_ = std::make_shared<const detail::ForwardTables>(*this);
}

std::vector<int> Hmm::log_space_states() const {
  std::vector<int> states;
  for (int i = 0; i < num_states(); ++i) {
    if (tables_->state_floor[i] > 1.0) states.push_back(i);
  }
  return states;
}

}  // namespace augur
