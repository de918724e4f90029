#include "estimation/real_eigenvalues.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "identify/common/dense_decompositions.hpp"

namespace identify::internal {
namespace {

using Eigen::Index;

// The reflection I - tau v v^T, v = (1, ess) of kSize entries, applied from the left to rows
// r .. r + kSize - 1 of columns c0..c1, and from the right to columns c .. c + kSize - 1 of rows
// r0..r1: Eigen's applyHouseholderOnTheLeft / OnTheRight, with the same operations in the same
// order (so the same rounding), written out per column and row instead of as the block
// expressions that spend most of their time on temporaries.
template <int kSize>
void ReflectRows(Eigen::MatrixXd* T, Index r, Index c0, Index c1, const double* ess, double tau) {
  if (tau == 0.0) return;
  for (Index j = c0; j <= c1; ++j) {
    double* x = &(*T)(r, j);
    double t = ess[0] * x[1];
    if constexpr (kSize == 3) t = t + ess[1] * x[2];
    t = t + x[0];
    x[0] = x[0] - tau * t;
    x[1] = x[1] - (tau * ess[0]) * t;
    if constexpr (kSize == 3) x[2] = x[2] - (tau * ess[1]) * t;
  }
}

template <int kSize>
void ReflectColumns(Eigen::MatrixXd* T, Index c, Index r0, Index r1, const double* ess, double tau) {
  if (tau == 0.0) return;
  double* x0 = &(*T)(0, c);
  double* x1 = &(*T)(0, c + 1);
  double* x2 = kSize == 3 ? &(*T)(0, c + 2) : nullptr;
  for (Index i = r0; i <= r1; ++i) {
    double t = x1[i] * ess[0];
    if constexpr (kSize == 3) t = t + x2[i] * ess[1];
    t = t + x0[i];
    x0[i] = x0[i] - tau * t;
    const double tau_t = tau * t;
    x1[i] = x1[i] - tau_t * ess[0];
    if constexpr (kSize == 3) x2[i] = x2[i] - tau_t * ess[1];
  }
}

// Eigen's RealSchur iterations (the same operations on the same entries, in the same order) on
// the Hessenberg matrix T, but for the columns right of the active window il..iu: the rows below
// iu have converged, and those columns, which the Schur form carries along, are never read again.
// The rows above il are transformed as in Eigen: a subdiagonal entry that splits T is not set to
// zero, and after an exceptional shift it may count again, joining those rows to the window.
class WindowedSchur {
 public:
  // Eigen's: each eigenvalue gets this many iterations on average before the iterations give up;
  // the exceptional shifts come after this many iterations on one eigenvalue (Wilkinson's ad hoc
  // shift of diagonal and product 0.75 s and -0.4375 s^2, then MATLAB's, with all three 0.964).
  static constexpr Index kMaxIterationsPerRow = 40;
  static constexpr Index kWilkinsonShiftAt = 10, kMatlabShiftAt = 30;
  static constexpr double kWilkinsonDiagonal = 0.75, kWilkinsonProduct = -0.4375, kMatlabShift = 0.964;

  explicit WindowedSchur(Eigen::MatrixXd T) : T_(std::move(T)) {}

  // Reduces T to quasi-triangular form on its diagonal blocks; false if it did not converge.
  bool Run();
  const Eigen::MatrixXd& T() const { return T_; }

 private:
  double NormOfHessenberg() const;
  Index FindSmallSubdiagonalEntry(Index iu, double consider_as_zero) const;
  void SplitOffTwoRows(Index iu, double exshift);
  void ComputeShift(Index iu, Index iter, double* exshift, Eigen::Vector3d* shift);
  Index InitFrancisQRStep(Index il, Index iu, const Eigen::Vector3d& shift, Eigen::Vector3d* first) const;
  void PerformFrancisQRStep(Index il, Index im, Index iu, const Eigen::Vector3d& first);

  Eigen::MatrixXd T_;
};

bool WindowedSchur::Run() {
  const Index max_iterations = kMaxIterationsPerRow * T_.rows();
  Index iu = T_.cols() - 1;
  Index iter = 0, total_iter = 0;
  double exshift = 0.0;  // sum of the exceptional shifts
  const double norm = NormOfHessenberg();
  // Subdiagonal entries below this count as zero (eps^2: small eigenvalues keep their precision).
  const double consider_as_zero =
      std::max(norm * std::numeric_limits<double>::epsilon() * std::numeric_limits<double>::epsilon(),
               std::numeric_limits<double>::min());
  if (norm == 0.0) return true;
  while (iu >= 0) {
    const Index il = FindSmallSubdiagonalEntry(iu, consider_as_zero);
    if (il == iu) {  // one root
      T_(iu, iu) = T_(iu, iu) + exshift;
      if (iu > 0) T_(iu, iu - 1) = 0.0;
      iu--;
      iter = 0;
    } else if (il == iu - 1) {  // two roots
      SplitOffTwoRows(iu, exshift);
      iu -= 2;
      iter = 0;
    } else {
      Eigen::Vector3d first = Eigen::Vector3d::Zero(), shift;
      ComputeShift(iu, iter, &exshift, &shift);
      iter = iter + 1;
      total_iter = total_iter + 1;
      if (total_iter > max_iterations) return false;
      const Index im = InitFrancisQRStep(il, iu, shift, &first);
      PerformFrancisQRStep(il, im, iu, first);
    }
  }
  return true;
}

double WindowedSchur::NormOfHessenberg() const {
  const Index size = T_.cols();
  double norm = 0.0;
  for (Index j = 0; j < size; ++j) norm += T_.col(j).segment(0, std::min(size, j + 2)).cwiseAbs().sum();
  return norm;
}

Index WindowedSchur::FindSmallSubdiagonalEntry(Index iu, double consider_as_zero) const {
  Index res = iu;
  while (res > 0) {
    double s = std::abs(T_(res - 1, res - 1)) + std::abs(T_(res, res));
    s = std::max(s * std::numeric_limits<double>::epsilon(), consider_as_zero);
    if (std::abs(T_(res, res - 1)) <= s) break;
    res--;
  }
  return res;
}

// Rows iu - 1 and iu decouple (for good: the subdiagonal entries around them are set to zero): a
// pair of real eigenvalues is split by a rotation of the 2 x 2 block, the only entries read again.
void WindowedSchur::SplitOffTwoRows(Index iu, double exshift) {
  const double p = 0.5 * (T_(iu - 1, iu - 1) - T_(iu, iu));
  const double q = p * p + T_(iu, iu - 1) * T_(iu - 1, iu);  // the discriminant / 4
  T_(iu, iu) += exshift;
  T_(iu - 1, iu - 1) += exshift;
  if (q >= 0.0) {
    const double z = std::sqrt(std::abs(q));
    Eigen::JacobiRotation<double> rot;
    rot.makeGivens(p >= 0.0 ? p + z : p - z, T_(iu, iu - 1));
    T_.middleCols(iu - 1, 2).applyOnTheLeft(iu - 1, iu, rot.adjoint());
    T_.middleRows(iu - 1, 2).applyOnTheRight(iu - 1, iu, rot);
    T_(iu, iu - 1) = 0.0;
  }
  if (iu > 1) T_(iu - 1, iu - 2) = 0.0;
}

// The shift (its two diagonal entries and the product of the off-diagonal ones), with the
// exceptional shifts after kWilkinsonShiftAt and kMatlabShiftAt iterations.
void WindowedSchur::ComputeShift(Index iu, Index iter, double* exshift, Eigen::Vector3d* shift) {
  Eigen::Vector3d& info = *shift;
  info(0) = T_(iu, iu);
  info(1) = T_(iu - 1, iu - 1);
  info(2) = T_(iu, iu - 1) * T_(iu - 1, iu);
  if (iter == kWilkinsonShiftAt) {
    *exshift += info(0);
    for (Index i = 0; i <= iu; ++i) T_(i, i) -= info(0);
    const double s = std::abs(T_(iu, iu - 1)) + std::abs(T_(iu - 1, iu - 2));
    info(0) = kWilkinsonDiagonal * s;
    info(1) = kWilkinsonDiagonal * s;
    info(2) = kWilkinsonProduct * s * s;
  }
  if (iter == kMatlabShiftAt) {
    double s = (info(1) - info(0)) / 2.0;
    s = s * s + info(2);
    if (s > 0.0) {
      s = std::sqrt(s);
      if (info(1) < info(0)) s = -s;
      s = s + (info(1) - info(0)) / 2.0;
      s = info(0) - info(2) / s;
      *exshift += s;
      for (Index i = 0; i <= iu; ++i) T_(i, i) -= s;
      info.setConstant(kMatlabShift);
    }
  }
}

// The row im where the Francis step starts, and its first Householder vector.
Index WindowedSchur::InitFrancisQRStep(Index il, Index iu, const Eigen::Vector3d& shift, Eigen::Vector3d* first) const {
  Eigen::Vector3d& v = *first;
  Index im = iu - 2;
  for (; im >= il; --im) {
    const double Tmm = T_(im, im);
    const double r = shift(0) - Tmm;
    const double s = shift(1) - Tmm;
    v(0) = (r * s - shift(2)) / T_(im + 1, im) + T_(im, im + 1);
    v(1) = T_(im + 1, im + 1) - Tmm - r - s;
    v(2) = T_(im + 2, im + 1);
    if (im == il) break;
    const double lhs = T_(im, im - 1) * (std::abs(v(1)) + std::abs(v(2)));
    const double rhs = v(0) * (std::abs(T_(im - 1, im - 1)) + std::abs(Tmm) + std::abs(T_(im + 1, im + 1)));
    if (std::abs(lhs) < std::numeric_limits<double>::epsilon() * rhs) break;
  }
  return im;
}

// The Francis double-shift step on rows il..iu and columns im..iu: the bulge chased down by 3 x 3
// Householder reflections, then a 2 x 2 one (from the right on every row above too, as Eigen).
void WindowedSchur::PerformFrancisQRStep(Index il, Index im, Index iu, const Eigen::Vector3d& first) {
  for (Index k = im; k <= iu - 2; ++k) {
    const bool first_iteration = k == im;
    const Eigen::Vector3d v = first_iteration ? first : Eigen::Vector3d(T_.block<3, 1>(k, k - 1));
    double tau, beta;
    Eigen::Matrix<double, 2, 1> ess;
    v.makeHouseholder(ess, tau, beta);
    if (beta != 0.0) {
      if (first_iteration && k > il)
        T_(k, k - 1) = -T_(k, k - 1);
      else if (!first_iteration)
        T_(k, k - 1) = beta;
      ReflectRows<3>(&T_, k, k, iu, ess.data(), tau);
      ReflectColumns<3>(&T_, k, 0, std::min(iu, k + 3), ess.data(), tau);
    }
  }
  const Eigen::Matrix<double, 2, 1> v = T_.block<2, 1>(iu - 1, iu - 2);
  double tau, beta;
  Eigen::Matrix<double, 1, 1> ess;
  v.makeHouseholder(ess, tau, beta);
  if (beta != 0.0) {
    T_(iu - 1, iu - 2) = beta;
    ReflectRows<2>(&T_, iu - 1, iu - 1, iu, ess.data(), tau);
    ReflectColumns<2>(&T_, iu - 1, 0, iu, ess.data(), tau);
  }
  // The rounding left below the subdiagonal.
  for (Index i = im + 2; i <= iu; ++i) {
    T_(i, i - 2) = 0.0;
    if (i > im + 2) T_(i, i - 3) = 0.0;
  }
}

// The eigenvalues of the quasi-triangular T (1 x 1 and 2 x 2 diagonal blocks), scaled by `scale`;
// false if one is not finite.
bool EigenvaluesOfBlocks(const Eigen::MatrixXd& T, double scale, Eigen::VectorXcd* eigenvalues) {
  const Index n = T.cols();
  eigenvalues->resize(n);
  auto t = [&](Index r, Index c) { return T(r, c) * scale; };
  for (Index i = 0; i < n;) {
    if (i == n - 1 || t(i + 1, i) == 0.0) {
      (*eigenvalues)[i] = t(i, i);
      if (!std::isfinite(t(i, i))) return false;
      ++i;
      continue;
    }
    // z = sqrt(|p^2 + T(i+1, i) T(i, i+1)|) without overflow.
    const double p = 0.5 * (t(i, i) - t(i + 1, i + 1));
    double t0 = t(i + 1, i), t1 = t(i, i + 1);
    const double maxval = std::max(std::abs(p), std::max(std::abs(t0), std::abs(t1)));
    t0 /= maxval;
    t1 /= maxval;
    const double p0 = p / maxval;
    const double z = maxval * std::sqrt(std::abs(p0 * p0 + t0 * t1));
    (*eigenvalues)[i] = std::complex<double>(t(i + 1, i + 1) + p, z);
    (*eigenvalues)[i + 1] = std::complex<double>(t(i + 1, i + 1) + p, -z);
    if (!std::isfinite(z) || !std::isfinite(t(i + 1, i + 1) + p)) return false;
    i += 2;
  }
  return true;
}

}  // namespace

bool RealEigenvalues(const Eigen::MatrixXd& A, Eigen::VectorXcd* eigenvalues) {
  eigenvalues->resize(0);
  const double scale = A.cwiseAbs().maxCoeff();
  if (scale < std::numeric_limits<double>::min()) {  // zero to working precision
    eigenvalues->setZero(A.cols());
    return true;
  }
  const Eigen::MatrixXd scaled = A / scale;
  Eigen::HessenbergDecomposition<Eigen::MatrixXd> hessenberg(scaled);
  WindowedSchur schur{Eigen::MatrixXd(hessenberg.matrixH())};
  if (!schur.Run() || !EigenvaluesOfBlocks(schur.T(), scale, eigenvalues)) {
    eigenvalues->resize(0);
    return false;
  }
  return true;
}

}  // namespace identify::internal
