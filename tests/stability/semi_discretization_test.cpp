#include "identify/stability/semi_discretization.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "reference/milling_oscillators.hpp"

namespace identify {
namespace {

using reference::kPi;
using reference::PlanarOscillator;

// Two DOF, x and y apart in frequency: 2 kg at 500 Hz and 2.5 kg at 560 Hz, 2 % damping.
PlanarOscillator TwoDof() { return PlanarOscillator::FromModes(2.0, 500, 0.02, 2.5, 560, 0.02); }

TEST(CriticalMultiplier, AtZeroDepthIsTheFreeDecayOverOneToothPeriod) {
  const PlanarOscillator s = TwoDof();
  const MillingConditions cut{2, 6e8, 0.3, 0, 180};
  const double rpm = 7000, tau = ToothPeriod(cut, rpm);
  const auto H = PeriodicDirectionalMatrix(cut, 30);
  const double expected = std::exp(-0.02 * 2 * kPi * 500 * tau);  // the slower decaying x mode
  EXPECT_NEAR(std::abs(CriticalMultiplier(s.Structure(), cut, H, rpm, 0.0)), expected, 1e-9);
}

TEST(SemiDiscretization, AgreesWithTheZeroOrderSolutionInSlottingWithinFivePercent) {
  // Four teeth in slotting: two teeth always cut and H(t) is constant (milling_test), so the
  // zero-order solution is exact for this cut and both methods must give the same lobes.
  const PlanarOscillator s = TwoDof();
  const MillingConditions cut{4, 6e8, 0.3, 0, 180};
  const std::vector<double> rpm = SpeedGrid(3000, 12000, 200);
  const StabilityBoundary zoa = ZeroOrderLobes(cut, s.Tip(200, 1200, 4000), rpm);
  SemiDiscretizationOptions o;
  o.intervals = 40;
  const StabilityBoundary sd = SemiDiscretizationLobes(s.Structure(), cut, rpm, zoa.depth_m, zoa.chatter_hz, o);
  double worst = 0;
  for (size_t i = 0; i < rpm.size(); ++i) {
    ASSERT_TRUE(std::isfinite(zoa.depth_m[i]) && std::isfinite(sd.depth_m[i])) << rpm[i];
    const double e = std::abs(sd.depth_m[i] / zoa.depth_m[i] - 1);
    worst = std::max(worst, e);
    EXPECT_LT(e, 0.05) << rpm[i] << " rpm: zoa " << zoa.depth_m[i] << " sd " << sd.depth_m[i];
  }
  RecordProperty("worst_relative_difference", std::to_string(worst));
  std::printf("largest |sd / zoa - 1| over 200 speeds, 4 teeth slotting: %.4f\n", worst);
}

TEST(SemiDiscretization, ConvergesDoublingTheIntervalsChangesNoDepthByMoreThanOnePercent) {
  const PlanarOscillator s = TwoDof();
  for (int teeth : {4, 2}) {
    const MillingConditions cut{teeth, 6e8, 0.3, 0, 180};
    const std::vector<double> rpm = SpeedGrid(3000 * 4.0 / teeth, 12000 * 4.0 / teeth, 200);
    const StabilityBoundary zoa = ZeroOrderLobes(cut, s.Tip(200, 1200, 4000), rpm);
    SemiDiscretizationOptions o;
    o.intervals = 40;
    const StabilityBoundary a = SemiDiscretizationLobes(s.Structure(), cut, rpm, zoa.depth_m, zoa.chatter_hz, o);
    o.intervals = 80;
    const StabilityBoundary b = SemiDiscretizationLobes(s.Structure(), cut, rpm, a.depth_m, a.chatter_hz, o);
    double worst = 0;
    for (size_t i = 0; i < rpm.size(); ++i) {
      const double e = std::abs(b.depth_m[i] / a.depth_m[i] - 1);
      worst = std::max(worst, e);
      EXPECT_LT(e, 0.01) << teeth << " teeth, " << rpm[i] << " rpm: m = 40 " << a.depth_m[i] << ", m = 80 "
                         << b.depth_m[i];
    }
    std::printf("%d teeth slotting: largest change of depth from 40 to 80 intervals %.4f\n", teeth, worst);
  }
}

TEST(ChatterFrequency, IsTheMultipliersPhasePlusTheNearestToothPassingHarmonic) {
  const double tau = 1e-3;  // 1000 Hz tooth passing
  const std::complex<double> mu = std::polar(1.0, 2 * kPi * 0.3);
  EXPECT_NEAR(ChatterFrequency(mu, tau, 1310), 1300, 1e-9);
  EXPECT_NEAR(ChatterFrequency(mu, tau, 1650), 1700, 1e-9);  // the conjugate's branch: 2000 - 300
  EXPECT_NEAR(ChatterFrequency(std::conj(mu), tau, 1310), 1300, 1e-9);
}

}  // namespace
}  // namespace identify
