#include "identify/dynamics/mbk.hpp"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "identify/model/kinematics.hpp"
#include "reference/droop_rein_spec.hpp"
#include "reference/two_dof_pendulum.hpp"
#include "support/synthetic_chain.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using reference::DroopReinSpec;
using reference::EqualToPrintedDigits;

TEST(Mbk, MassMatrixEqualsTheSpecTableToThePrintedDigits) {
  const Eigen::MatrixXd M = MassMatrix(testing::DroopRein());
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c)
      EXPECT_TRUE(EqualToPrintedDigits(M(r, c), DroopReinSpec::kM[r][c]))
          << "M(" << r << "," << c << ") = " << M(r, c) << ", spec " << DroopReinSpec::kM[r][c];
}

TEST(Mbk, GravityStiffnessEqualsTheSpecTableToThePrintedDigits) {
  const Eigen::MatrixXd Kp = GravityStiffness(testing::DroopRein());
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c)
      EXPECT_TRUE(EqualToPrintedDigits(Kp(r, c), DroopReinSpec::kKp[r][c]))
          << "Kp(" << r << "," << c << ") = " << Kp(r, c) << ", spec " << DroopReinSpec::kKp[r][c];
}

// Kp is the Hessian of the exact gravitational potential: second derivatives by central
// differences of its gradient, which automatic differentiation gives exactly.
TEST(Mbk, GravityStiffnessIsTheHessianOfTheExactPotential) {
  for (const ChainModel& m : {testing::DroopRein(), testing::MakeSerialChain(8)}) {
    const int n = m.num_dofs();
    using Jet = ceres::Jet<double, 8>;
    auto gradient = [&](const Eigen::VectorXd& x) {
      Eigen::Matrix<Jet, Eigen::Dynamic, 1> X(n);
      for (int i = 0; i < n; ++i) X[i] = Jet(x[i], i);
      const Jet V = GravityPotential<Jet>(m, X);
      return Eigen::VectorXd(V.v.head(n));
    };
    const Eigen::MatrixXd Kp = GravityStiffness(m);
    const double h = 1e-5;
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
      e[j] = h;
      const Eigen::VectorXd column = (gradient(e) - gradient(-e)) / (2 * h);
      for (int i = 0; i < n; ++i)
        EXPECT_NEAR(column[i], Kp(i, j), 1e-6 * Kp.cwiseAbs().maxCoeff()) << m.name << " (" << i << "," << j << ")";
    }
  }
}

TEST(Mbk, TwoDofPendulumWorkedByHand) {
  const reference::TwoDofPendulum ref{10.0, 4.0, 1.5, 0.8, 1e5, 5e4, 20, 10, 9.81};
  const ChainModel m = testing::ParseOk(R"({"format": "identify-model/1", "name": "pendulum",
    "gravity": {"g": 9.81, "include_stiffness": true}, "measurement_point": "top",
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
  EXPECT_NEAR(mbk.M(0, 0), ref.M11(), 1e-12 * ref.M11());
  EXPECT_NEAR(mbk.M(0, 1), ref.M12(), 1e-12 * ref.M11());
  EXPECT_NEAR(mbk.M(1, 1), ref.M22(), 1e-12 * ref.M11());
  EXPECT_NEAR(mbk.Kp(0, 0), ref.Kp11(), 1e-12 * std::abs(ref.Kp11()));
  EXPECT_NEAR(mbk.Kp(0, 1), ref.Kp12(), 1e-12 * std::abs(ref.Kp11()));
  EXPECT_NEAR(mbk.Kp(1, 1), ref.Kp22(), 1e-12 * std::abs(ref.Kp11()));
  EXPECT_NEAR(mbk.K(0, 0), 1e5 + ref.Kp11(), 1e-6);  // included
  EXPECT_NEAR(mbk.G(0, 0), 2.3, 1e-15);
  EXPECT_NEAR(mbk.G(0, 1), 0.8, 1e-15);
  EXPECT_EQ(mbk.G.bottomRows(2).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Mbk, TranslationAndRotationHessianTerms) {
  // A translation along x inside a rotation about y: d2r/dq_rot dq_trans = e_y x e_x = -e_z.
  const ChainModel m = testing::ParseOk(R"({"format": "identify-model/1", "name": "slide",
    "gravity": {"g": 9.81, "include_stiffness": true}, "measurement_point": "P",
    "points": [{"name": "P", "body": "b", "position": [0, 0, 1]}],
    "bodies": [{"name": "b", "carried_by": "ground", "mass": 3, "cog": [0.5, 0, 1], "inertia": {"xx": 1, "yy": 1, "zz": 1}}],
    "dofs": [
      {"name": "r", "kind": "rotation", "axis": [0, 1, 0], "pivot": [0, 0, 0], "moves": "b",
       "stiffness": {"value": 1e5}, "damping": {"value": 1}},
      {"name": "t", "kind": "translation", "axis": [1, 0, 0], "moves": "b",
       "stiffness": {"value": 1e5}, "damping": {"value": 1}}]})");
  const Eigen::MatrixXd Kp = GravityStiffness(m);
  // V = m g z; d2z/dr dt = e_z . (e_y x e_x) = -1.
  EXPECT_NEAR(Kp(0, 1), -3 * 9.81, 1e-12);
  EXPECT_NEAR(Kp(1, 1), 0.0, 1e-15);
  // d2z/dr2 = e_z . (e_y x (e_y x (0.5, 0, 1))) = -1.
  EXPECT_NEAR(Kp(0, 0), -3 * 9.81, 1e-12);
}

TEST(Mbk, AssemblesStiffnessDampingAndCoupling) {
  ChainModel m = testing::DroopRein();
  m.couplings.push_back({1, 2, {0.3, -0.9, 0.9, false}});
  const auto params = ListParameters(m);
  Eigen::VectorXd v = StartValues(params);
  const Mbk mbk = AssembleMbk(m, params, v);
  EXPECT_EQ(mbk.K(0, 0), 2.4e11);
  EXPECT_EQ(mbk.B(4, 4), 1.6e5);
  EXPECT_NEAR(mbk.K(1, 2), 0.3 * std::sqrt(1.2e10 * 2.9e8), 1e-3);
  EXPECT_EQ(mbk.K(1, 2), mbk.K(2, 1));
  EXPECT_TRUE(CheckMbk(m, mbk).empty());
}

TEST(Mbk, CheckNamesTheDofThatMovesNoMass) {
  const ChainModel m = testing::ParseOk(R"({"format": "identify-model/1", "name": "massless",
    "gravity": {"g": 9.81, "include_stiffness": false}, "measurement_point": "P",
    "points": [{"name": "P", "body": "b", "position": [0, 0, 1]}],
    "bodies": [{"name": "b", "carried_by": "ground", "mass": 3, "cog": [0, 0, 0], "inertia": {"xx": 0, "yy": 0, "zz": 0}}],
    "dofs": [
      {"name": "spin", "kind": "rotation", "axis": [0, 0, 1], "pivot": [0, 0, 0], "moves": "b",
       "stiffness": {"value": 1e5}, "damping": {"value": 1}}]})");
  const std::string msg = CheckMbk(m, testing::StartMbk(m));
  EXPECT_NE(msg.find("DOF 'spin' moves (almost) no mass or inertia"), std::string::npos) << msg;
}

TEST(Mbk, DerivativesOfKAndBMatchFiniteDifferences) {
  ChainModel m = testing::DroopRein();
  m.couplings.push_back({1, 2, {0.3, -0.9, 0.9, false}});
  const auto params = ListParameters(m);
  const Eigen::VectorXd v = StartValues(params);
  const auto dZ = MbkDerivatives(m, params, v);
  for (size_t p = 0; p < params.size(); ++p) {
    const double h = 1e-6 * std::max(1e-3, std::abs(v[static_cast<Eigen::Index>(p)]));
    Eigen::VectorXd vp = v, vm = v;
    vp[static_cast<Eigen::Index>(p)] += h;
    vm[static_cast<Eigen::Index>(p)] -= h;
    const Mbk a = AssembleMbk(m, params, vp), b = AssembleMbk(m, params, vm);
    const Eigen::MatrixXd dK = (a.K - b.K) / (2 * h), dB = (a.B - b.B) / (2 * h);
    EXPECT_LT((dK - dZ[p].dK).cwiseAbs().maxCoeff(), 1e-6 * (1 + dZ[p].dK.cwiseAbs().maxCoeff())) << params[p].name;
    EXPECT_LT((dB - dZ[p].dB).cwiseAbs().maxCoeff(), 1e-6) << params[p].name;
  }
}

// The turn of a slide's direction moves M, the gravity stiffness Kp (a rotation before it turns
// the slide's direction in the gravity field) and the tip map G: each as its central difference.
TEST(Mbk, DerivativesByTheTurnOfASlideMatchFiniteDifferences) {
  ChainModel m = testing::DroopReinLeaningSlide();
  m.gravity.include_stiffness = true;
  const auto params = ListParameters(m);
  const int p = FindParameter(params, "turn_slide");
  ASSERT_GE(p, 0);
  const Eigen::VectorXd v = StartValues(params);
  const MbkDerivative d = MbkDerivatives(m, params, v)[static_cast<size_t>(p)];
  const double h = 1e-6;
  Eigen::VectorXd vp = v, vm = v;
  vp[p] += h;
  vm[p] -= h;
  const Mbk a = AssembleMbk(m, params, vp), b = AssembleMbk(m, params, vm);
  const Eigen::MatrixXd dM = (a.M - b.M) / (2 * h), dK = (a.K - b.K) / (2 * h), dG = (a.G - b.G) / (2 * h);
  ASSERT_GT(dM.cwiseAbs().maxCoeff(), 1.0);  // the turn moves something to check
  ASSERT_GT(dK.cwiseAbs().maxCoeff(), 1.0);
  ASSERT_EQ(d.dG.rows(), 3);
  EXPECT_LT((dM - d.dM).cwiseAbs().maxCoeff(), 1e-6 * dM.cwiseAbs().maxCoeff());
  EXPECT_LT((dK - d.dK).cwiseAbs().maxCoeff(), 1e-6 * dK.cwiseAbs().maxCoeff());
  EXPECT_LT((dG - d.dG).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_GT(dG.col(m.FindDof("slide")).norm(), 0.1);
}

}  // namespace
}  // namespace identify
