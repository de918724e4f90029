#include "identify/estimation/lsfd.hpp"

#include <gtest/gtest.h>

#include "support/synthetic_frf.hpp"

namespace identify {
namespace {

Eigen::VectorXcd Poles(const std::vector<testing::SyntheticMode>& modes) {
  Eigen::VectorXcd s(static_cast<Eigen::Index>(modes.size()));
  for (size_t j = 0; j < modes.size(); ++j) s[static_cast<Eigen::Index>(j)] = testing::PoleOf(modes[j]);
  return s;
}

TEST(Lsfd, RecoversExactResiduesAndResidualTerms) {
  const auto modes = testing::ReferenceMachineModes();
  const double upper = 1e-10, lower = 2e-5;
  const FrfData data = testing::MakePointFrf(modes, testing::AnalyserLines(), 0.0, 1, upper, lower);
  const FrfMatrix H = BuildFrfMatrix(data, 0, 0);
  const ResidueFit fit = FitResidues(H, Poles(modes), true, true);
  for (int c = 0; c < H.num_channels(); ++c) {
    const auto& ch = data.channels[static_cast<size_t>(c)];
    for (size_t j = 0; j < modes.size(); ++j) {
      const auto R = testing::ResidueOf(modes[j], ch.response - 'x', ch.excitation - 'x');
      EXPECT_LT(std::abs(fit.residues(c, static_cast<Eigen::Index>(j)) - R),
                1e-9 * std::abs(testing::ResidueOf(modes[j], 0, 0)))
          << ch.name << " mode " << j;
    }
    EXPECT_NEAR(fit.upper[c], upper, 1e-8 * upper);
    EXPECT_NEAR(fit.lower[c], lower, 1e-8 * lower);
    EXPECT_LT(fit.weighted_rss[c], 1e-15);
    // The model rebuilds the data.
    const Eigen::VectorXcd model =
        SynthesiseReceptance(Poles(modes), fit.residues.row(c).transpose(), fit.upper[c], fit.lower[c], H.omega);
    EXPECT_LT((model - H.H[static_cast<size_t>(c)]).norm(), 1e-9 * H.H[static_cast<size_t>(c)].norm());
  }
}

TEST(Lsfd, MisfitWithoutAPoleIsThatOfTheFitWithoutIt) {
  const auto modes = testing::ReferenceMachineModes();
  const FrfData data = testing::MakePointFrf(modes, testing::AnalyserLines(), 0.01, 4);
  const FrfMatrix H = BuildFrfMatrix(data, 0, 0);
  const Eigen::VectorXcd s = Poles(modes);
  const Eigen::MatrixXd without = MisfitWithoutEachPole(H, s, true, true);
  for (int j = 0; j < 5; ++j) {
    Eigen::VectorXcd rest(4);
    for (int q = 0, i = 0; q < 5; ++q)
      if (q != j) rest[i++] = s[q];
    const ResidueFit fit = FitResidues(H, rest, true, true);
    for (int c = 0; c < H.num_channels(); ++c)
      EXPECT_NEAR(without(c, j), fit.weighted_rss[c], 1e-6 * fit.weighted_rss[c]) << c << " " << j;
  }
}

TEST(Lsfd, FitsAndMisfitsWithoutEachPoleAtOnceAreThoseOfEachAlone) {
  const auto modes = testing::ReferenceMachineModes();
  const FrfData data = testing::MakePointFrf(modes, testing::AnalyserLines(), 0.01, 4);
  const FrfMatrix H = BuildFrfMatrix(data, 0, 0);
  const Eigen::VectorXcd s = Poles(modes);
  Eigen::MatrixXd without;
  const ResidueFit both = FitResidues(H, s, true, false, &without);
  const ResidueFit fit = FitResidues(H, s, true, false);
  EXPECT_EQ(both.residues, fit.residues);
  EXPECT_EQ(both.lower, fit.lower);
  EXPECT_EQ(both.upper, fit.upper);
  EXPECT_EQ(both.weighted_rss, fit.weighted_rss);
  EXPECT_EQ(without, MisfitWithoutEachPole(H, s, true, false));
}

TEST(Lsfd, AProblemWithoutAPoleIsTheProblemOfTheOtherPoles) {
  const auto modes = testing::ReferenceMachineModes();
  const FrfData data = testing::MakePointFrf(modes, testing::AnalyserLines(), 0.01, 4);
  const FrfMatrix H = BuildFrfMatrix(data, 0, 0);
  const Eigen::VectorXcd s = Poles(modes);
  ResidueProblem problem(H, s, true, true);
  ASSERT_EQ(problem.num_poles(), 5);
  const Eigen::MatrixXd without = problem.MisfitWithoutEachPole();
  problem.RemovePole(1);
  problem.RemovePole(2);  // the fourth of the five
  ASSERT_EQ(problem.num_poles(), 3);
  const Eigen::VectorXcd rest = (Eigen::VectorXcd(3) << s[0], s[2], s[4]).finished();
  const ResidueFit fit = problem.Fit(), fresh = FitResidues(H, rest, true, true);
  for (int c = 0; c < H.num_channels(); ++c) {
    for (int j = 0; j < 3; ++j)
      EXPECT_LT(std::abs(fit.residues(c, j) - fresh.residues(c, j)), 1e-9 * std::abs(fresh.residues(c, j)))
          << c << " " << j;
    EXPECT_NEAR(fit.upper[c], fresh.upper[c], 1e-9 * std::abs(fresh.upper[c]));
    EXPECT_NEAR(fit.lower[c], fresh.lower[c], 1e-9 * std::abs(fresh.lower[c]));
    EXPECT_NEAR(fit.weighted_rss[c], fresh.weighted_rss[c], 1e-9 * fresh.weighted_rss[c]);
    // The misfit without a pole, before it was removed, is that of the fit without it.
    EXPECT_NEAR(without(c, 1),
                FitResidues(H, (Eigen::VectorXcd(4) << s[0], s[2], s[3], s[4]).finished(), true, true).weighted_rss[c],
                1e-9 * without(c, 1));
  }
}

TEST(Lsfd, AProblemWithoutPolesFitsTheResidualTermsAlone) {
  const auto modes = testing::ReferenceMachineModes();
  const FrfData data = testing::MakePointFrf(modes, testing::AnalyserLines(), 0.0, 1, 1e-10, 2e-5);
  const FrfMatrix H = BuildFrfMatrix(data, 0, 0);
  ResidueProblem problem(H, Eigen::VectorXcd(), true, true);
  const ResidueFit fit = problem.Fit();
  EXPECT_EQ(fit.residues.cols(), 0);
  EXPECT_EQ(problem.MisfitWithoutEachPole().cols(), 0);
  for (int c = 0; c < H.num_channels(); ++c) {
    EXPECT_GT(fit.weighted_rss[c], 0.0);
    EXPECT_TRUE(std::isfinite(fit.upper[c]) && std::isfinite(fit.lower[c]));
  }
}

}  // namespace
}  // namespace identify
