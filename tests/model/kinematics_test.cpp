#include "identify/model/kinematics.hpp"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "reference/droop_rein_spec.hpp"
#include "support/synthetic_chain.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

TEST(Kinematics, TipMapEqualsThePapersClosedForm) {
  const ChainModel m = testing::DroopRein();
  const Eigen::MatrixXd G = TipMap(m, m.measurement_point);
  const Eigen::MatrixXd G_ref = reference::DroopReinSpec::G();
  // Both are sums and products of a few metre-sized numbers: 1e-12 leaves room for rounding.
  EXPECT_LT((G - G_ref).cwiseAbs().maxCoeff(), 1e-12) << G << "\n\n" << G_ref;
}

// G is the derivative of the exact (finite-rotation) position of P: automatic differentiation
// through the same templated kinematics must give it at X = 0.
TEST(Kinematics, TipMapIsTheDerivativeOfTheExactKinematics) {
  for (const ChainModel& m : {testing::DroopRein(), testing::MakeSerialChain(7)}) {
    using Jet = ceres::Jet<double, 8>;
    const int n = m.num_dofs();
    ASSERT_LE(n, 8);
    Eigen::Matrix<Jet, Eigen::Dynamic, 1> X(n);
    for (int i = 0; i < n; ++i) X[i] = Jet(0.0, i);
    const auto p = PointPosition<Jet>(m, m.measurement_point, X);
    const Eigen::MatrixXd G = TipMap(m, m.measurement_point);
    for (int a = 0; a < 3; ++a)
      for (int i = 0; i < n; ++i) EXPECT_NEAR(p[a].v[i], G(a, i), 1e-13 * (1 + G.cwiseAbs().maxCoeff())) << m.name;
  }
}

TEST(Kinematics, BodyJacobianIsTheDerivativeOfTheExactPlacement) {
  const ChainModel m = testing::DroopRein();
  using Jet = ceres::Jet<double, 5>;
  Eigen::Matrix<Jet, Eigen::Dynamic, 1> X(5);
  for (int i = 0; i < 5; ++i) X[i] = Jet(0.0, i);
  const auto placements = BodyPlacements<Jet>(m, X);
  for (int b = 0; b < m.num_bodies(); ++b) {
    const Eigen::MatrixXd J = BodyJacobian(m, b);
    const auto& P = placements[static_cast<size_t>(b)];
    const Vector3T<Jet> cog = P * m.bodies[static_cast<size_t>(b)].cog.cast<Jet>();
    for (int i = 0; i < 5; ++i) {
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(cog[a].v[i], J(a, i), 1e-12);
      // Angular velocity: the skew part of dR/dX_i (R = I at X = 0).
      Eigen::Matrix3d dR;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) dR(r, c) = P.R(r, c).v[i];
      EXPECT_NEAR(dR(2, 1), J(3, i), 1e-14);
      EXPECT_NEAR(dR(0, 2), J(4, i), 1e-14);
      EXPECT_NEAR(dR(1, 0), J(5, i), 1e-14);
    }
  }
}

TEST(Kinematics, ExactRotationIsOrthonormal) {
  const ChainModel m = testing::DroopRein();
  Eigen::VectorXd X(5);
  X << 0.3, -0.2, 0.5, 0.1, -0.7;
  for (const auto& P : BodyPlacements<double>(m, X))
    EXPECT_LT((P.R.transpose() * P.R - Eigen::Matrix3d::Identity()).norm(), 10 * kEps);
}

// The chain order: the spindle's zeta is applied outside gamma (listed first on the same body).
TEST(Kinematics, DofsOnOneBodyComposeInListedOrder) {
  const ChainModel m = testing::DroopRein();
  Eigen::VectorXd X = Eigen::VectorXd::Zero(5);
  X[3] = 0.4;  // zeta about x at J
  X[4] = 0.3;  // gamma about y at J
  const Eigen::Vector3d J = m.point(m.FindPoint("J")).position, P = m.point(m.measurement_point).position;
  const Eigen::Vector3d expected = J + AxisAngle<double>(Eigen::Vector3d::UnitX(), 0.4) *
                                           (AxisAngle<double>(Eigen::Vector3d::UnitY(), 0.3) * (P - J));
  EXPECT_LT((PointPosition<double>(m, m.measurement_point, X) - expected).norm(), 1e-14);
}

}  // namespace
}  // namespace identify
