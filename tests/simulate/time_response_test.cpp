#include "identify/simulate/time_response.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "reference/single_dof_time_response.hpp"

namespace identify {
namespace {

// m = 120 kg, f_n = 45 Hz, zeta = 0.04: a tool-holder-like oscillator.
reference::SingleDofTimeResponse Oscillator() {
  const double m = 120.0, wn = 2 * M_PI * 45.0, zeta = 0.04;
  return {{m, 2 * zeta * m * wn, m * wn * wn}};  // m, b, k
}

TEST(TimeResponse, ImpulseResponseOfSingleDofMatchesClosedForm) {
  const auto osc = Oscillator();
  const StateSpaceModel ss = RealiseStateSpace(osc.AsChainModel());
  const double dt = 1.0 / 1280;
  const int samples = 2048;
  const Eigen::MatrixXd y = ImpulseResponse(ss, 0, dt, samples);
  const double peak = 1.0 / (120.0 * osc.osc.w0());  // |h| <= 1 / (m wd), about this
  double err_u = 0, err_v = 0;
  for (int k = 0; k < samples; ++k) {
    err_u = std::max(err_u, std::abs(y(k, kDisplacementRow) - osc.ImpulseDisplacement(k * dt)));
    err_v = std::max(err_v, std::abs(y(k, kVelocityRow) - osc.ImpulseVelocity(k * dt)));
  }
  EXPECT_LT(err_u, 1e-9 * peak);
  EXPECT_LT(err_v, 1e-9 * peak * osc.osc.w0());
  // Only x moves: y and z rows stay zero.
  EXPECT_EQ(y.col(kDisplacementRow + 1).cwiseAbs().maxCoeff(), 0.0);
}

TEST(TimeResponse, FirstOrderHoldIsExactForStepAndRamp) {
  const auto osc = Oscillator();
  const StateSpaceModel ss = RealiseStateSpace(osc.AsChainModel());
  const double dt = 1.0 / 1000, k = 120.0 * osc.osc.w0() * osc.osc.w0();
  const int samples = 1500;
  Eigen::MatrixXd step = Eigen::MatrixXd::Zero(samples, 3), ramp = Eigen::MatrixXd::Zero(samples, 3);
  step.col(0).setOnes();
  for (int i = 0; i < samples; ++i) ramp(i, 0) = i * dt;
  const Eigen::MatrixXd ys = SimulateForceHistory(ss, step, dt), yr = SimulateForceHistory(ss, ramp, dt);
  double err_s = 0, err_r = 0, err_a = 0;
  for (int i = 0; i < samples; ++i) {
    const double t = i * dt;
    err_s = std::max(err_s, std::abs(ys(i, kDisplacementRow) - osc.StepDisplacement(t)));
    const double ramp_u = osc.RampDisplacement(t);
    err_r = std::max(err_r, std::abs(yr(i, kDisplacementRow) - ramp_u));
    // Acceleration = (F - b v - k u) / m.
    const double a =
        (1.0 - 2 * osc.osc.zeta() * osc.osc.w0() * 120.0 * ys(i, kVelocityRow) - k * ys(i, kDisplacementRow)) / 120.0;
    err_a = std::max(err_a, std::abs(ys(i, kAccelerationRow) - a));
  }
  EXPECT_LT(err_s, 1e-9 * 2.0 / k);
  EXPECT_LT(err_r, 1e-9 * samples * dt / k);
  EXPECT_LT(err_a, 1e-12 / 120.0);
}

TEST(TimeResponse, DiscretisationMatchesRepeatedSteps) {
  // Phi(2h) = Phi(h)^2: the exponential is a semigroup (a check that does not use the oscillator).
  const auto osc = Oscillator();
  const StateSpaceModel ss = RealiseStateSpace(osc.AsChainModel());
  const DiscreteStateSpace d1 = DiscretiseFirstOrderHold(ss, 1e-3), d2 = DiscretiseFirstOrderHold(ss, 2e-3);
  EXPECT_LT((d1.Phi * d1.Phi - d2.Phi).norm(), 1e-13 * d2.Phi.norm());
  // Constant force: Gamma0 + Gamma1 over two steps equals one double step.
  const Eigen::MatrixXd G1 = d1.Gamma0 + d1.Gamma1, G2 = d2.Gamma0 + d2.Gamma1;
  EXPECT_LT((d1.Phi * G1 + G1 - G2).norm(), 1e-12 * G2.norm());
}

}  // namespace
}  // namespace identify
