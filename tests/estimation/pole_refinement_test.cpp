#include "identify/estimation/pole_refinement.hpp"

#include <gtest/gtest.h>

#include "support/synthetic_frf.hpp"

namespace identify {
namespace {

TEST(PoleRefinement, ConvergesToTheTruePolesFromBiasedStarts) {
  const auto modes = testing::ReferenceMachineModes();
  const FrfData data = testing::MakePointFrf(modes, testing::AnalyserLines());
  const FrfMatrix H = BuildFrfMatrix(data, 0, 0);
  Eigen::VectorXcd start(5), truth(5);
  for (int j = 0; j < 5; ++j) {
    auto m = modes[static_cast<size_t>(j)];
    truth[j] = testing::PoleOf(m);
    m.f_hz *= 1.0 + 0.01 * (j % 2 ? 1 : -1);  // 1 % in frequency
    m.zeta *= 1.25;                           // 25 % in damping
    start[j] = testing::PoleOf(m);
  }
  const PoleRefinement r = RefinePoles(H, start, true, true, 200);
  EXPECT_TRUE(r.improved);
  EXPECT_LT(r.final_cost, 1e-12 * r.initial_cost);
  for (int j = 0; j < 5; ++j) EXPECT_LT(std::abs(r.poles[j] - truth[j]) / std::abs(truth[j]), 1e-8) << j;
}

TEST(PoleRefinement, IsUnbiasedUnderNoiseWithMatchingWeights) {
  // 2 % noise over 20 seeds: the mean damping of the most damped mode stays within 2 %.
  const auto modes = testing::ReferenceMachineModes();
  double mean_zeta = 0.0, mean_f = 0.0;
  const int seeds = 20;
  for (int seed = 1; seed <= seeds; ++seed) {
    const FrfData data = testing::MakePointFrf(modes, testing::AnalyserLines(), 0.02, static_cast<unsigned>(seed));
    const FrfMatrix H = BuildFrfMatrix(data, 0, 0);
    Eigen::VectorXcd start(5);
    for (int j = 0; j < 5; ++j) start[j] = testing::PoleOf(modes[static_cast<size_t>(j)]);
    const PoleRefinement r = RefinePoles(H, start, true, true);
    mean_zeta += -r.poles[0].real() / std::abs(r.poles[0]) / seeds;
    mean_f += std::abs(r.poles[0]) / (2 * std::numbers::pi) / seeds;
  }
  EXPECT_NEAR(mean_zeta, modes[0].zeta, 0.02 * modes[0].zeta);
  EXPECT_NEAR(mean_f, modes[0].f_hz, 0.001 * modes[0].f_hz);
}

TEST(PoleRefinement, KeepsThePolesWhenThereIsNothingToGain) {
  const FrfData data = testing::MakePointFrf(testing::ReferenceMachineModes(), testing::AnalyserLines(100));
  const FrfMatrix H = BuildFrfMatrix(data, 0, 0);
  const PoleRefinement r = RefinePoles(H, Eigen::VectorXcd(), true, true);
  EXPECT_FALSE(r.improved);
  EXPECT_EQ(r.poles.size(), 0);
}

}  // namespace
}  // namespace identify
