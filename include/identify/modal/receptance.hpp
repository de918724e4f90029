// The 3 x 3 receptance matrix at the measurement point P (m/N): displacement at P along a per
// unit harmonic force at P along b, exp(+i w t) (paper eq. 7):
//   H(w) = G (K - w^2 M + i w B)^-1 G^T = sum_j psi_j psi_j^T / (a_j (i w - s_j)).
// Two independent routes: modal superposition (fast, the fit's) and the direct solution.
//
// Storage: lines x 9 complex array, column 3 a + b for H_ab (a, b = 0 x, 1 y, 2 z).
#pragma once

#include <Eigen/Core>
#include <complex>

#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"

namespace identify {

using ReceptanceMatrix = Eigen::ArrayXXcd;  ///< lines x 9, column 3 a + b

inline int ReceptanceColumn(int response, int excitation) { return 3 * response + excitation; }

/// H at complex frequencies s_l (s = i w for the receptance), machine frame, by modal
/// superposition. Precondition: solution.ok().
void ModalTransfer(const ModalSolution& solution, const Eigen::VectorXcd& s, ReceptanceMatrix* H);

/// H(w) by modal superposition at angular frequencies `omega` [rad/s].
ReceptanceMatrix ModalReceptance(const ModalSolution& solution, const Eigen::VectorXd& omega);

/// H at s_l by direct solution of Z(s) = s^2 M + s B + K + i K_loss (LU per line).
ReceptanceMatrix DirectTransfer(const Mbk& mbk, const Eigen::VectorXcd& s);
ReceptanceMatrix DirectReceptance(const Mbk& mbk, const Eigen::VectorXd& omega);

/// The receptance as the test sees it: R^T H(i w + sigma) D (accelerometer frame R, blow
/// directions D, window decay sigma of the Mbk's observation), times (s / i w)^window_power: a decay left in data
/// measured as accelerance (power 2) or mobility (1) and converted to receptance keeps that factor. Uses modal
/// superposition when the solution is valid, else the direct solution.
ReceptanceMatrix ObservedReceptance(const Mbk& mbk, const ModalSolution& solution, const Eigen::VectorXd& omega,
                                    int window_power = 0);

/// The responses of the DOFs to unit forces at P along x, y, z: X(s) = Z(s)^-1 G^T, n x 3 per
/// line, stored as a vector of lines (used by the receptance derivatives dH = -X^T dZ X).
std::vector<Eigen::MatrixXcd> DofTransfer(const ModalSolution& solution, const Eigen::VectorXcd& s);

/// omega [rad/s] from f [Hz].
Eigen::VectorXd AngularFrequencies(const Eigen::VectorXd& f_hz);

}  // namespace identify
