// normalizer_search.hpp (private): best-first branch-and-bound for the most valuable symbol
// sequence of a weighted HMM (π, A, E) whose emission table E is any non-negative matrix; the
// discrete normaliser runs it on E = B, the density normaliser on a box surrogate of densities.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <queue>
#include <vector>

#include "augur/core/normalizer.hpp"

namespace augur::detail {

inline constexpr double kNegInf = -std::numeric_limits<double>::infinity();

/// V(o_1..t) = Σ_q π_{q1} E_{q1}(o_1) Π_{k≥2} a_{q_{k-1} q_k} E_{q_k}(o_k), with E (N × M) finite
/// and ≥ 0. With E = B (rows summing to 1) V is P(O | λ); otherwise V need not be at most 1 and
/// max_{t+1} V ≤ max_t V need not hold, so nothing here carries values across lengths.
/// The references must outlive every object built from this one.
struct WeightedHmm {
  const Eigen::VectorXd& pi;
  const Eigen::MatrixXd& A;
  const Eigen::MatrixXd& E;
  int states() const { return static_cast<int>(pi.size()); }
  int symbols() const { return static_cast<int>(E.cols()); }
};

/// A prefix o_1..k: log V(o_1..k), the normalised forward vector α̂_k and, where the caller asked
/// for them, its symbols.
struct Prefix {
  double log_probability = kNegInf;
  Eigen::VectorXd alpha;
  std::vector<int> symbols;
};

/// u_r for r = 0..max_r (see continuation_bound() in normalizer.cpp), each stored as
/// exp(log_scale[r]) · scaled[r] with max_s scaled[r](s) = 1.
struct ContinuationBound {
  std::vector<Eigen::VectorXd> scaled;
  std::vector<double> log_scale;
  /// When asked for (one-symbol lookahead only): best_symbol[r][s] is the symbol o at which
  /// u_r(s) = Σ_j a_sj E_j(o) u_{r-1}(j) is attained (lowest on ties); best_symbol[0] is empty.
  std::vector<std::vector<int>> best_symbol;
};

/// Lookahead blocks are enumerated while M^L stays within this many blocks per step, L ≤ this.
inline constexpr int kMaxLookahead = 4;

/// `record_symbols` fills best_symbol and needs max_lookahead == 1.
ContinuationBound continuation_bound(const WeightedHmm& hmm, std::size_t max_r,
                                     int max_lookahead = kMaxLookahead,
                                     bool record_symbols = false);

/// Best prefix of every length 1..max_length (index = length) found by a beam of `width`.
std::vector<Prefix> beam_search(const WeightedHmm& hmm, std::size_t max_length, std::size_t width,
                                bool track_symbols = false);

/// The best one-symbol extension of `prefix` (of `length` symbols).
Prefix extend_greedily(const WeightedHmm& hmm, const Prefix& prefix, std::size_t length);

/// The one-symbol-lookahead bound: log max_o Σ_j π_j E_j(o) u_{t-1}(j) ≥ log max V(o_1..t), for
/// t = 1..max_length.
std::vector<double> simple_upper_bounds(const WeightedHmm& hmm, std::size_t max_length);

/// The slack in log space; a negative or NaN option means none.
double search_tolerance(const NormalizerOptions& options);

/// Best-first branch-and-bound for one target length (see normalizer.cpp).
///
/// An expanded node is a "record": log V of its prefix, its depth, its next-state distribution
/// Aᵀα̂ (π for the root), its parent and last symbol, and those children that could still beat
/// the incumbent, sorted by bound, best first. The open list holds at most one entry per record,
/// its best child not yet expanded: popping child k pushes child k+1, whose bound is no larger.
class BranchAndBound {
 public:
  /// `hmm` and `u` must outlive the search.
  BranchAndBound(const WeightedHmm& hmm, const ContinuationBound& u,
                 const NormalizerOptions& options, bool track_symbols = false);

  struct Result {
    Prefix best;       ///< the best length-t sequence found: `start` or a better one
    double log_upper;  ///< log_upper ≥ max(log_floor, log max_o V(o_1..t))
    bool budget_exhausted;
    std::size_t expansions;
  };

  /// Searches length `t` from the incumbent `start` (a length-t sequence, possibly with
  /// log V = -inf). Subtrees whose bound is within the tolerance of max(incumbent, log_floor)
  /// are not explored, but their bounds are kept in log_upper; so log_upper is an upper bound
  /// on max V whatever the floor, and a floor that is some other quantity known to lie below
  /// what the caller wants bounded (the density normaliser's real sequences) only prunes more.
  Result run(std::size_t t, Prefix start, double log_floor = kNegInf);

  /// The bound of the whole tree for the last `run` length: max_o Σ_j π_j E_j(o) u_{t-1}(j).
  double root_bound() const;

 private:
  static constexpr std::uint32_t kNoRecord = std::numeric_limits<std::uint32_t>::max();

  /// The child of rank `rank` (0 = best bound) of an expanded record, not yet expanded itself.
  struct OpenNode {
    double bound;
    std::uint32_t record;
    std::uint32_t rank;
  };
  struct LowerPriority {
    // Highest bound first; among equal bounds the most recently expanded parent (deeper, so it
    // reaches complete sequences and raises the incumbent sooner).
    bool operator()(const OpenNode& x, const OpenNode& y) const {
      if (x.bound != y.bound) return x.bound < y.bound;
      return x.record < y.record;
    }
  };

  int child_symbol(std::uint32_t record, std::uint32_t rank) const {
    return records_children_[records_children_begin_[record] + rank];
  }
  Eigen::Map<const Eigen::VectorXd> predicted(std::uint32_t record) const {
    return Eigen::Map<const Eigen::VectorXd>(
        records_predicted_.data() + static_cast<std::size_t>(record) * n_, n_);
  }
  void materialise(std::uint32_t record, int symbol, Eigen::VectorXd& alpha,
                   double& log_probability) const;
  double child_log_bound(std::uint32_t record, int symbol) const;
  void offer_child(std::uint32_t record, std::uint32_t rank);
  void expand(double log_probability, std::size_t depth, double bound, std::uint32_t parent,
              int symbol);
  std::uint32_t push_record(double log_probability, std::size_t depth, double bound,
                            std::uint32_t parent, int symbol);
  std::vector<int> symbols_of(std::uint32_t record, int last_symbol) const;

  WeightedHmm hmm_;
  const ContinuationBound& u_;
  const NormalizerOptions& options_;
  const bool track_symbols_;
  const Eigen::Index n_;
  const int m_;
  Eigen::VectorXd alpha_;        // scratch: α̂ of the node being expanded
  Eigen::VectorXd predicted_;    // scratch: its Aᵀα̂
  Eigen::VectorXd weighted_;     // scratch: predicted ∘ û_remaining
  Eigen::VectorXd child_bound_;  // scratch: per symbol, the (scaled) bound of each child
  const double tolerance_;

  std::size_t target_ = 0;
  double incumbent_ = kNegInf;  // max(log V of the best sequence found, the floor)
  std::uint32_t incumbent_record_ = kNoRecord;
  int incumbent_symbol_ = 0;
  double max_pruned_bound_ = kNegInf;
  // Expanded nodes ("records"), structure of arrays.
  std::vector<double> records_log_probability_;
  std::vector<std::size_t> records_depth_;
  std::vector<double> records_bound_;      // the bound the record had when it was opened
  std::vector<double> records_predicted_;  // N per record: Aᵀα̂ (π for the root)
  std::vector<std::uint32_t> records_parent_;
  std::vector<int> records_symbol_;  // the symbol that extended the parent to it
  std::vector<std::size_t> records_children_begin_;
  std::vector<int> records_children_;  // per record: its kept children, best bound first
  std::vector<std::uint32_t> records_child_count_;
  std::priority_queue<OpenNode, std::vector<OpenNode>, LowerPriority> open_;
};

}  // namespace augur::detail
