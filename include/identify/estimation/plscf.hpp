// Poly-reference least-squares complex-frequency estimator (pLSCF, "PolyMAX"; Guillaume et al.,
// IMAC 2003; Peeters et al., Shock and Vibration 11, 2004).
//
// Right matrix-fraction model in the z-domain, per output o (row of the FRF matrix, 1 x m):
//   H_o(w) = N_o(w) D(w)^-1,  N_o = sum_r Omega_r(w) beta_or,  D = sum_r Omega_r(w) alpha_r,
//   Omega_r(w) = exp(i w dt r),  dt = pi / w_max,  r = 0..n,
// with real coefficients (the normal equations keep their real part, as if the conjugate data at
// -w were included). The numerators are eliminated from the normal equations (the reduced normal
// equations, per reference column j: M_j = sum_o T_oj - S_oj^T R_oj^-1 S_oj), alpha_n = I fixes
// the scale, and the poles are the eigenvalues z_p of the block companion matrix of alpha^T,
// s_p = ln(z_p) / dt; the eigenvectors' first block is the modal participation vector.
// Each element H_oj of the matrix has its own weight (FrfMatrix::weight), so that coherence
// weights per channel are kept; the R, S, T blocks are Toeplitz in the order and are computed from
// 2n+1 sums over the lines, once for the highest order, whose leading blocks are those of the
// lower orders.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <functional>
#include <vector>

#include "identify/estimation/frf_matrix.hpp"

namespace identify {

/// The poles of one model order.
struct PlscfOrder {
  int order = 0;                   ///< n, the degree of the denominator polynomial matrix
  Eigen::VectorXcd s;              ///< the poles with Im s > 0 [rad/s], by increasing Im s
  Eigen::MatrixXcd participation;  ///< m x s.size(): participation vectors (unit norm)
};

/// Runs the estimator for every order 1..max_order on `H`, the orders on `threads` threads (0:
/// every core; the poles do not depend on it). An order whose normal equations are singular is
/// returned with no poles. `after_order`, if set, is called once per order, in the calling thread.
std::vector<PlscfOrder> EstimatePolesPlscf(const FrfMatrix& H, int max_order,
                                           const std::function<void()>& after_order = {}, int threads = 1);

/// The sampling time dt = pi / w_max of the z-domain basis used for `H` [s].
double PlscfSamplingTime(const FrfMatrix& H);

}  // namespace identify
