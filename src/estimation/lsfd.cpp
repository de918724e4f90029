#include "identify/estimation/lsfd.hpp"

#include <complex>
#include <vector>
#include "identify/common/dense_decompositions.hpp"

namespace identify {

using cd = std::complex<double>;

namespace {

// The unweighted basis, complex L x cols: columns 2j, 2j+1 for Re R_j, Im R_j, then UR, LR.
Eigen::MatrixXcd Basis(const FrfMatrix& H, const Eigen::VectorXcd& poles, bool lower_residual, bool upper_residual) {
  const int L = H.num_lines();
  const int P = static_cast<int>(poles.size());
  const int cols = 2 * P + (upper_residual ? 1 : 0) + (lower_residual ? 1 : 0);
  Eigen::MatrixXcd B(L, cols);
  const cd i(0.0, 1.0);
  for (int k = 0; k < L; ++k) {
    const cd iw(0.0, H.omega[k]);
    for (int j = 0; j < P; ++j) {
      const cd a = 1.0 / (iw - poles[j]);
      const cd b = 1.0 / (iw - std::conj(poles[j]));
      B(k, 2 * j) = a + b;
      B(k, 2 * j + 1) = i * a - i * b;
    }
    int col = 2 * P;
    if (upper_residual) B(k, col++) = 1.0;
    if (lower_residual) B(k, col++) = -1.0 / (H.omega[k] * H.omega[k]);
  }
  return B;
}

}  // namespace

Eigen::MatrixXd MisfitWithoutEachPole(const FrfMatrix& H, const Eigen::VectorXcd& poles, bool lower_residual,
                                      bool upper_residual) {
  const int L = H.num_lines();
  const int P = static_cast<int>(poles.size());
  const Eigen::MatrixXcd B = Basis(H, poles, lower_residual, upper_residual);
  const int cols = static_cast<int>(B.cols());
  Eigen::MatrixXd out(H.num_channels(), P);
  for (int c = 0; c < H.num_channels(); ++c) {
    const Eigen::VectorXd& w = H.weight[static_cast<size_t>(c)];
    // Normal equations of the real problem: G = A^T A, b = A^T y, with A = [w Re B; w Im B].
    Eigen::MatrixXd A(2 * L, cols);
    Eigen::VectorXd y(2 * L);
    A.topRows(L) = w.asDiagonal() * B.real();
    A.bottomRows(L) = w.asDiagonal() * B.imag();
    y.head(L) = w.cwiseProduct(H.H[static_cast<size_t>(c)].real());
    y.tail(L) = w.cwiseProduct(H.H[static_cast<size_t>(c)].imag());
    const Eigen::MatrixXd G = A.transpose() * A;
    const Eigen::VectorXd b = A.transpose() * y;
    const double yy = y.squaredNorm();
    const Eigen::VectorXd d = G.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd Gs = d.asDiagonal() * G * d.asDiagonal();
    const Eigen::VectorXd bs = d.cwiseProduct(b);
    for (int j = 0; j < P; ++j) {
      std::vector<int> keep;
      for (int q = 0; q < cols; ++q)
        if (q != 2 * j && q != 2 * j + 1) keep.push_back(q);
      const auto n = static_cast<Eigen::Index>(keep.size());
      Eigen::MatrixXd Gk(n, n);
      Eigen::VectorXd bk(n);
      for (Eigen::Index r = 0; r < n; ++r) {
        bk[r] = bs[keep[static_cast<size_t>(r)]];
        for (Eigen::Index q = 0; q < n; ++q) Gk(r, q) = Gs(keep[static_cast<size_t>(r)], keep[static_cast<size_t>(q)]);
      }
      const Eigen::VectorXd x = Gk.ldlt().solve(bk);
      out(c, j) = std::max(0.0, yy - bk.dot(x));  // min ||y - A x||^2 = y^T y - b^T G^-1 b
    }
  }
  return out;
}

ResidueFit FitResidues(const FrfMatrix& H, const Eigen::VectorXcd& poles, bool lower_residual, bool upper_residual) {
  const int L = H.num_lines();
  const int P = static_cast<int>(poles.size());
  const int C = H.num_channels();
  const int cols = 2 * P + (upper_residual ? 1 : 0) + (lower_residual ? 1 : 0);
  ResidueFit fit;
  fit.residues = Eigen::MatrixXcd::Zero(C, P);
  fit.upper = Eigen::VectorXd::Zero(C);
  fit.lower = Eigen::VectorXd::Zero(C);
  fit.weighted_rss = Eigen::VectorXd::Zero(C);
  // The unweighted basis: the weights differ per channel.
  const Eigen::MatrixXcd B = Basis(H, poles, lower_residual, upper_residual);
  for (int c = 0; c < C; ++c) {
    const Eigen::VectorXd& w = H.weight[static_cast<size_t>(c)];
    Eigen::MatrixXd A(2 * L, cols);
    Eigen::VectorXd y(2 * L);
    for (int k = 0; k < L; ++k) {
      A.row(k) = w[k] * B.row(k).real();
      A.row(L + k) = w[k] * B.row(k).imag();
      y[k] = w[k] * H.H[static_cast<size_t>(c)][k].real();
      y[L + k] = w[k] * H.H[static_cast<size_t>(c)][k].imag();
    }
    // Column scaling: residues and residual terms differ by orders of magnitude.
    Eigen::VectorXd scale = A.colwise().norm().transpose().cwiseMax(1e-300).cwiseInverse();
    const Eigen::MatrixXd As = A * scale.asDiagonal();
    const Eigen::VectorXd x = scale.cwiseProduct(As.householderQr().solve(y));
    for (int j = 0; j < P; ++j) fit.residues(c, j) = cd(x[2 * j], x[2 * j + 1]);
    int col = 2 * P;
    if (upper_residual) fit.upper[c] = x[col++];
    if (lower_residual) fit.lower[c] = x[col++];
    fit.weighted_rss[c] = (A * x - y).squaredNorm();
  }
  return fit;
}

Eigen::VectorXcd SynthesiseReceptance(const Eigen::VectorXcd& poles, const Eigen::VectorXcd& residues, double upper,
                                      double lower, const Eigen::VectorXd& omega) {
  Eigen::VectorXcd h(omega.size());
  for (Eigen::Index k = 0; k < omega.size(); ++k) {
    const cd iw(0.0, omega[k]);
    cd sum = upper - lower / (omega[k] * omega[k]);
    for (Eigen::Index j = 0; j < poles.size(); ++j)
      sum += residues[j] / (iw - poles[j]) + std::conj(residues[j]) / (iw - std::conj(poles[j]));
    h[k] = sum;
  }
  return h;
}

}  // namespace identify
