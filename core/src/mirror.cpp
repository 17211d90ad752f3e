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

bool differs(double a, double b, double tolerance) { return !(std::abs(a - b) <= tolerance); }

std::string cell(const char* matrix, Eigen::Index i, Eigen::Index j) {
  return std::string("/") + matrix + "/" + std::to_string(i) + "/" + std::to_string(j);
}

// π' and A' of the mirror-tied model of (π, A): π / 2 twice, and A on both diagonal blocks.
struct TiedChain {
  Eigen::VectorXd pi;
  Eigen::MatrixXd A;
};
TiedChain tied_chain(const Eigen::VectorXd& pi, const Eigen::MatrixXd& A) {
  const Eigen::Index n = pi.size();
  TiedChain chain{Eigen::VectorXd(2 * n), Eigen::MatrixXd::Zero(2 * n, 2 * n)};
  chain.pi << pi / 2.0, pi / 2.0;
  chain.A.topLeftCorner(n, n) = A;
  chain.A.bottomRightCorner(n, n) = A;
  return chain;
}

// π and A of a mirror-tied model (either kind): an even number of states, each twin's π equal to
// its original's, and the transitions of the twins those of the originals, whichever half they
// lead to.
std::optional<Error> check_tied_chain(const Eigen::VectorXd& pi, const Eigen::MatrixXd& A,
                                      double tolerance) {
  const Eigen::Index states = pi.size();
  if (states % 2 != 0) {
    return tie_error("/pi", "an odd number of states (" + std::to_string(states) + ") cannot be twins");
  }
  const Eigen::Index n = states / 2;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (differs(pi(i), pi(n + i), tolerance)) {
      return tie_error("/pi/" + std::to_string(n + i),
                       "pi of state " + std::to_string(n + i) + " differs from its twin " + std::to_string(i));
    }
    for (Eigen::Index j = 0; j < states; ++j) {
      const Eigen::Index twin_j = j < n ? j + n : j - n;
      if (differs(A(i, j), A(n + i, twin_j), tolerance)) {
        return tie_error(cell("A", n + i, twin_j), "A differs from its twin A/" + std::to_string(i) +
                                                       "/" + std::to_string(j));
      }
    }
  }
  return std::nullopt;
}

void check_signs(const FeatureMirror& signs, int dimensions) {
  if (static_cast<int>(signs.size()) != dimensions) {
    throw std::invalid_argument("mirror signs have " + std::to_string(signs.size()) +
                                " features, the model " + std::to_string(dimensions));
  }
  for (std::size_t d = 0; d < signs.size(); ++d) {
    if (signs[d] != 1.0 && signs[d] != -1.0) {
      throw std::invalid_argument("mirror sign of feature " + std::to_string(d) + " is not +1 or -1");
    }
  }
}

// A state's emission reflected: every mean multiplied by its feature's sign.
GaussianMixture mirrored(const GaussianMixture& b, const FeatureMirror& signs) {
  GaussianMixture image = b;
  for (Eigen::Index d = 0; d < image.means.cols(); ++d) {
    image.means.col(d) *= signs[static_cast<std::size_t>(d)];
  }
  return image;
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
  const TiedChain chain = tied_chain(base.pi(), base.A());
  Eigen::MatrixXd B(2 * n, base.num_symbols());
  B.topRows(n) = base.B();
  for (Eigen::Index k = 0; k < base.num_symbols(); ++k) {
    B.bottomRows(n).col(k) = base.B().col(mirror[static_cast<std::size_t>(k)]);
  }
  return Hmm(chain.pi, chain.A, B);
}

std::optional<Error> check_mirror_tied(const Hmm& hmm, const SymbolMirror& mirror,
                                       double tolerance) {
  if (static_cast<int>(mirror.size()) != hmm.num_symbols()) {
    return tie_error("/B/0", "the encoder's mirror map has " + std::to_string(mirror.size()) +
                                 " symbols, B has " + std::to_string(hmm.num_symbols()));
  }
  if (auto error = check_tied_chain(hmm.pi(), hmm.A(), tolerance)) return error;
  const Eigen::Index n = hmm.num_states() / 2;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index k = 0; k < hmm.num_symbols(); ++k) {
      const int image = mirror[static_cast<std::size_t>(k)];
      if (differs(hmm.B()(n + i, k), hmm.B()(i, image), tolerance)) {
        return tie_error(cell("B", n + i, k), "B differs from its twin's mirror symbol B/" +
                                                  std::to_string(i) + "/" + std::to_string(image));
      }
    }
  }
  return std::nullopt;
}

FeatureSequence canonical_handedness(const FeatureSequence& sequence, const FeatureMirror& signs) {
  if (sequence.rows() > 0 && static_cast<std::size_t>(sequence.cols()) != signs.size()) {
    throw std::invalid_argument("mirror signs have " + std::to_string(signs.size()) +
                                " features, the sequence " + std::to_string(sequence.cols()));
  }
  for (Eigen::Index t = 0; t < sequence.rows(); ++t) {
    for (Eigen::Index d = 0; d < sequence.cols(); ++d) {
      if (signs[static_cast<std::size_t>(d)] > 0.0 || sequence(t, d) == 0.0) continue;
      if (sequence(t, d) > 0.0) return sequence;
      FeatureSequence mirrored = sequence;
      for (Eigen::Index c = 0; c < sequence.cols(); ++c) {
        mirrored.col(c) *= signs[static_cast<std::size_t>(c)];
      }
      return mirrored;
    }
  }
  return sequence;  // no handed feature: the sequence is its own mirror image
}

DensityHmm mirror_tied(const DensityHmm& base, const FeatureMirror& signs) {
  check_signs(signs, base.num_dimensions());
  const TiedChain chain = tied_chain(base.pi(), base.A());
  std::vector<GaussianMixture> emissions = base.emissions();
  for (const GaussianMixture& b : base.emissions()) emissions.push_back(mirrored(b, signs));
  return DensityHmm(chain.pi, chain.A, emissions);
}

std::optional<Error> check_mirror_tied(const DensityHmm& hmm, const FeatureMirror& signs,
                                       double tolerance) {
  if (static_cast<int>(signs.size()) != hmm.num_dimensions()) {
    return tie_error("/emissions/0/means/0",
                     "the encoder's mirror signs have " + std::to_string(signs.size()) +
                         " features, the means " + std::to_string(hmm.num_dimensions()));
  }
  if (auto error = check_tied_chain(hmm.pi(), hmm.A(), tolerance)) return error;
  const std::size_t n = static_cast<std::size_t>(hmm.num_states() / 2);
  for (std::size_t i = 0; i < n; ++i) {
    const GaussianMixture twin = mirrored(hmm.emissions()[i], signs);
    const GaussianMixture& b = hmm.emissions()[n + i];
    const std::string at = "/emissions/" + std::to_string(n + i);
    const std::string rule = " differs from its twin's mirror image, state " + std::to_string(i);
    for (Eigen::Index k = 0; k < b.weights.size(); ++k) {
      if (differs(b.weights(k), twin.weights(k), tolerance)) {
        return tie_error(at + "/weights/" + std::to_string(k), "the weight" + rule);
      }
      for (Eigen::Index d = 0; d < b.means.cols(); ++d) {
        if (differs(b.means(k, d), twin.means(k, d), tolerance)) {
          return tie_error(at + cell("means", k, d), "the mean" + rule);
        }
        if (differs(b.variances(k, d), twin.variances(k, d), tolerance)) {
          return tie_error(at + cell("variances", k, d), "the variance" + rule);
        }
      }
    }
  }
  return std::nullopt;
}

}  // namespace augur
