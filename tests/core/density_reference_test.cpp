// density_reference_test.cpp: the DensityHmm algorithms against tests/data/density, results that
// pomegranate 0.14 and an independent numpy implementation agree on (see generate.py there).
#include <gtest/gtest.h>

#include <string>

#include "augur/core/density_algorithms.hpp"
#include "augur/core/model.hpp"
#include "test_support.hpp"

namespace augur {
namespace {

using test::near_relative;

class DensityReference : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    const nlohmann::json data = test::read_json("density/" + GetParam() + ".json");
    hmm_ = std::make_unique<DensityHmm>(density_hmm_from_json(data.at("model"), GetParam()));
    for (const auto& rows : data.at("sequences")) {
      FeatureSequence x(static_cast<Eigen::Index>(rows.size()), hmm_->num_dimensions());
      for (std::size_t t = 0; t < rows.size(); ++t) {
        for (int d = 0; d < hmm_->num_dimensions(); ++d) {
          x(static_cast<Eigen::Index>(t), d) = rows[t][static_cast<std::size_t>(d)].get<double>();
        }
      }
      sequences_.push_back(x);
    }
    expected_ = data.at("expected");
  }
  std::unique_ptr<DensityHmm> hmm_;
  std::vector<FeatureSequence> sequences_;
  nlohmann::json expected_;
};

TEST_P(DensityReference, LogLikelihoodsAgreeTo1e12) {
  const std::vector<double> batch = log_likelihoods(*hmm_, sequences_, 2);
  for (std::size_t s = 0; s < sequences_.size(); ++s) {
    EXPECT_TRUE(near_relative(batch[s], expected_["loglik"][s].get<double>(), 1e-12))
        << "sequence " << s;
  }
}

TEST_P(DensityReference, ViterbiPathsAndLogProbabilitiesAgree) {
  for (std::size_t s = 0; s < sequences_.size(); ++s) {
    const ViterbiResult result = viterbi(*hmm_, sequences_[s]);
    EXPECT_EQ(result.path, expected_["viterbi"][s]["path"].get<std::vector<int>>())
        << "sequence " << s;
    EXPECT_TRUE(near_relative(result.log_probability, expected_["viterbi"][s]["logp"].get<double>(),
                              1e-12));
  }
}

TEST_P(DensityReference, PosteriorsAgreeTo1e10) {
  for (std::size_t s = 0; s < sequences_.size(); ++s) {
    const Eigen::MatrixXd gamma = posterior_states(*hmm_, sequences_[s]);
    const auto& rows = expected_["posteriors"][s];
    for (Eigen::Index t = 0; t < gamma.rows(); ++t) {
      for (Eigen::Index j = 0; j < gamma.cols(); ++j) {
        EXPECT_NEAR(gamma(t, j),
                    rows[static_cast<std::size_t>(t)][static_cast<std::size_t>(j)].get<double>(),
                    1e-10)
            << "sequence " << s << " step " << t << " state " << j;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, DensityReference,
                         ::testing::Values("gauss_n2_d1", "gauss_n3_d2", "gauss_n8_d3",
                                           "mix_n2_k2_d2", "mix_n4_k3_d3", "sparse_n5_k2_d2"));

}  // namespace
}  // namespace augur
