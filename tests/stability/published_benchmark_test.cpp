// The one-DOF milling benchmark of semi-discretization (Insperger & Stepan, "Updated
// semi-discretization method for periodic delay-differential equations with discrete delay",
// Int. J. Numer. Meth. Engng 61 (2004) 117-141, section 5 and its appendix; the same system as
// Insperger, Mann, Stepan & Bayly, Int. J. Mach. Tools Manuf. 43 (2003) 25-34): a tool flexible
// along x only, m_t = 0.03993 kg, f_n = 922 Hz, zeta = 0.011 (k = m_t w_n^2 = 1.34e6 N/m), two
// teeth, Kt = 6e8 N/m^2, Kn = 2e8 N/m^2 (Kr = 1/3), down-milling, speeds 5000-25000 rpm, depths
// 0-10 mm, m = 40 intervals per period.
//
// Checked here: (1) the stability boundary against the paper's own algorithm (its appendix: the
// zeroth-order semi-discretization with the delayed state averaged over each interval, h_i by
// 20-point numerical integration), re-implemented below, for slotting (a/D = 1) and for 5 %
// radial immersion (a/D = 0.05), at 21 speeds 5000-25000 rpm, within 1 % once both have
// converged (m = 160); (2) the feature the paper's a/D = 0.05 chart shows and the
// zero-order solution misses: a period-doubling (flip) lobe, the critical Floquet multiplier
// real and negative, at the speeds where the tooth-passing frequency is near 2 f_n / 3.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <numbers>

#include "identify/stability/semi_discretization.hpp"
#include "identify/stability/zero_order.hpp"
#include "reference/milling_oscillators.hpp"

namespace identify {
namespace {

using reference::kPi;
constexpr int kTeeth = 2;
constexpr double kKt = 6e8, kKn = 2e8, kWn = 922 * 2 * kPi, kZeta = 0.011, kMass = 0.03993;

reference::PlanarOscillator Tool() { return reference::PlanarOscillator::FromModes(kMass, 922, kZeta, 1, 0, 0); }

double EntryRad(double aD) { return std::acos(2 * aD - 1); }  // down-milling; exit pi
MillingConditions Cut(double aD) { return {kTeeth, kKt, kKn / kKt, EntryRad(aD) * 180 / kPi, 180}; }

/// The spectral radius of the paper's appendix algorithm (zeroth-order semi-discretization).
double PaperSpectralRadius(double aD, double rpm, double w, int k = 40, int intk = 20) {
  const double fist = EntryRad(aD), fiex = kPi, dfi = 2 * kPi / kTeeth / k;
  const double kt = kMass * kWn * kWn;
  std::vector<double> h(static_cast<size_t>(k), 0.0);
  for (int i = 1; i <= k; ++i)
    for (int j = 1; j <= kTeeth; ++j)
      for (int d = 1; d <= intk; ++d) {
        const double fi = i * dfi + (j - 1) * 2 * kPi / kTeeth + d * dfi / intk;
        if (fi >= fist && fi <= fiex)
          h[static_cast<size_t>(i - 1)] += (kKt * std::cos(fi) + kKn * std::sin(fi)) * std::sin(fi) / intk;
      }
  const int m = k;
  const double tau = 60 / rpm / kTeeth, dt = tau / m;
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(m + 2, m + 2), Fi = Eigen::MatrixXd::Identity(m + 2, m + 2);
  for (int r = 2; r < m + 2; ++r) D(r, r - 1) = 1;  // d(1:2) = 0 on the first sub-diagonal, then ones
  D(2, 1) = 0;
  D(2, 0) = 1;
  for (int i = 0; i < m; ++i) {
    Eigen::Matrix2d A;
    A << 0, 1, -kWn * kWn - h[static_cast<size_t>(i)] * w * kWn * kWn / kt, -2 * kZeta * kWn;
    Eigen::Matrix2d B = Eigen::Matrix2d::Zero();
    B(1, 0) = h[static_cast<size_t>(i)] * w * kWn * kWn / kt;
    const Eigen::Matrix2d P = (A * dt).exp();
    const Eigen::Matrix2d R = (P - Eigen::Matrix2d::Identity()) * A.inverse() * B;
    D.topLeftCorner(2, 2) = P;
    D.block(0, m, 2, 1) = 0.5 * R.col(0);
    D.block(0, m + 1, 2, 1) = 0.5 * R.col(0);
    Fi = D * Fi;
  }
  return Eigen::EigenSolver<Eigen::MatrixXd>(Fi, false).eigenvalues().cwiseAbs().maxCoeff();
}

/// The lowest depth in 0..10 mm at which the paper's algorithm turns unstable (a scan of 0.2 mm
/// steps, then bisection to 1e-6 m).
double PaperCriticalDepth(double aD, double rpm) {
  double lo = 0;
  for (double w = 2e-4; w <= 10e-3 + 1e-12; w += 2e-4) {
    if (PaperSpectralRadius(aD, rpm, w) >= 1) {
      double hi = w;
      while (hi - lo > 1e-6) {
        const double c = 0.5 * (lo + hi);
        (PaperSpectralRadius(aD, rpm, c) >= 1 ? hi : lo) = c;
      }
      return 0.5 * (lo + hi);
    }
    lo = w;
  }
  return INFINITY;
}

/// Our boundary on the benchmark's speeds, printed beside the paper's algorithm at the paper's
/// m = 40 (its zeroth-order scheme converges more slowly: up to 15 % apart there, at steep lobe
/// flanks), and checked at m = 160, where both have converged: the paper's algorithm is stable
/// 1 % below our depth and unstable 1 % above it, at every speed with a boundary below 10 mm.
void ExpectThePapersBoundary(double aD) {
  const MillingConditions cut = Cut(aD);
  const std::vector<double> rpm = SpeedGrid(5000, 25000, 21);
  SemiDiscretizationOptions o;
  o.intervals = 40;
  const std::vector<double> hints(rpm.size(), 1e-3);
  const StabilityBoundary ours40 = SemiDiscretizationLobes(Tool().Structure(), cut, rpm, hints, {}, o);
  o.intervals = 160;
  o.tolerance = 1e-5;
  const StabilityBoundary ours = SemiDiscretizationLobes(Tool().Structure(), cut, rpm, ours40.depth_m, {}, o);
  for (size_t i = 0; i < rpm.size(); ++i) {
    std::printf("a/D = %.2f %6.0f rpm: m = 40 paper's algorithm %.4f mm, ours %.4f mm; m = 160 ours %.4f mm\n", aD,
                rpm[i], 1e3 * PaperCriticalDepth(aD, rpm[i]), 1e3 * ours40.depth_m[i], 1e3 * ours.depth_m[i]);
    if (!(ours.depth_m[i] < 10e-3)) continue;
    EXPECT_LT(PaperSpectralRadius(aD, rpm[i], 0.99 * ours.depth_m[i], 160), 1.0) << rpm[i] << " rpm";
    EXPECT_GT(PaperSpectralRadius(aD, rpm[i], 1.01 * ours.depth_m[i], 160), 1.0) << rpm[i] << " rpm";
  }
}

TEST(PublishedBenchmark, SlottingBoundaryIsThatOfThePapersAlgorithm) { ExpectThePapersBoundary(1.0); }

TEST(PublishedBenchmark, LowImmersionBoundaryIsThatOfThePapersAlgorithm) { ExpectThePapersBoundary(0.05); }

TEST(PublishedBenchmark, LowImmersionHasAFlipLobeThatTheZeroOrderSolutionMisses) {
  // Period doubling where the tooth-passing frequency is near 2 f_n / 3: rpm = 60 (2 f_n / 3) / N.
  const MillingConditions cut = Cut(0.05);
  const double center = 60 * (2 * 922.0 / 3) / kTeeth;  // 18 440 rpm
  const std::vector<double> rpm = SpeedGrid(0.9 * center, 1.15 * center, 60);
  SemiDiscretizationOptions o;
  o.intervals = 40;
  const StabilityBoundary sd =
      SemiDiscretizationLobes(Tool().Structure(), cut, rpm, std::vector<double>(rpm.size(), 1e-3), {}, o);
  size_t lowest = 0;
  for (size_t i = 0; i < rpm.size(); ++i)
    if (sd.depth_m[i] < sd.depth_m[lowest]) lowest = i;
  const auto H = PeriodicDirectionalMatrix(cut, o.intervals);
  const std::complex<double> mu =
      CriticalMultiplier(Tool().Structure(), cut, H, rpm[lowest], sd.depth_m[lowest] * 1.001);
  std::printf("flip lobe: lowest %.4f mm at %.0f rpm, multiplier %.4f%+.4fi\n", 1e3 * sd.depth_m[lowest], rpm[lowest],
              mu.real(), mu.imag());
  EXPECT_LT(mu.real(), -0.99);
  EXPECT_LT(std::abs(mu.imag()), 1e-6);
  const StabilityBoundary zoa = ZeroOrderLobes(cut, Tool().Tip(300, 3000, 6000), {rpm[lowest]});
  std::printf("zero-order depth there: %.4f mm\n", 1e3 * zoa.depth_m[0]);
  EXPECT_GT(zoa.depth_m[0], 1.5 * sd.depth_m[lowest]);
}

}  // namespace
}  // namespace identify
