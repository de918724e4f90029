#include "identify/modal/poles.hpp"
#include "identify/modal/receptance.hpp"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <numbers>

#include "reference/single_dof_oscillator.hpp"
#include "support/synthetic_chain.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

// A one-body, one-translation model: the single-DOF oscillator m x'' + b x' + k x = f.
ChainModel Oscillator(double m, double b, double k) {
  return testing::ParseOk(fmt::format(R"({{"format": "identify-model/1", "name": "sdof",
    "gravity": {{"g": 9.81, "include_stiffness": false}}, "measurement_point": "P",
    "points": [{{"name": "P", "body": "mass", "position": [0, 0, 0]}}],
    "bodies": [{{"name": "mass", "carried_by": "ground", "mass": {}, "cog": [0, 0, 0],
                 "inertia": {{"xx": 1, "yy": 1, "zz": 1}}}}],
    "dofs": [{{"name": "x", "kind": "translation", "axis": [1, 0, 0], "moves": "mass",
              "stiffness": {{"value": {}}}, "damping": {{"value": {}}}}}]}})",
                                      m, k, b));
}

TEST(Poles, SingleDofOscillatorClosedForm) {
  const reference::SingleDofOscillator ref{12.0, 40.0, 3.0e6};
  const ChainModel model = Oscillator(ref.m, ref.b, ref.k);
  const Mbk mbk = testing::StartMbk(model);
  const ModalSolution sol = ComputePoles(mbk);
  ASSERT_TRUE(sol.ok()) << sol.message;
  ASSERT_EQ(sol.modes.size(), 1u);
  const auto s = sol.s[sol.modes[0]];
  EXPECT_NEAR(s.real(), ref.Pole().real(), 1e-12 * std::abs(ref.Pole()));
  EXPECT_NEAR(s.imag(), ref.Pole().imag(), 1e-12 * std::abs(ref.Pole()));
  const auto table = ModalTable(sol);
  EXPECT_NEAR(table[0].f_hz, ref.w0() / (2 * std::numbers::pi), 1e-9);
  EXPECT_NEAR(table[0].zeta, ref.zeta(), 1e-12);
  EXPECT_EQ(table[0].dominant_direction, 'x');
  // Residue of the SDOF: 1 / (m (s - conj s)) = 1 / (2 i m wd).
  const auto R = Residue(sol, sol.modes[0]);
  const std::complex<double> expected = 1.0 / (2.0 * std::complex<double>(0, 1) * ref.m * s.imag());
  EXPECT_NEAR(std::abs(R(0, 0) - expected), 0.0, 1e-12 * std::abs(expected));
}

// Accept each eigenpair by its backward error, never by comparing eigenvectors.
TEST(Poles, EveryPoleHasASmallBackwardError) {
  for (const ChainModel& m : {testing::DroopRein(), testing::MakeSerialChain(10), testing::MakeSerialChain(40)}) {
    const Mbk mbk = testing::StartMbk(m);
    const ModalSolution sol = ComputePoles(mbk);
    ASSERT_TRUE(sol.ok()) << m.name << ": " << sol.message;
    ASSERT_EQ(sol.num_poles(), 2 * m.num_dofs());
    for (int j = 0; j < sol.num_poles(); ++j)
      EXPECT_LT(BackwardError(mbk, sol, j), 1e4 * m.num_dofs() * kEps) << m.name << " pole " << j;
  }
}

TEST(Poles, DroopReinModesAreSortedAndStable) {
  const ModalSolution sol = ComputePoles(testing::StartMbk(testing::DroopRein()));
  ASSERT_TRUE(sol.ok());
  const auto table = ModalTable(sol);
  ASSERT_EQ(table.size(), 5u);
  for (size_t i = 0; i < table.size(); ++i) {
    EXPECT_GT(table[i].zeta, 0.0);
    EXPECT_FALSE(table[i].overdamped);
    EXPECT_NEAR(table[i].direction_share.sum(), 1.0, 1e-12);
    if (i > 0) {
      EXPECT_GE(table[i].f_hz, table[i - 1].f_hz);
    }
  }
}

TEST(Poles, OverdampedJointGivesRealPoles) {
  // zeta = 3: two real poles -w0 (zeta +- sqrt(zeta^2 - 1)).
  const double m = 2.0, k = 8.0e4, w0 = std::sqrt(k / m), b = 2 * 3.0 * std::sqrt(k * m);
  const ModalSolution sol = ComputePoles(testing::StartMbk(Oscillator(m, b, k)));
  ASSERT_TRUE(sol.ok()) << sol.message;
  const auto table = ModalTable(sol);
  ASSERT_EQ(table.size(), 2u);
  EXPECT_TRUE(table[0].overdamped && table[1].overdamped);
  EXPECT_NEAR(sol.s[table[0].pole].real(), -w0 * (3 - std::sqrt(8.0)), 1e-9 * w0);
  EXPECT_NEAR(sol.s[table[1].pole].real(), -w0 * (3 + std::sqrt(8.0)), 1e-9 * w0);
  EXPECT_EQ(sol.s[table[0].pole].imag(), 0.0);
}

TEST(Poles, ZeroStiffnessGivesARigidBodyModeAtZeroHertz) {
  const ModalSolution sol = ComputePoles(testing::StartMbk(Oscillator(5.0, 30.0, 0.0)));
  ASSERT_TRUE(sol.ok()) << sol.message;
  const auto table = ModalTable(sol);
  ASSERT_EQ(table.size(), 2u);
  EXPECT_NEAR(table[0].f_hz, 0.0, 1e-12);
  EXPECT_NEAR(sol.s[table[1].pole].real(), -30.0 / 5.0, 1e-12);
}

TEST(Poles, FreeDofWithoutDamperIsDefectiveAndSaysSo) {
  const ModalSolution sol = ComputePoles(testing::StartMbk(Oscillator(5.0, 0.0, 0.0)));
  EXPECT_EQ(sol.status, ModalStatus::kDefective);
  EXPECT_NE(sol.message.find("direct solution"), std::string::npos);
}

TEST(Poles, CriticallyDampedJointIsHandled) {
  const double m = 2.0, k = 8.0e4, b = 2 * std::sqrt(k * m);
  const ModalSolution sol = ComputePoles(testing::StartMbk(Oscillator(m, b, k)));
  // A double real pole -w0 with one eigenvector: defective, reported, never wrong numbers.
  if (!sol.ok()) {
    EXPECT_EQ(sol.status, ModalStatus::kDefective);
  } else {
    for (int j = 0; j < sol.num_poles(); ++j) EXPECT_NEAR(sol.s[j].real(), -std::sqrt(k / m), 1e-4 * std::sqrt(k / m));
  }
}

TEST(Poles, TwoModesAtTheSameFrequency) {
  // A symmetric body on two equal orthogonal translations: two modes at exactly one frequency.
  const ChainModel model = testing::ParseOk(R"({"format": "identify-model/1", "name": "twin",
    "gravity": {"g": 9.81, "include_stiffness": false}, "measurement_point": "P",
    "points": [{"name": "P", "body": "m", "position": [0, 0, 0]}],
    "bodies": [{"name": "m", "carried_by": "ground", "mass": 4, "cog": [0, 0, 0], "inertia": {"xx": 1, "yy": 1, "zz": 1}}],
    "dofs": [
      {"name": "x", "kind": "translation", "axis": [1, 0, 0], "moves": "m", "stiffness": {"value": 4e6}, "damping": {"value": 80}},
      {"name": "y", "kind": "translation", "axis": [0, 1, 0], "moves": "m", "stiffness": {"value": 4e6}, "damping": {"value": 80}}]})");
  const Mbk mbk = testing::StartMbk(model);
  const ModalSolution sol = ComputePoles(mbk);
  ASSERT_TRUE(sol.ok()) << sol.message;
  const auto table = ModalTable(sol);
  ASSERT_EQ(table.size(), 2u);
  EXPECT_NEAR(table[0].f_hz, table[1].f_hz, 1e-9);
  for (int j = 0; j < sol.num_poles(); ++j) EXPECT_LT(BackwardError(mbk, sol, j), 1e-12);
}

TEST(Poles, HysteretricJointGivesAStableModeWithDampingHalfTheLossFactor) {
  ChainModel model = Oscillator(2.0, 0.0, 8.0e4);
  model.dofs[0].damping_model = DampingModel::kHysteretic;
  model.dofs[0].loss_factor = {0.1, 0.1, 0.1, true};
  model.dofs[0].damping = {0, 0, 0, true};
  const ModalSolution sol = ComputePoles(testing::StartMbk(model));
  ASSERT_TRUE(sol.ok()) << sol.message;
  ASSERT_FALSE(sol.modes.empty());
  // s^2 = -w0^2 (1 + i eta): s = i w0 sqrt(1 + i eta).
  const std::complex<double> expected =
      std::complex<double>(0, std::sqrt(8.0e4 / 2.0)) * std::sqrt(std::complex<double>(1.0, 0.1));
  EXPECT_NEAR(std::abs(sol.s[sol.modes[0]] - expected), 0.0, 1e-10 * std::abs(expected));
}

// The oscillator with a causal hysteretic spring in place of spring and damper.
constexpr double kCausalM = 2.0, kCausalK = 8.0e4, kCausalEta = 0.15, kCausalRefHz = 10.0;
ChainModel CausalOscillator() {
  ChainModel model = Oscillator(kCausalM, 0.0, kCausalK);
  model.dofs[0].damping_model = DampingModel::kHysteretic;
  model.dofs[0].loss_factor = {kCausalEta, kCausalEta, kCausalEta, true};
  model.dofs[0].damping = {0, 0, 0, true};
  model.dofs[0].reference_hz = kCausalRefHz;
  return model;
}

// The causal (constant-Q) joint m s^2 + k (1 + i eta) (s / i w_ref)^alpha = 0, alpha = 2/pi
// atan eta: with s = i W, W^(2 - alpha) = (k / m) (1 + i eta) w_ref^-alpha, and the residue
// 1 / Z'(s) = 1 / (2 m s + alpha K(s) / s) = 1 / ((2 - alpha) m s), as K(s) = -m s^2 there.
TEST(Poles, CausalHystereticJointHasTheConstantQPoleAndResidue) {
  const double m = kCausalM, k = kCausalK, eta = kCausalEta, f_ref = kCausalRefHz;
  const Mbk mbk = testing::StartMbk(CausalOscillator());
  ASSERT_TRUE(mbk.frequency_dependent());
  const ModalSolution sol = ComputePoles(mbk);
  ASSERT_TRUE(sol.ok()) << sol.message;
  ASSERT_TRUE(sol.frequency_dependent);
  const double alpha = 2.0 / std::numbers::pi * std::atan(eta);
  const std::complex<double> W = std::pow(
      k / m * std::complex<double>(1.0, eta) * std::pow(2 * std::numbers::pi * f_ref, -alpha), 1.0 / (2.0 - alpha));
  const std::complex<double> expected = std::complex<double>(0, 1) * W;
  const std::complex<double> s = sol.s[sol.modes[0]];
  EXPECT_LT(std::abs(s - expected), 1e-11 * std::abs(expected)) << s << " " << expected;
  // k is the storage stiffness at 10 Hz; the mode is near 32 Hz, where the joint is stiffer.
  EXPECT_GT(std::abs(s), std::sqrt(k / m));
  EXPECT_NEAR(std::abs(Residue(sol, sol.modes[0])(0, 0) - 1.0 / ((2.0 - alpha) * m * s)), 0.0, 1e-10 / std::abs(m * s));
  EXPECT_LT(BackwardError(mbk, sol, sol.modes[0]), 1e-13);
}

// The receptance of the same oscillator, 1 / (-m w^2 + k (1 + i eta) (w / w_ref)^alpha) for
// w > 0: the loss factor is eta at every line, and the storage stiffness is k at w_ref.
TEST(Poles, CausalHystereticReceptanceIsTheConstantQClosedForm) {
  const double m = kCausalM, k = kCausalK, eta = kCausalEta, f_ref = kCausalRefHz;
  const Mbk mbk = testing::StartMbk(CausalOscillator());
  const Eigen::VectorXd w = AngularFrequencies(Eigen::VectorXd::LinSpaced(400, 1.0, 200.0));
  const ReceptanceMatrix H = ObservedReceptance(mbk, ComputePoles(mbk), w);
  const double alpha = 2.0 / std::numbers::pi * std::atan(eta);
  for (Eigen::Index l = 0; l < w.size(); ++l) {
    const std::complex<double> Kw =
        k * std::complex<double>(1.0, eta) * std::pow(w[l] / (2 * std::numbers::pi * f_ref), alpha);
    const std::complex<double> expected = 1.0 / (-m * w[l] * w[l] + Kw);
    EXPECT_LT(std::abs(H(l, 0) - expected), 1e-12 * std::abs(expected)) << "line " << l;
  }
}

}  // namespace
}  // namespace identify
