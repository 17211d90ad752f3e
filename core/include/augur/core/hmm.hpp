// hmm.hpp: a validated discrete hidden Markov model λ = (A, B, π).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "augur/core/error.hpp"

namespace augur {

namespace detail {
struct ForwardTables;  // kernel layout of (π, A, B); see core/src/forward_step.hpp
}

/// Tolerance on every probability row sum (π, each row of A, each row of B).
inline constexpr double kRowSumTolerance = 1e-6;

/// A discrete HMM with N states and M symbols (Rabiner 1989, section III).
///
/// Shape conventions:
///   - `pi(i)`   = P(q_1 = i), size N;
///   - `A(i, j)` = P(q_{t+1} = j | q_t = i), N×N, each row sums to 1;
///   - `B(j, k)` = P(O_t = k | q_t = j), N×M, each row sums to 1.
/// Symbols are 0-based ints in [0, M).
///
/// The constructor validates everything; a constructed Hmm is always valid and immutable. Rows
/// that pass (sum to 1 within kRowSumTolerance) are divided by their sum, so pi(), A() and B()
/// sum to 1 to rounding; a row whose sum differs from 1 by no more than the rounding of the sum
/// itself (size · DBL_EPSILON) is kept exactly as given. Any non-negative finite value is accepted,
/// subnormal ones included: the algorithms step in log space wherever the linear range does not
/// suffice.
/// @throws augur::Error when a shape is wrong, a value is not finite or negative, or a row
///         does not sum to 1 within kRowSumTolerance. The location is a JSON pointer relative
///         to the HMM object, e.g. "/A/3", and the rule says what was found ("row sums to 1.2").
///
/// Example:
///   augur::Hmm hmm(pi, A, B);
///   double lp = augur::log_likelihood(hmm, {0, 2, 1});
class Hmm {
 public:
  Hmm(Eigen::VectorXd pi, Eigen::MatrixXd A, Eigen::MatrixXd B);

  int num_states() const { return static_cast<int>(pi_.size()); }
  int num_symbols() const { return static_cast<int>(B_.cols()); }
  const Eigen::VectorXd& pi() const { return pi_; }
  const Eigen::MatrixXd& A() const { return A_; }
  const Eigen::MatrixXd& B() const { return B_; }

  /// Returns the first broken rule, or nothing when (pi, A, B) form a valid HMM.
  static std::optional<Error> check(const Eigen::VectorXd& pi, const Eigen::MatrixXd& A,
                                    const Eigen::MatrixXd& B);

  /// The states from which no forward step can be linear (docs/model-format.md, "Probabilities"):
  /// a transition out of them is so small (subnormal, say) that the linear step could round it to
  /// 0, so every step from a distribution in which such a state has positive probability runs in
  /// log space, some twenty times slower. Empty for almost every model; model loaders report it.
  std::vector<int> log_space_states() const;

  /// The parameters in the layout the forward kernels read; shared by copies of this Hmm and by
  /// every ForwardFilter made from it (immutable, so sharing is safe across threads).
  const std::shared_ptr<const detail::ForwardTables>& tables() const { return tables_; }

 private:
  Eigen::VectorXd pi_;
  Eigen::MatrixXd A_;
  Eigen::MatrixXd B_;
  std::shared_ptr<const detail::ForwardTables> tables_;
};

}  // namespace augur
