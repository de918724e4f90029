// The covariance of the fit variables x at an optimum, from the Jacobian of the residuals:
//   s^2 V S^-2 V^T  (J = U S V^T, s^2 the residual variance, singular values below 1e-12 of the
//   largest taken as zero),
// widened for noise correlated between neighbouring lines by a sandwich B^-1 M B^-1 whose meat M
// carries that correlation (estimated from the receptance residuals, LineCorrelation).
// Kept apart from the multistart search: the dense decompositions are its only heavy templates.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <vector>

#include "identify/fit/fit_data.hpp"

namespace identify::internal {

struct ParameterCovariance {
  Eigen::MatrixXd covariance_x;                              ///< of x, correlation of the noise included
  Eigen::VectorXd singular_values;                           ///< of J, largest first
  Eigen::MatrixXd singular_vectors;                          ///< V of J = U S V^T (columns in the same order)
  double residual_variance = 1.0;                            ///< s^2 = |r|^2 / (N - n), 1 without redundancy
  std::vector<std::complex<double>> noise_line_correlation;  ///< lags 1, 2, ... (empty: none)
};

/// J = [Jm; Jh] and r = [rm; rh]: the modal and the receptance residuals and their Jacobians.
ParameterCovariance CovarianceAtOptimum(const FitData& data, const Eigen::VectorXd& rm, const Eigen::MatrixXd& Jm,
                                        const Eigen::VectorXd& rh, const Eigen::MatrixXd& Jh);

/// True for a singular value the covariance keeps (above 1e-12 of the largest).
inline bool Determined(double singular_value, double largest) { return singular_value > 1e-12 * largest; }

}  // namespace identify::internal
