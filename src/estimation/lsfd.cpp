#include "identify/estimation/lsfd.hpp"

#include <complex>
#include <vector>
#include "identify/common/dense_decompositions.hpp"

namespace identify {

using cd = std::complex<double>;

namespace {

// Keeps a zero column's (or zero diagonal's) scale finite.
constexpr double kScaleFloor = 1e-300;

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

// Channel c's weighted real problem, A = [w Re B; w Im B] and y = [w Re H_c; w Im H_c], into
// buffers sized once for every channel (at fine line spacings a fresh pair per channel costs more
// in page faults than the fit).
void WeightedProblem(const FrfMatrix& H, const Eigen::MatrixXcd& B, int c, Eigen::MatrixXd* A, Eigen::VectorXd* y) {
  const int L = H.num_lines();
  const Eigen::VectorXd& w = H.weight[static_cast<size_t>(c)];
  A->topRows(L) = w.asDiagonal() * B.real();
  A->bottomRows(L) = w.asDiagonal() * B.imag();
  y->head(L) = w.cwiseProduct(H.H[static_cast<size_t>(c)].real());
  y->tail(L) = w.cwiseProduct(H.H[static_cast<size_t>(c)].imag());
}

// Row c of MisfitWithoutEachPole from channel c's weighted problem, by the normal equations of the
// full fit: G = A^T A, b = A^T y.
void MisfitsOfChannel(const Eigen::MatrixXd& A, const Eigen::VectorXd& y, int P, int c, Eigen::MatrixXd* out) {
  const auto cols = static_cast<int>(A.cols());
  const Eigen::MatrixXd G = A.transpose() * A;
  const Eigen::VectorXd b = A.transpose() * y;
  const double yy = y.squaredNorm();
  const Eigen::VectorXd d = G.diagonal().cwiseMax(kScaleFloor).cwiseSqrt().cwiseInverse();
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
    (*out)(c, j) = std::max(0.0, yy - bk.dot(x));  // min ||y - A x||^2 = y^T y - b^T G^-1 b
  }
}

// Channel c of the fit from its weighted problem: Householder QR of A with unit columns.
void FitChannel(const Eigen::MatrixXd& A, const Eigen::VectorXd& y, bool lower_residual, bool upper_residual, int c,
                Eigen::HouseholderQR<Eigen::MatrixXd>* qr, Eigen::VectorXd* model, ResidueFit* fit) {
  const auto P = static_cast<int>(fit->residues.cols());
  // Column scaling: residues and residual terms differ by orders of magnitude.
  const Eigen::VectorXd scale = A.colwise().norm().transpose().cwiseMax(kScaleFloor).cwiseInverse();
  qr->compute(A * scale.asDiagonal());
  const Eigen::VectorXd x = scale.cwiseProduct(qr->solve(y));
  for (int j = 0; j < P; ++j) fit->residues(c, j) = cd(x[2 * j], x[2 * j + 1]);
  int col = 2 * P;
  if (upper_residual) fit->upper[c] = x[col++];
  if (lower_residual) fit->lower[c] = x[col++];
  model->noalias() = A * x;
  fit->weighted_rss[c] = (*model - y).squaredNorm();
}

}  // namespace

Eigen::MatrixXd MisfitWithoutEachPole(const FrfMatrix& H, const Eigen::VectorXcd& poles, bool lower_residual,
                                      bool upper_residual) {
  const int L = H.num_lines();
  const int P = static_cast<int>(poles.size());
  const Eigen::MatrixXcd B = Basis(H, poles, lower_residual, upper_residual);
  Eigen::MatrixXd out(H.num_channels(), P);
  Eigen::MatrixXd A(2 * L, B.cols());
  Eigen::VectorXd y(2 * L);
  for (int c = 0; c < H.num_channels(); ++c) {
    WeightedProblem(H, B, c, &A, &y);
    MisfitsOfChannel(A, y, P, c, &out);
  }
  return out;
}

ResidueFit FitResidues(const FrfMatrix& H, const Eigen::VectorXcd& poles, bool lower_residual, bool upper_residual,
                       Eigen::MatrixXd* misfit_without_each_pole) {
  const int L = H.num_lines();
  const int P = static_cast<int>(poles.size());
  const int C = H.num_channels();
  ResidueFit fit;
  fit.residues = Eigen::MatrixXcd::Zero(C, P);
  fit.upper = Eigen::VectorXd::Zero(C);
  fit.lower = Eigen::VectorXd::Zero(C);
  fit.weighted_rss = Eigen::VectorXd::Zero(C);
  if (misfit_without_each_pole) misfit_without_each_pole->resize(C, P);
  // The unweighted basis: the weights differ per channel.
  const Eigen::MatrixXcd B = Basis(H, poles, lower_residual, upper_residual);
  Eigen::MatrixXd A(2 * L, B.cols());
  Eigen::VectorXd y(2 * L), model(2 * L);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(2 * L, B.cols());
  for (int c = 0; c < C; ++c) {
    WeightedProblem(H, B, c, &A, &y);
    FitChannel(A, y, lower_residual, upper_residual, c, &qr, &model, &fit);
    if (misfit_without_each_pole) MisfitsOfChannel(A, y, P, c, misfit_without_each_pole);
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
