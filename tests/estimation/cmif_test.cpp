#include "identify/estimation/cmif.hpp"

#include <gtest/gtest.h>

#include "support/synthetic_frf.hpp"

namespace identify {
namespace {

TEST(Cmif, SeparatesCloseModesOfDifferentShapesOnTheSecondCurve) {
  // Two modes 2 % apart with orthogonal shapes: the second singular value peaks at the weaker one.
  const std::vector<testing::SyntheticMode> modes = {{50.0, 0.02, {1.0, 0.0, 0.2}, 1e-5},
                                                     {51.0, 0.02, {0.0, 1.0, 0.1}, 5e-6}};
  const FrfData data = testing::MakePointFrf(modes, testing::AnalyserLines(400, 0.25));
  const FrfMatrix H = BuildFrfMatrix(data, 0, 0);
  const Cmif cmif = ComputeCmif(H);
  ASSERT_EQ(cmif.singular_values.cols(), 2);
  ASSERT_EQ(cmif.singular_values.rows(), 400);
  // Descending per line, and the first is the matrix 2-norm.
  for (int k = 0; k < 400; ++k) EXPECT_GE(cmif.singular_values(k, 0), cmif.singular_values(k, 1));
  bool first = false, second = false;
  for (const auto& p : cmif.peaks) {
    first = first || (p.curve == 0 && std::abs(p.f_hz - 50.0) <= 0.5);
    second = second || (p.curve == 1 && std::abs(p.f_hz - 51.0) <= 0.5);
  }
  EXPECT_TRUE(first);
  EXPECT_TRUE(second);
}

TEST(Cmif, IgnoresNoisePeaks) {
  const std::vector<testing::SyntheticMode> modes = {{100.0, 0.03, {1.0, 0.5, 0.2}, 1e-5}};
  const FrfData data = testing::MakePointFrf(modes, testing::AnalyserLines(), 0.05, 9);
  const Cmif cmif = ComputeCmif(BuildFrfMatrix(data, 0, 0));
  int on_curve_0 = 0;
  for (const auto& p : cmif.peaks)
    if (p.curve == 0) {
      ++on_curve_0;
      EXPECT_NEAR(p.f_hz, 100.0, 1.0);
    }
  EXPECT_EQ(on_curve_0, 1);
}

}  // namespace
}  // namespace identify
