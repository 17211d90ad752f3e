// vector_exp.hpp (private): e^x for x <= 0, four doubles at a time, for the density forward step
// (the 8 exponentials of an N = 8 step cost more than the rest of it through libm).
//
// x = k·ln 2 + r with k = round(x / ln 2) and |r| <= ln 2 / 2 (Cody-Waite: ln 2 split in two so
// that k·ln2_hi is exact), e^r by its Taylor series to degree 13 (truncation below 5e-18
// relative) evaluated by Estrin's scheme, and 2^k written into the exponent bits. Measured
// against libm over [-708, 0]: within 2 ulp (tests/core/density_hmm_test.cpp). Results below the smallest normal double (x < -708.4)
// are flushed to 0, and x = -inf gives 0.
//
// Only element-wise IEEE operations, no FMA contraction (the core builds with -ffp-contract=off),
// so every element sees the same arithmetic whichever instruction set runs it: online and batch
// scoring, which both call this, stay bit-identical.
#pragma once

#include <cstdint>
#include <cstring>

#include "forward_step.hpp"

namespace augur::detail {

typedef std::int64_t Lanes __attribute__((vector_size(4 * sizeof(std::int64_t))));

/// out[4b..4b+4) = e^in[4b..4b+4) for x <= 0 and b < kCount (pointers, not vectors by value: that
/// would change the ABI between the baseline and AVX2 builds of a caller). Every element goes
/// through the same operations in the same order whatever kCount; only the blocks are
/// interleaved, step by step, so that kCount independent chains are in flight together.
template <int kCount>
inline void exp_nonpositive_blocks(const double* in, double* out) {
  const Block lowest = {-746.0, -746.0, -746.0, -746.0};
  const Block shifter = {0x1.8p52, 0x1.8p52, 0x1.8p52, 0x1.8p52};
  const Block log2e = {1.4426950408889634, 1.4426950408889634, 1.4426950408889634,
                       1.4426950408889634};
  const Block ln2_hi = {0x1.62e42fee00000p-1, 0x1.62e42fee00000p-1, 0x1.62e42fee00000p-1,
                        0x1.62e42fee00000p-1};
  const Block ln2_lo = {0x1.a39ef35793c76p-33, 0x1.a39ef35793c76p-33, 0x1.a39ef35793c76p-33,
                        0x1.a39ef35793c76p-33};
  Block shifted[kCount];
  Block r[kCount];
  for (int b = 0; b < kCount; ++b) {
    Block x = block_at(in + b * kBlock);
    x = x < lowest ? lowest : x;  // also maps -inf, so that nothing below overflows the integer k
    shifted[b] = x * log2e + shifter;  // + shifter rounds: the integer k sits in the low bits
    const Block k = shifted[b] - shifter;
    r[b] = (x - k * ln2_hi) - k * ln2_lo;
  }
  // e^r = 1 + (r + r²·q(r)) with q(r) = Σ_{i=2..13} r^(i-2)/i!, by Estrin's scheme: pairs of
  // coefficients, then pairs of pairs by r², r⁴ and r⁸. Its longest chain is 7 multiplies or adds
  // after r (Horner's is 26): the exponential sits on the online step's critical path
  // (bench/README.md, "Density HMMs"). As accurate as Horner here: within 1 ulp of libm.
  Block p[kCount];
  for (int b = 0; b < kCount; ++b) {
    const Block x = r[b];
    const Block x2 = x * x;
    const Block x4 = x2 * x2;
    const Block x8 = x4 * x4;
    const Block q0 = (1.0 / 2.0) + x * (1.0 / 6.0);
    const Block q1 = (1.0 / 24.0) + x * (1.0 / 120.0);
    const Block q2 = (1.0 / 720.0) + x * (1.0 / 5040.0);
    const Block q3 = (1.0 / 40320.0) + x * (1.0 / 362880.0);
    const Block q4 = (1.0 / 3628800.0) + x * (1.0 / 39916800.0);
    const Block q5 = (1.0 / 479001600.0) + x * (1.0 / 6227020800.0);
    const Block s0 = q0 + q1 * x2;
    const Block s1 = q2 + q3 * x2;
    const Block s2 = q4 + q5 * x2;
    const Block q = (s0 + s1 * x4) + s2 * x8;
    p[b] = 1.0 + (x + x2 * q);
  }
  Lanes shifter_bits;
  std::memcpy(&shifter_bits, &shifter, sizeof shifter_bits);
  for (int b = 0; b < kCount; ++b) {
    Lanes shifted_bits;
    std::memcpy(&shifted_bits, &shifted[b], sizeof shifted_bits);
    const Lanes k_int = shifted_bits - shifter_bits;         // k, in [-1077, 0]
    const Lanes normal = k_int >= -1022;                     // where 2^k is a normal double
    const Lanes exponent = ((k_int + 1023) & normal) << 52;  // the bits of 2^k (of 0.0 elsewhere)
    Block scale;
    std::memcpy(&scale, &exponent, sizeof scale);
    block_at(out + b * kBlock) = p[b] * scale;
  }
}

/// out[0..4) = e^x[0..4) for x <= 0: one block.
inline void exp_nonpositive(const double* in, double* out) { exp_nonpositive_blocks<1>(in, out); }

}  // namespace augur::detail
