// mirror.cpp: canonical handedness of sequences and mirror-tied HMMs (see mirror.hpp).
#include "augur/core/mirror.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace augur {
namespace {

void check_map(const SymbolMirror& mirror, int symbols) {
  if (static_cast<int>(mirror.size()) != symbols) {
    throw std::invalid_argument("mirror map has " + std::to_string(mirror.size()) +
                                " symbols, the model " + std::to_string(symbols));
  }
  for (std::size_t k = 0; k < mirror.size(); ++k) {
    const int image = mirror[k];
    if (image < 0 || image >= symbols || mirror[static_cast<std::size_t>(image)] != static_cast<int>(k)) {
      throw std::invalid_argument("mirror map is not an involution at symbol " + std::to_string(k));
    }
  }
}

Error tie_error(const std::string& location, const std::string& rule) {
  return Error("augur.model.304", "<input>", location,
               rule + " (\"symmetry\": \"mirror\" needs mirror-tied states: docs/model-format.md)");
}

}  // namespace

Sequence canonical_handedness(const Sequence& sequence, const SymbolMirror& mirror) {
  for (const int symbol : sequence) {
    if (symbol < 0 || static_cast<std::size_t>(symbol) >= mirror.size()) {
      throw std::invalid_argument("symbol " + std::to_string(symbol) + " is outside the mirror map");
    }
  }
  for (const int symbol : sequence) {
    const int image = mirror[static_cast<std::size_t>(symbol)];
    if (image == symbol) continue;
    if (symbol < image) return sequence;
    Sequence mirrored;
    mirrored.reserve(sequence.size());
    for (const int s : sequence) mirrored.push_back(mirror[static_cast<std::size_t>(s)]);
    return mirrored;
  }
  return sequence;  // no handed symbol: the sequence is its own mirror image
}

Hmm mirror_tied(const Hmm& base, const SymbolMirror& mirror) {
  check_map(mirror, base.num_symbols());
  const Eigen::Index n = base.num_states();
  Eigen::VectorXd pi(2 * n);
  pi << base.pi() / 2.0, base.pi() / 2.0;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  A.topLeftCorner(n, n) = base.A();
  A.bottomRightCorner(n, n) = base.A();
  Eigen::MatrixXd B(2 * n, base.num_symbols());
  B.topRows(n) = base.B();
  for (Eigen::Index k = 0; k < base.num_symbols(); ++k) {
    B.bottomRows(n).col(k) = base.B().col(mirror[static_cast<std::size_t>(k)]);
  }
  return Hmm(pi, A, B);
}

std::optional<Error> check_mirror_tied(const Hmm& hmm, const SymbolMirror& mirror,
                                       double tolerance) {
  if (static_cast<int>(mirror.size()) != hmm.num_symbols()) {
    return tie_error("/B/0", "the encoder's mirror map has " + std::to_string(mirror.size()) +
                                 " symbols, B has " + std::to_string(hmm.num_symbols()));
  }
  const Eigen::Index states = hmm.num_states();
  if (states % 2 != 0) {
    return tie_error("/pi", "an odd number of states (" + std::to_string(states) + ") cannot be twins");
  }
  const Eigen::Index n = states / 2;
  const auto differs = [&](double a, double b) { return !(std::abs(a - b) <= tolerance); };
  const auto cell = [](const char* matrix, Eigen::Index i, Eigen::Index j) {
    return std::string("/") + matrix + "/" + std::to_string(i) + "/" + std::to_string(j);
  };
  for (Eigen::Index i = 0; i < n; ++i) {
    if (differs(hmm.pi()(i), hmm.pi()(n + i))) {
      return tie_error("/pi/" + std::to_string(n + i),
                       "pi of state " + std::to_string(n + i) + " differs from its twin " + std::to_string(i));
    }
    for (Eigen::Index j = 0; j < states; ++j) {
      const Eigen::Index twin_j = j < n ? j + n : j - n;
      if (differs(hmm.A()(i, j), hmm.A()(n + i, twin_j))) {
        return tie_error(cell("A", n + i, twin_j), "A differs from its twin A/" + std::to_string(i) +
                                                       "/" + std::to_string(j));
      }
    }
    for (Eigen::Index k = 0; k < hmm.num_symbols(); ++k) {
      const int image = mirror[static_cast<std::size_t>(k)];
      if (differs(hmm.B()(n + i, k), hmm.B()(i, image))) {
        return tie_error(cell("B", n + i, k), "B differs from its twin's mirror symbol B/" +
                                                  std::to_string(i) + "/" + std::to_string(image));
      }
    }
  }
  return std::nullopt;
}

}  // namespace augur
