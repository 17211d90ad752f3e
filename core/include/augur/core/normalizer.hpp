// normalizer.hpp: max over observation sequences of P(O_1..t | λ), for t = 1..T (the paper's L_i).
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "augur/core/hmm.hpp"

namespace augur {

/// Certified bounds on log max_{O_1..t} P(O_1..t | λ) for one t.
struct NormalizerBound {
  /// A lower bound: the log P of the best sequence found for this t or, carried back, of the
  /// length-t prefix of a longer one (so achieved by a real sequence, up to the rounding of the
  /// forward recursion that computed it).
  double log_lower;
  double log_upper;  ///< certified upper bound; equals log_lower when exact
  bool exact;
};

struct NormalizerOptions {
  /// Maximum number of search nodes expanded per t; past it the bounds are returned as not exact.
  std::size_t node_budget = 200000;
  /// Width of the beam search that supplies the initial lower bound.
  std::size_t beam_width = 64;
  /// Relative slack in the search: a branch whose upper bound exceeds the best value found by
  /// less than this factor (log upper − log lower ≤ relative_tolerance) is not explored, and a
  /// result is exact when its bounds meet within it. Without it, exact ties between many
  /// sequences (a uniform B, symmetric models) make rounding noise expand the whole tree.
  double relative_tolerance = 1e-13;
};

/// For t = 1..max_length, bounds on max_O P(O_1..t | λ).
///
/// Finding the most likely observation sequence is NP-hard (Lyngsø & Pedersen 2002). This runs
/// best-first branch-and-bound over prefixes: a node is a prefix O_1..k with its forward vector
/// α_k; its admissible upper bound is Σ_s α_k(s)·g_{t-k}(s), where g_0 = 1 and
/// g_r(s) = Σ_j a_sj · max_o b_j(o) · g_{r-1}(j) (sum over states, max over symbols). The search
/// uses a tighter admissible u_r ≤ g_r, with the max over the next L ≤ 4 symbols taken outside
/// the sum over states (see normalizer.cpp). A beam search supplies the starting lower bound.
/// Within the node budget the result is exact; otherwise it is a certified [lower, upper] interval
/// with exact = false.
std::vector<NormalizerBound> compute_normalizer(const Hmm& hmm, std::size_t max_length,
                                                const NormalizerOptions& options = {});

/// Checks a normaliser read from a file against its HMM, cheaply: each log_upper must be at least
/// the log P of a sequence that a small beam search finds (else it is not an upper bound), each
/// log_lower at most an admissible one-symbol-lookahead upper bound (else no sequence reaches
/// it), and an exact entry must have log_lower = log_upper; all within a relative 1e-9.
/// Returns augur::Error [augur.model.402] at "/normalizer/<t-1>", or nothing when consistent.
std::optional<Error> check_normalizer(const Hmm& hmm, const std::vector<NormalizerBound>& bounds);

}  // namespace augur
