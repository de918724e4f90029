#include "identify/modal/receptance.hpp"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include "reference/single_dof_oscillator.hpp"
#include "reference/two_dof_pendulum.hpp"
#include "support/synthetic_chain.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

Eigen::VectorXd AnalyserLines() { return AngularFrequencies(Eigen::VectorXd::LinSpaced(800, 0.625, 500.0)); }

double MaxRelativeDifference(const ReceptanceMatrix& a, const ReceptanceMatrix& b) {
  // Relative to the largest entry at each line, so that near-zero cross terms do not dominate.
  double worst = 0.0;
  for (Eigen::Index l = 0; l < a.rows(); ++l) {
    const double scale = b.row(l).abs().maxCoeff();
    worst = std::max(worst, (a.row(l) - b.row(l)).abs().maxCoeff() / scale);
  }
  return worst;
}

TEST(Receptance, ModalSuperpositionEqualsDirectSolution) {
  for (const ChainModel& m : {testing::DroopRein(), testing::MakeSerialChain(12)}) {
    const Mbk mbk = testing::StartMbk(m);
    const ModalSolution sol = ComputePoles(mbk);
    ASSERT_TRUE(sol.ok());
    const Eigen::VectorXd w = AnalyserLines();
    EXPECT_LT(MaxRelativeDifference(ModalReceptance(sol, w), DirectReceptance(mbk, w)), 1e-9) << m.name;
  }
}

TEST(Receptance, IsSymmetricWithNegativeImaginaryDriveNearResonance) {
  const Mbk mbk = testing::StartMbk(testing::DroopRein());
  const ModalSolution sol = ComputePoles(mbk);
  const auto table = ModalTable(sol);
  Eigen::VectorXd w(1);
  w << 2 * std::numbers::pi * table[0].f_hz;
  const ReceptanceMatrix H = ModalReceptance(sol, w);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) EXPECT_EQ(H(0, 3 * a + b), H(0, 3 * b + a));
  EXPECT_LT(H(0, 0).imag(), 0.0);  // exp(+i w t): Im H_aa < 0 near a resonance
}

TEST(Receptance, SingleDofOscillatorClosedForm) {
  const reference::SingleDofOscillator ref{12.0, 40.0, 3.0e6};
  const ChainModel model = testing::ParseOk(fmt::format(R"({{"format": "identify-model/1", "name": "sdof",
    "gravity": {{"g": 9.81, "include_stiffness": false}}, "measurement_point": "P",
    "points": [{{"name": "P", "body": "mass", "position": [0, 0, 0]}}],
    "bodies": [{{"name": "mass", "carried_by": "ground", "mass": {}, "cog": [0, 0, 0], "inertia": {{"xx": 1, "yy": 1, "zz": 1}}}}],
    "dofs": [{{"name": "x", "kind": "translation", "axis": [0, 1, 0], "moves": "mass",
              "stiffness": {{"value": {}}}, "damping": {{"value": {}}}}}]}})",
                                                        ref.m, ref.k, ref.b));
  const Mbk mbk = testing::StartMbk(model);
  const ModalSolution sol = ComputePoles(mbk);
  const Eigen::VectorXd w = AnalyserLines();
  const ReceptanceMatrix Hm = ModalReceptance(sol, w), Hd = DirectReceptance(mbk, w);
  for (Eigen::Index l = 0; l < w.size(); ++l) {
    const auto h = ref.Receptance(w[l]);
    EXPECT_LT(std::abs(Hm(l, 4) - h), 1e-12 * std::abs(h));  // H_yy
    EXPECT_LT(std::abs(Hd(l, 4) - h), 1e-12 * std::abs(h));
    EXPECT_EQ(Hm(l, 0), 0.0);  // nothing along x
  }
}

TEST(Receptance, TwoDofPendulumWorkedByHand) {
  const reference::TwoDofPendulum ref{10.0, 4.0, 1.5, 0.8, 1e5, 5e4, 20, 10, 9.81};
  for (bool gravity : {false, true}) {
    const ChainModel m = testing::ParseOk(std::string(R"({"format": "identify-model/1", "name": "pendulum",
      "gravity": {"g": 9.81, "include_stiffness": )") +
                                          (gravity ? "true" : "false") + R"(}, "measurement_point": "top",
      "points": [{"name": "top", "body": "m2", "position": [0, 0, 2.3]}],
      "bodies": [
        {"name": "m1", "carried_by": "ground", "mass": 10, "cog": [0, 0, 1.5], "inertia": {"xx": 0, "yy": 0, "zz": 0}},
        {"name": "m2", "carried_by": "m1", "mass": 4, "cog": [0, 0, 2.3], "inertia": {"xx": 0, "yy": 0, "zz": 0}}],
      "dofs": [
        {"name": "q1", "kind": "rotation", "axis": [0, 1, 0], "pivot": [0, 0, 0], "moves": "m1",
         "stiffness": {"value": 1e5}, "damping": {"value": 20}},
        {"name": "q2", "kind": "rotation", "axis": [0, 1, 0], "pivot": [0, 0, 1.5], "moves": "m2",
         "stiffness": {"value": 5e4}, "damping": {"value": 10}}]})");
    const Mbk mbk = testing::StartMbk(m);
    const ModalSolution sol = ComputePoles(mbk);
    ASSERT_TRUE(sol.ok());
    const Eigen::VectorXd w = AngularFrequencies(Eigen::VectorXd::LinSpaced(300, 0.1, 60.0));
    const ReceptanceMatrix H = ModalReceptance(sol, w);
    for (Eigen::Index l = 0; l < w.size(); ++l) {
      const auto h = ref.Hxx(w[l], gravity);
      EXPECT_LT(std::abs(H(l, 0) - h), 1e-10 * std::abs(h)) << "line " << l << " gravity " << gravity;
    }
  }
}

// Rotating the whole machine and the measurement directions together changes nothing physical:
// H' = Q H Q^T, so |H| (and every invariant) is unchanged.
TEST(Receptance, InvariantWhenMachineAndDirectionsRotateTogether) {
  const ChainModel m = testing::DroopRein();
  const Eigen::Matrix3d Q = SensorRotation(0.3, -0.5, 1.1);
  ChainModel r = m;
  for (auto& b : r.bodies) {
    b.cog = Q * b.cog;
    b.inertia = Q * b.inertia * Q.transpose();
  }
  for (auto& d : r.dofs) {
    d.axis = Q * d.axis;
    d.pivot = Q * d.pivot;
  }
  for (auto& p : r.points) p.position = Q * p.position;
  r.gravity.direction = Q * r.gravity.direction;
  const Eigen::VectorXd w = AnalyserLines();
  const ReceptanceMatrix H = ModalReceptance(ComputePoles(testing::StartMbk(m)), w);
  const ReceptanceMatrix Hr = ModalReceptance(ComputePoles(testing::StartMbk(r)), w);
  for (Eigen::Index l = 0; l < w.size(); l += 7) {
    Eigen::Matrix3cd A, Ar;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) A(a, b) = H(l, 3 * a + b), Ar(a, b) = Hr(l, 3 * a + b);
    const Eigen::Matrix3cd expected = Q.cast<std::complex<double>>() * A * Q.transpose().cast<std::complex<double>>();
    EXPECT_LT((Ar - expected).norm(), 1e-9 * A.norm()) << "line " << l;
    EXPECT_NEAR(Ar.norm(), A.norm(), 1e-9 * A.norm());
  }
}

TEST(Receptance, ObservedReceptanceAppliesSensorRotationAndWindowDecay) {
  ChainModel m = testing::DroopRein();
  m.observation.active = true;
  m.observation.sensor_angle_z = {0.05, -0.2, 0.2, false};
  m.observation.window_decay = {2.5, 0.0, 10.0, false};
  const auto params = ListParameters(m);
  const Mbk mbk = AssembleMbk(m, params, StartValues(params));
  const ModalSolution sol = ComputePoles(mbk);
  const Eigen::VectorXd w = AnalyserLines();
  const ReceptanceMatrix Ho = ObservedReceptance(mbk, sol, w);
  // Independent route: the direct solution at s = i w + sigma, then R^T H.
  const Eigen::VectorXcd s = (std::complex<double>(0, 1) * w.cast<std::complex<double>>()).array() + 2.5;
  const ReceptanceMatrix Hd = DirectTransfer(mbk, s);
  const Eigen::Matrix3d R = SensorRotation(0, 0, 0.05);
  for (Eigen::Index l = 0; l < w.size(); l += 11) {
    Eigen::Matrix3cd A, B;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) A(a, b) = Hd(l, 3 * a + b), B(a, b) = Ho(l, 3 * a + b);
    EXPECT_LT((R.transpose().cast<std::complex<double>>() * A - B).norm(), 1e-9 * A.norm());
  }
}

TEST(Receptance, AtAnExactResonanceOfAnUndampedModelIsInfiniteNotACrash) {
  const reference::SingleDofOscillator ref{1.0, 0.0, 1.0e4};  // w0 = 100 rad/s
  ChainModel model = testing::ParseOk(R"({"format": "identify-model/1", "name": "undamped",
    "gravity": {"g": 9.81, "include_stiffness": false}, "measurement_point": "P",
    "points": [{"name": "P", "body": "mass", "position": [0, 0, 0]}],
    "bodies": [{"name": "mass", "carried_by": "ground", "mass": 1, "cog": [0, 0, 0], "inertia": {"xx": 1, "yy": 1, "zz": 1}}],
    "dofs": [{"name": "x", "kind": "translation", "axis": [1, 0, 0], "moves": "mass",
              "stiffness": {"value": 1e4}, "damping": {"value": 0}}]})");
  const Mbk mbk = testing::StartMbk(model);
  const ModalSolution sol = ComputePoles(mbk);
  ASSERT_TRUE(sol.ok());
  Eigen::VectorXd w(2);
  w << 50.0, 100.0;
  const ReceptanceMatrix H = ModalReceptance(sol, w);
  EXPECT_NEAR(H(0, 0).real(), ref.Receptance(50.0).real(), 1e-15);
  EXPECT_FALSE(std::isfinite(std::abs(H(1, 0))));  // the caller must check; the fit rejects it
}

}  // namespace
}  // namespace identify
