// symbol_checks.hpp (private): sequences of symbols as the batch kernels see them, and the checks
// that every symbol is in [0, M), with the messages that name where one is not.
#pragma once

#include <cstddef>
#include <vector>

namespace augur::detail {

/// Throws std::out_of_range naming the symbol and M when symbol is outside [0, M).
void check_symbol(int symbol, int num_symbols);

/// One sequence's symbols wherever they are stored (a std::vector, a flat batch, NumPy memory):
/// symbols[0..length). What batch scoring works on, whatever form the batch came in.
struct SymbolSpan {
  const int* symbols;
  std::size_t length;
};

/// Whether every one of symbols[0..length) is in [0, M) (M >= 1): one pass, no branch per symbol,
/// one unsigned comparison each (a negative symbol is above M as unsigned).
inline bool symbols_in_range(const int* symbols, std::size_t length, int num_symbols) {
  const auto limit = static_cast<unsigned>(num_symbols);
  unsigned outside = 0;
  for (std::size_t t = 0; t < length; ++t) {
    outside |= static_cast<unsigned>(static_cast<unsigned>(symbols[t]) >= limit);
  }
  return outside == 0;
}

/// Throws std::out_of_range naming the sequence, position and symbol when any symbol is outside
/// [0, M).
void check_sequences(const std::vector<std::vector<int>>& sequences, int num_symbols);
/// The same for sequences given as spans (the same message: sequence s is spans[s]).
void check_sequences(const std::vector<SymbolSpan>& sequences, int num_symbols);
/// The same for one sequence (no copy); the message names the position and symbol.
void check_sequence(const std::vector<int>& sequence, int num_symbols);

}  // namespace augur::detail
