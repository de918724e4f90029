#include "identify/compare/statistics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace identify {
namespace {

using cd = std::complex<double>;

TEST(Statistics, StudentTailMatchesTables) {
  // Cauchy (1 dof): P(T >= 1) = 1/4 exactly.
  EXPECT_NEAR(StudentTUpperTail(1.0, 1.0), 0.25, 1e-13);
  EXPECT_NEAR(StudentTUpperTail(0.0, 6.0), 0.5, 1e-15);
  // Two-sided 5 % points of the usual tables (4 printed digits).
  EXPECT_NEAR(StudentTUpperTail(2.447, 6.0), 0.025, 2e-5);
  EXPECT_NEAR(StudentTUpperTail(2.228, 10.0), 0.025, 2e-5);
  EXPECT_NEAR(StudentTUpperTail(12.706, 1.0), 0.025, 2e-6);
  // Many degrees of freedom: the normal, P(Z >= 1.96) = 0.0249979.
  EXPECT_NEAR(StudentTUpperTail(1.959964, 1e7), 0.025, 1e-6);
  EXPECT_NEAR(StudentTUpperTail(-2.447, 6.0), 0.975, 2e-5);
  EXPECT_EQ(StudentTUpperTail(INFINITY, 3.0), 0.0);
  EXPECT_EQ(StudentTUpperTail(-INFINITY, 3.0), 1.0);
}

TEST(Statistics, PairedLogRatioTestOnKnownNumbers) {
  // d = ln 2, ln 4, ln 8: mean 2 ln 2, sd ln 2, t = 2 ln2 / (ln2 / sqrt 3) = 2 sqrt 3.
  const PairedTest t = PairedLogRatioTest({2, 4, 8}, {1, 1, 1});
  EXPECT_NEAR(t.mean_log_ratio, 2 * std::log(2.0), 1e-14);
  EXPECT_NEAR(t.ratio, 4.0, 1e-13);
  EXPECT_NEAR(t.t, 2 * std::sqrt(3.0), 1e-12);
  EXPECT_EQ(t.cuts, 3);
  EXPECT_EQ(t.worse_cuts, 3);
  EXPECT_NEAR(t.p_value, StudentTUpperTail(2 * std::sqrt(3.0), 2.0), 1e-15);
  // Scale-free: multiplying every loss of both by a constant changes nothing.
  const PairedTest s = PairedLogRatioTest({20, 40, 80}, {10, 10, 10});
  EXPECT_NEAR(s.t, t.t, 1e-12);
}

TEST(Statistics, PairedLogRatioTestEdgeCases) {
  const PairedTest same = PairedLogRatioTest({3, 5, 7}, {3, 5, 7});
  EXPECT_EQ(same.t, 0.0);
  EXPECT_EQ(same.p_value, 0.5);
  const PairedTest constant = PairedLogRatioTest({2, 2, 2}, {1, 1, 1});
  EXPECT_TRUE(std::isinf(constant.t) && constant.t > 0);
  EXPECT_EQ(constant.p_value, 0.0);
  const PairedTest one = PairedLogRatioTest({2}, {1});
  EXPECT_EQ(one.p_value, 1.0);  // one cut: no spread, no test
  EXPECT_NEAR(one.ratio, 2.0, 1e-15);
}

// White complex Gaussian residuals, or moving averages of them along the lines.
Eigen::MatrixXcd Residuals(int lines, int channels, int average, unsigned seed, bool common = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::MatrixXcd w(lines + average, channels);
  for (Eigen::Index l = 0; l < w.rows(); ++l) {
    const cd shared(n01(rng), n01(rng));
    for (int c = 0; c < channels; ++c) w(l, c) = common ? shared : cd(n01(rng), n01(rng));
  }
  Eigen::MatrixXcd e = Eigen::MatrixXcd::Zero(lines, channels);
  for (int l = 0; l < lines; ++l)
    for (int k = 0; k < average; ++k) e.row(l) += w.row(l + k);
  return e;
}

TEST(Statistics, WhiteResidualsAreIndependent) {
  const ResidualCorrelation r = EstimateResidualCorrelation(Residuals(4000, 6, 1, 3));
  EXPECT_EQ(r.n, 48000);
  EXPECT_NEAR(r.tau, 1.0, 0.1);
  EXPECT_NEAR(r.effective_channels, 6.0, 0.05);
  EXPECT_NEAR(r.channel_factor, 1.0, 0.01);
  EXPECT_NEAR(r.n_eff / r.n, 1.0, 0.1);
}

TEST(Statistics, MovingAverageAlongTheLinesHasItsIntegratedTime) {
  // Sum of 3 white values: rho_1 = 2/3, rho_2 = 1/3, tau = 1 + 2 (2/3 + 1/3) = 3.
  const ResidualCorrelation r = EstimateResidualCorrelation(Residuals(6000, 6, 3, 5));
  EXPECT_NEAR(r.autocorrelation[1], 2.0 / 3.0, 0.03);
  EXPECT_NEAR(r.autocorrelation[2], 1.0 / 3.0, 0.03);
  EXPECT_NEAR(r.tau, 3.0, 0.3);
  EXPECT_NEAR(r.n_eff, r.n / (r.tau * r.channel_factor), 1e-9 * r.n);
}

TEST(Statistics, IdenticalChannelsCountAsOne) {
  const ResidualCorrelation r = EstimateResidualCorrelation(Residuals(3000, 4, 1, 7, true));
  EXPECT_NEAR(r.effective_channels, 1.0, 1e-9);
  EXPECT_NEAR(r.channel_factor, 4.0, 1e-8);
}

TEST(Statistics, InformationCriteriaFromTheResidualLikelihood) {
  const InformationCriteria ic = ComputeInformationCriteria(200.0, 1000.0, 250.0, 10);
  const double ll = -0.5 * 250.0 * std::log(0.2);
  EXPECT_NEAR(ic.log_likelihood, ll, 1e-12);
  EXPECT_NEAR(ic.aic, -2 * ll + 20, 1e-10);
  EXPECT_NEAR(ic.bic, -2 * ll + 10 * std::log(250.0), 1e-10);
  // The same by hand: ln 0.2 = -1.6094379, ln 250 = 5.5214609;
  // ln L = 125 x 1.6094379 = 201.179739, AIC = -402.359478 + 20, BIC = -402.359478 + 55.214609.
  EXPECT_NEAR(ic.log_likelihood, 201.179739, 1e-6);
  EXPECT_NEAR(ic.aic, -382.359478, 1e-6);
  EXPECT_NEAR(ic.bic, -347.144869, 1e-6);
  // Without correlation (N_eff = N) BIC's penalty is p ln N.
  const InformationCriteria white = ComputeInformationCriteria(200.0, 1000.0, 1000.0, 10);
  EXPECT_NEAR(white.bic - white.aic, 10 * std::log(1000.0) - 20, 1e-10);
  // Two more parameters must buy ln(N_eff) each in BIC: a 2 % smaller RSS is not enough here.
  const InformationCriteria richer = ComputeInformationCriteria(196.0, 1000.0, 250.0, 12);
  EXPECT_GT(richer.bic, ic.bic);
  EXPECT_LT(richer.aic - ic.aic, 2 * 2.0);
}

}  // namespace
}  // namespace identify
