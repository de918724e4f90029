#include "identify/estimation/lsfd.hpp"

#include <algorithm>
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
// buffers sized once for every channel.
void WeightedProblem(const FrfMatrix& H, const Eigen::MatrixXcd& B, int c, Eigen::MatrixXd* A, Eigen::VectorXd* y) {
  const int L = H.num_lines();
  const Eigen::VectorXd& w = H.weight[static_cast<size_t>(c)];
  A->topRows(L) = w.asDiagonal() * B.real();
  A->bottomRows(L) = w.asDiagonal() * B.imag();
  y->head(L) = w.cwiseProduct(H.H[static_cast<size_t>(c)].real());
  y->tail(L) = w.cwiseProduct(H.H[static_cast<size_t>(c)].imag());
}

// The triangular factor of `A` (cols square; the rows of R in A = Q R, with zero rows below them
// if A has fewer rows than columns).
Eigen::MatrixXd TriangularFactor(const Eigen::MatrixXd& A, Eigen::HouseholderQR<Eigen::MatrixXd>* qr) {
  qr->compute(A);
  const Eigen::Index n = A.cols(), rows = std::min(A.rows(), n);
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(n, n);
  R.topRows(rows) = qr->matrixQR().topRows(rows).triangularView<Eigen::Upper>();
  return R;
}

// The triangle `R` of [A y] with pole j's two columns left out, factored again.
Eigen::MatrixXd WithoutPole(const Eigen::MatrixXd& R, int j) {
  const Eigen::Index n = R.cols(), before = 2 * j, after = n - 2 - before;
  Eigen::MatrixXd K(n, n - 2);
  K.leftCols(before) = R.leftCols(before);
  K.rightCols(after) = R.rightCols(after);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr;
  return TriangularFactor(K, &qr);
}

// min ||A x - y||^2 of a triangle R of [A y]: its last diagonal entry squared.
double MisfitOf(const Eigen::MatrixXd& R) {
  const Eigen::Index last = R.cols() - 1;
  return R(last, last) * R(last, last);
}

}  // namespace

ResidueProblem::ResidueProblem(const FrfMatrix& H, const Eigen::VectorXcd& poles, bool lower_residual,
                               bool upper_residual)
    : poles_(static_cast<int>(poles.size())), lower_(lower_residual), upper_(upper_residual) {
  const int L = H.num_lines();
  // The unweighted basis: the weights differ per channel.
  const Eigen::MatrixXcd B = Basis(H, poles, lower_residual, upper_residual);
  const auto cols = B.cols();
  Eigen::MatrixXd Ay(2 * L, cols + 1), A(2 * L, cols);  // [A y], weighted
  Eigen::VectorXd y(2 * L);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr;
  for (int c = 0; c < H.num_channels(); ++c) {
    WeightedProblem(H, B, c, &A, &y);
    // Column scaling: residues and residual terms differ by orders of magnitude.
    Channel ch;
    ch.scale = A.colwise().norm().transpose().cwiseMax(kScaleFloor).cwiseInverse();
    Ay.leftCols(cols) = A * ch.scale.asDiagonal();
    Ay.col(cols) = y;
    ch.R = TriangularFactor(Ay, &qr);
    channels_.push_back(std::move(ch));
  }
}

ResidueFit ResidueProblem::Fit() const {
  const int P = poles_;
  const auto C = static_cast<Eigen::Index>(channels_.size());
  ResidueFit fit;
  fit.residues = Eigen::MatrixXcd::Zero(C, P);
  fit.upper = Eigen::VectorXd::Zero(C);
  fit.lower = Eigen::VectorXd::Zero(C);
  fit.weighted_rss = Eigen::VectorXd::Zero(C);
  for (Eigen::Index c = 0; c < C; ++c) {
    const Channel& ch = channels_[static_cast<size_t>(c)];
    const Eigen::Index cols = ch.scale.size();
    Eigen::VectorXd x = ch.R.col(cols).head(cols);
    ch.R.topLeftCorner(cols, cols).triangularView<Eigen::Upper>().solveInPlace(x);
    x = ch.scale.cwiseProduct(x);
    for (int j = 0; j < P; ++j) fit.residues(c, j) = cd(x[2 * j], x[2 * j + 1]);
    int col = 2 * P;
    if (upper_) fit.upper[c] = x[col++];
    if (lower_) fit.lower[c] = x[col++];
    fit.weighted_rss[c] = MisfitOf(ch.R);
  }
  return fit;
}

Eigen::MatrixXd ResidueProblem::MisfitWithoutEachPole() const {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(channels_.size()), poles_);
  for (size_t c = 0; c < channels_.size(); ++c)
    for (int j = 0; j < poles_; ++j) out(static_cast<Eigen::Index>(c), j) = MisfitOf(WithoutPole(channels_[c].R, j));
  return out;
}

void ResidueProblem::RemovePole(int j) {
  for (Channel& ch : channels_) {
    ch.R = WithoutPole(ch.R, j);
    const Eigen::Index after = ch.scale.size() - 2 * j - 2;
    ch.scale.segment(2 * j, after) = ch.scale.tail(after).eval();
    ch.scale.conservativeResize(ch.scale.size() - 2);
  }
  --poles_;
}

Eigen::MatrixXd MisfitWithoutEachPole(const FrfMatrix& H, const Eigen::VectorXcd& poles, bool lower_residual,
                                      bool upper_residual) {
  return ResidueProblem(H, poles, lower_residual, upper_residual).MisfitWithoutEachPole();
}

ResidueFit FitResidues(const FrfMatrix& H, const Eigen::VectorXcd& poles, bool lower_residual, bool upper_residual,
                       Eigen::MatrixXd* misfit_without_each_pole) {
  const ResidueProblem problem(H, poles, lower_residual, upper_residual);
  if (misfit_without_each_pole) *misfit_without_each_pole = problem.MisfitWithoutEachPole();
  return problem.Fit();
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
