// mirror.hpp: mirror symmetry: behaviors that are the same whichever way round they are driven.
#pragma once

#include <optional>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/density_hmm.hpp"
#include "augur/core/error.hpp"
#include "augur/core/hmm.hpp"

namespace augur {

/// A symbol mirror map: mirror[k] is the symbol a reflected track emits where the track emits k
/// (EncoderSpec::mirror_symbols()). An involution: mirror[mirror[k]] == k.
using SymbolMirror = std::vector<int>;

/// The sequence or its mirror image, whichever is "left-handed": its first symbol that is not its
/// own mirror image is the lower of the pair {k, mirror[k]} (for the track encoders, a
/// counter-clockwise turn). A sequence and its mirror image give the same result, exactly.
/// @throws std::invalid_argument when a symbol is outside the map.
Sequence canonical_handedness(const Sequence& sequence, const SymbolMirror& mirror);

/// The mirror-tied model of `base` (docs/model-format.md, "Mirror symmetry"): 2N states, the
/// first N those of `base` and state N + i the mirror twin of state i, with
///   π'(i) = π'(N+i) = π(i) / 2,   A'(i, j) = A'(N+i, N+j) = A(i, j),   A'(i, N+j) = 0,
///   B'(i, k) = B(i, k),   B'(N+i, k) = B(i, mirror[k]).
/// Then P(O | λ') = (P(O | λ) + P(mirror(O) | λ)) / 2, so O and its mirror image score the same:
/// a lap keeps its handedness throughout (no state mixes left and right turns), and either
/// handedness is equally likely.
/// @throws std::invalid_argument when the map's size is not M or it is not an involution.
Hmm mirror_tied(const Hmm& base, const SymbolMirror& mirror);

/// The first parameter that breaks mirror tying (the states' second half must be the first
/// half's twins, as mirror_tied() builds them, except that transitions between the halves are
/// allowed when they are symmetric), to `tolerance` absolutely; nothing when the model is tied.
/// The location is a JSON pointer into the HMM ("/B/7/3"); the id is augur.model.304.
std::optional<Error> check_mirror_tied(const Hmm& hmm, const SymbolMirror& mirror,
                                       double tolerance = 1e-12);

/// A feature mirror: per feature, +1 or -1, how a reflected track changes it
/// (EncoderSpec::mirror_feature_signs(): turn_deg changes sign, lengths and ratios do not).
using FeatureMirror = std::vector<double>;

/// The feature sequence or its mirror image, whichever is "left-handed": the first nonzero value
/// of a feature whose sign is -1 is positive (a counter-clockwise turn).
/// @throws std::invalid_argument when the signs do not have one entry per feature.
FeatureSequence canonical_handedness(const FeatureSequence& sequence, const FeatureMirror& signs);

/// The mirror-tied density model of `base`: π and A as for the discrete mirror_tied(), and twin
/// N + i emitting state i's mixture with every mean multiplied by its feature's sign, so that
/// p(O | λ') = (p(O | λ) + p(mirror(O) | λ)) / 2.
/// @throws std::invalid_argument when there is not one sign (+1 or -1) per feature.
DensityHmm mirror_tied(const DensityHmm& base, const FeatureMirror& signs);

/// The first parameter that breaks mirror tying of a density model (as check_mirror_tied for
/// discrete models; the location is e.g. "/emissions/5/means/0/1"), augur.model.304.
std::optional<Error> check_mirror_tied(const DensityHmm& hmm, const FeatureMirror& signs,
                                       double tolerance = 1e-12);

}  // namespace augur
