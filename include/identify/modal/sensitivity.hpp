// Analytic derivatives of poles, residues and receptances with respect to the model's
// parameters, from the mode shapes (the fit's Jacobians; checked against central finite
// differences in tests/modal/sensitivity_test.cpp).
//
// With Z(s) = s^2 M + s B + K (+ i K_loss) and dZ = s^2 dM + s dB + dK (+ i dK_loss) its derivative for
// one parameter:
//   ds_j = -U_j^T dZ(s_j) U_j / a_j                                  (first-order perturbation)
//   dH(s) = -X(s)^T dZ(s) X(s),  X = Z^-1 G^T                        (dH/dp = -H dZ/dp H)
//   dU_j = sum_{k != j} c_k U_k,  c_k = -U_k^T dZ(s_j) U_j / (a_k (s_j - s_k))
// (exact: the 2n state-space modes span the state space; the component along U_j itself does
// not change the residue psi psi^T / a, so it is left out).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/modal/receptance.hpp"

namespace identify {

/// ds_j/dp for every pole j (rows) and parameter p (columns). Precondition: solution.ok().
Eigen::MatrixXcd PoleDerivatives(const Mbk& mbk, const ModalSolution& solution, const std::vector<MbkDerivative>& dZ);

/// dR_j/dp (machine frame) for pole j, one 3 x 3 per parameter. Precondition: solution.ok() and
/// pole j simple.
std::vector<Eigen::Matrix3cd> ResidueDerivatives(const Mbk& mbk, const ModalSolution& solution,
                                                 const std::vector<MbkDerivative>& dZ, int j);

/// dH/dp at complex frequencies s (machine frame, no observation): one lines x 9 per parameter.
std::vector<ReceptanceMatrix> ReceptanceDerivatives(const Mbk& mbk, const ModalSolution& solution,
                                                    const std::vector<MbkDerivative>& dZ, const Eigen::VectorXcd& s);

}  // namespace identify
