// symbol_checks.cpp: the range checks of symbol_checks.hpp, with their messages.
#include "symbol_checks.hpp"

#include <stdexcept>
#include <string>

namespace augur::detail {

void check_symbol(int symbol, int num_symbols) {
  if (symbol < 0 || symbol >= num_symbols) {
    throw std::out_of_range("symbol " + std::to_string(symbol) + " is out of range, expected 0.." +
                            std::to_string(num_symbols - 1) +
                            " (M = " + std::to_string(num_symbols) + ")");
  }
}

namespace {
/// Throws "<prefix>position T: symbol S is out of range, expected 0..M-1 (M = M)" when a symbol
/// is outside [0, M). The prefix is made only then (a string per sequence would cost more than
/// the check).
template <class Prefix>
void check_symbols_of(const int* symbols, std::size_t length, int num_symbols,
                      const Prefix& prefix) {
  for (std::size_t t = 0; t < length; ++t) {
    const int symbol = symbols[t];
    if (symbol < 0 || symbol >= num_symbols) {
      throw std::out_of_range(prefix() + "position " + std::to_string(t) + ": symbol " +
                              std::to_string(symbol) + " is out of range, expected 0.." +
                              std::to_string(num_symbols - 1) +
                              " (M = " + std::to_string(num_symbols) + ")");
    }
  }
}

/// "sequence S, ", the prefix of a batch's messages.
auto sequence_prefix(std::size_t s) {
  return [s] { return "sequence " + std::to_string(s) + ", "; };
}
}  // namespace

void check_sequences(const std::vector<std::vector<int>>& sequences, int num_symbols) {
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    check_symbols_of(sequences[s].data(), sequences[s].size(), num_symbols, sequence_prefix(s));
  }
}

void check_sequences(const std::vector<SymbolSpan>& sequences, int num_symbols) {
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    check_symbols_of(sequences[s].symbols, sequences[s].length, num_symbols, sequence_prefix(s));
  }
}

void check_sequence(const std::vector<int>& sequence, int num_symbols) {
  check_symbols_of(sequence.data(), sequence.size(), num_symbols, [] { return std::string(); });
}

}  // namespace augur::detail
