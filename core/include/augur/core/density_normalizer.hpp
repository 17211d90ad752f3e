// density_normalizer.hpp: max over feature sequences of the density p(O_1..t | λ) of a DensityHmm,
// for t = 1..T (the paper's L_i for continuous observations), with certified bounds.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "augur/core/density_hmm.hpp"
#include "augur/core/error.hpp"
#include "augur/core/normalizer.hpp"

namespace augur {

struct DensityNormalizerOptions {
  /// Bounds that meet within this (log upper − log lower ≤ relative_tolerance, a relative gap
  /// of the densities) are exact; the searches prune within it too.
  double relative_tolerance = 1e-9;
  /// Rounds of refinement: after the first bound over the starting boxes, each splits the boxes
  /// where the bound was loose and bounds every length not yet exact again. 0: no refinement.
  std::size_t max_rounds = 24;
  /// The partition of feature space stops growing at this many boxes.
  std::size_t max_boxes = 1024;
  /// Nodes one branch-and-bound over the box surrogate may expand (per length and round); it
  /// runs only for lengths whose one-box-lookahead bound is already close (0.05) to the lower.
  std::size_t node_budget = 400;
  /// Width of the beam searches over box sequences and over sequences of component means.
  std::size_t beam_width = 16;
  /// Most EM (mean-shift) steps one ascent of a candidate sequence takes.
  std::size_t ascent_iterations = 200;
};

/// For t = 1..max_length, bounds on log max_{O_1..t} p(O_1..t | λ), the largest density any
/// length-t feature sequence reaches (docs/density-normalizer.md states and proves them).
///
///   - log_lower is log p of a real sequence, evaluated by augur::log_likelihood: the best of a
///     beam search over sequences of component means, greedy extensions and prefixes across
///     lengths, each improved by EM (mean-shift) ascent, which never decreases p(O).
///   - log_upper is certified: feature space is partitioned into boxes, and the discrete
///     branch-and-bound of compute_normalizer runs on the weighted HMM whose "symbols" are the
///     boxes and whose emission E_j(box) = Σ_k w_jk sup_{o ∈ box} N(o; μ_jk, σ²_jk) (closed form:
///     the mean clamped into the box) bounds b_j on the box. Boxes where that bound is loose are
///     split, round after round.
///   - exact when they meet within relative_tolerance; otherwise (a model whose states overlap
///     heavily, or the budgets of `options` spent) a certified interval with exact = false.
///
/// Unlike the discrete case, max_t need not decrease with t (a density can exceed 1); the only
/// relation used across lengths is max_{t+1} ≤ max_t · max_j sup_o b_j(o).
/// Cost: about rounds × (boxes · N² · T + T · node_budget · boxes · N), plus the ascents.
std::vector<NormalizerBound> compute_density_normalizer(
    const DensityHmm& hmm, std::size_t max_length, const DensityNormalizerOptions& options = {});

/// Checks a density normaliser read from a file against its HMM, cheaply: each log_upper must be
/// at least the log p of a sequence that a small beam search over component means and a short
/// ascent find (else it is not an upper bound), each log_lower at most an admissible
/// one-box-lookahead upper bound over a coarse partition (else no sequence reaches it), and an
/// exact entry must have log_lower = log_upper; all within a relative 1e-9.
/// Returns augur::Error [augur.model.402] at "/normalizer/<t-1>", or nothing when consistent.
std::optional<Error> check_density_normalizer(const DensityHmm& hmm,
                                              const std::vector<NormalizerBound>& bounds);

}  // namespace augur
