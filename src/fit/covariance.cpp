#include "fit/covariance.hpp"

#include <algorithm>
#include <cmath>
#include "identify/common/dense_decompositions.hpp"

#include "identify/fit/fit.hpp"

namespace identify {

std::vector<std::complex<double>> LineCorrelation(const FitData& data, const Eigen::VectorXd& r) {
  const int L = data.num_lines(), C = data.num_channels();
  std::vector<std::complex<double>> rho;
  if (L < 8 || r.size() != 2 * L * C) return rho;
  auto z = [&](int c, int l) { return std::complex<double>(r[2 * (c * L + l)], r[2 * (c * L + l) + 1]); };
  double r0 = 0;
  int n0 = 0;
  for (int c = 0; c < C; ++c)
    for (int l = 0; l < L; ++l)
      if (data.channels[static_cast<size_t>(c)].weight > 0) r0 += std::norm(z(c, l)), ++n0;
  if (!(r0 > 0)) return rho;
  // Lags while the correlation stands out of its own noise (3 standard errors, 1/sqrt(n)),
  // up to 32 lines (20 Hz at 0.625 Hz, the width of a 50 ms force window's correlation).
  const int kmax = std::min(32, L / 4);
  for (int k = 1; k <= kmax; ++k) {
    std::complex<double> sum = 0;
    int n = 0;
    for (int c = 0; c < C; ++c) {
      if (!(data.channels[static_cast<size_t>(c)].weight > 0)) continue;
      for (int l = 0; l + k < L; ++l) sum += z(c, l) * std::conj(z(c, l + k)), ++n;
    }
    const std::complex<double> value = n > 0 ? (sum / static_cast<double>(n)) / (r0 / n0) : 0.0;
    if (std::abs(value) < 3.0 / std::sqrt(std::max(1, n))) break;
    rho.push_back(value);
  }
  return rho;
}

namespace internal {

ParameterCovariance CovarianceAtOptimum(const FitData& data, const Eigen::VectorXd& rm, const Eigen::MatrixXd& Jm,
                                        const Eigen::VectorXd& rh, const Eigen::MatrixXd& Jh) {
  ParameterCovariance out;
  const int nq = static_cast<int>(Jm.cols());
  Eigen::MatrixXd J(Jm.rows() + Jh.rows(), nq);
  J << Jm, Jh;
  const int N = static_cast<int>(J.rows());
  const double s2 = N > nq ? (rm.squaredNorm() + rh.squaredNorm()) / (N - nq) : 1.0;
  out.residual_variance = s2;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinV);
  out.singular_values = svd.singularValues();
  out.singular_vectors = svd.matrixV();
  const Eigen::VectorXd& sv = out.singular_values;
  const double smax = sv.size() ? sv[0] : 0.0;
  Eigen::VectorXd inv2 = Eigen::VectorXd::Zero(sv.size());
  for (int k = 0; k < sv.size(); ++k) inv2[k] = Determined(sv[k], smax) ? 1.0 / (sv[k] * sv[k]) : 0.0;
  const Eigen::MatrixXd Binv = out.singular_vectors * inv2.asDiagonal() * out.singular_vectors.transpose();
  out.covariance_x = s2 * Binv;
  // Noise correlated between neighbouring lines (an exponential-window correction multiplies
  // the impulse response by exp(t / tau), which leaves the noise only on part of the block, and
  // a short time support is a wide correlation in frequency): the lines are fewer independent
  // measurements than they seem, and s^2 (J^T J)^-1 is too narrow by the square root of the
  // variance inflation. Its correlation is estimated from the residuals at the optimum, pooled
  // over the channels, and enters the covariance as a sandwich with that correlation (not
  // with products of scores, which sum to zero at the optimum and understate it).
  out.noise_line_correlation = LineCorrelation(data, rh);
  if (out.noise_line_correlation.empty()) return out;
  Eigen::MatrixXd meat = J.transpose() * J;  // lag 0
  const int L = data.num_lines(), C = data.num_channels();
  const int K = static_cast<int>(out.noise_line_correlation.size());
  const Eigen::Index m0 = rm.size();
  for (int c = 0; c < C; ++c)
    for (int k = 1; k <= K; ++k) {
      const std::complex<double> rho = out.noise_line_correlation[k - 1];
      for (int l = 0; l + k < L; ++l) {
        // Re( conj(Jc_l) rho Jc_{l+k}^T ), both orders (lags +k and -k).
        const Eigen::Index a = m0 + 2 * (c * L + l), b = m0 + 2 * (c * L + l + k);
        const Eigen::RowVectorXd are = J.row(a), aim = J.row(a + 1), bre = J.row(b), bim = J.row(b + 1);
        const Eigen::MatrixXd re = are.transpose() * bre + aim.transpose() * bim;
        const Eigen::MatrixXd im = are.transpose() * bim - aim.transpose() * bre;
        const Eigen::MatrixXd term = rho.real() * re - rho.imag() * im;
        meat += term + term.transpose();
      }
    }
  // The truncated correlation need not be positive definite: its negative part is noise.
  const Eigen::MatrixXd symmetric = 0.5 * (meat + meat.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(symmetric);
  meat = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() * eig.eigenvectors().transpose();
  out.covariance_x = s2 * Binv * meat * Binv;
  return out;
}

}  // namespace internal
}  // namespace identify
