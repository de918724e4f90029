#include "estimation/real_eigenvalues.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "identify/common/dense_decompositions.hpp"

namespace identify {
namespace {

// Eigen's eigenvalues of A, or an empty vector if its solver fails.
Eigen::VectorXcd EigenSolverEigenvalues(const Eigen::MatrixXd& A) {
  const Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  return es.info() == Eigen::Success ? Eigen::VectorXcd(es.eigenvalues()) : Eigen::VectorXcd();
}

// The same values in the same order: bit for bit where Eigen's kernels do not fuse multiplications
// and additions (the portable build), else to rounding (Eigen's vectorised products then round
// once where the plain loops round twice).
#ifdef EIGEN_VECTORIZE_FMA
constexpr double kTolerance = 1e-9;  // relative to the largest |eigenvalue|
#else
constexpr double kTolerance = 0.0;
#endif

void ExpectSameAsEigenSolver(const Eigen::MatrixXd& A) {
  Eigen::VectorXcd values;
  ASSERT_TRUE(internal::RealEigenvalues(A, &values));
  const Eigen::VectorXcd expected = EigenSolverEigenvalues(A);
  ASSERT_EQ(values.size(), expected.size());
  const double scale = expected.size() > 0 ? expected.cwiseAbs().maxCoeff() : 0.0;
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    EXPECT_LE(std::abs(values[i].real() - expected[i].real()), kTolerance * scale) << "eigenvalue " << i;
    EXPECT_LE(std::abs(values[i].imag() - expected[i].imag()), kTolerance * scale) << "eigenvalue " << i;
  }
}

TEST(RealEigenvalues, AreThoseOfEigenSolverForGeneralMatrices) {
  std::mt19937_64 engine(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int n : {1, 2, 3, 4, 7, 16, 41, 80}) {
    Eigen::MatrixXd A(n, n);
    for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = 1e3 * uniform(engine);
    ExpectSameAsEigenSolver(A);
  }
}

TEST(RealEigenvalues, AreThoseOfEigenSolverForACompanionMatrix) {
  // The companion matrices (transposed, upper Hessenberg) of a monic polynomial of degree 8 and
  // of z^3 - 6 z^2 + 11 z - 6 = (z - 1)(z - 2)(z - 3).
  Eigen::VectorXd coefficients(9);  // of z^0 .. z^8
  coefficients << 0.3, -0.2, 0.9, -1.1, 0.4, 0.7, -0.5, 0.2, 1.0;
  const Eigen::Index n = coefficients.size() - 1;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index r = 0; r + 1 < n; ++r) C(r + 1, r) = 1.0;
  C.col(n - 1) = -coefficients.head(n);
  ExpectSameAsEigenSolver(C);
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(3, 3);
  D(1, 0) = D(2, 1) = 1.0;
  D.col(2) << 6.0, -11.0, 6.0;
  ExpectSameAsEigenSolver(D);
  Eigen::VectorXcd values;
  ASSERT_TRUE(internal::RealEigenvalues(D, &values));
  for (Eigen::Index i = 0; i < 3; ++i) EXPECT_NEAR(std::abs(values[i] - std::round(values[i].real())), 0.0, 1e-12);
}

TEST(RealEigenvalues, AreThoseOfEigenSolverWhenExceptionalShiftsJoinSplitRows) {
  // Weakly coupled cyclic blocks (eigenvalues: roots of unity, on which the standard shifts stall)
  // in Hessenberg form: T splits at the couplings, the exceptional shifts make some count again.
  std::mt19937_64 engine(1);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int trial = 0; trial < 400; ++trial) {
    const int k = 2 + trial % 5, blocks = 2 + (trial / 5) % 4, n = k * blocks;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
    for (int b = 0; b < blocks; ++b) {
      for (int r = 1; r < k; ++r) A(b * k + r, b * k + r - 1) = 1.0;
      A(b * k, b * k + k - 1) = 1.0;
      if (b > 0) A(b * k, b * k - 1) = std::pow(10.0, -14.0 - 4.0 * std::abs(uniform(engine)));
    }
    for (int i = 0; i < n; ++i)
      for (int j = i; j < n; ++j) A(i, j) += 1e-3 * uniform(engine);
    SCOPED_TRACE(trial);
    ExpectSameAsEigenSolver(A);
  }
}

TEST(RealEigenvalues, OfTheZeroMatrixAreZero) {
  Eigen::VectorXcd values;
  ASSERT_TRUE(internal::RealEigenvalues(Eigen::MatrixXd::Zero(4, 4), &values));
  EXPECT_EQ(values, Eigen::VectorXcd::Zero(4));
}

TEST(RealEigenvalues, FailLikeEigenSolverOnNotANumber) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(5, 5);
  A(2, 2) = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXcd values;
  EXPECT_FALSE(internal::RealEigenvalues(A, &values));
  EXPECT_EQ(values.size(), 0);
  EXPECT_EQ(EigenSolverEigenvalues(A).size(), 0);
}

}  // namespace
}  // namespace identify
