// Poles and mode shapes of the chain with non-proportional damping, from the first-order
// (state-space) eigenproblem of paper eqs. (6) and (8):
//   (s^2 M + s B + K) U = 0,   a_j = U_j^T (2 s_j M + B) U_j   (paper eq. 7, with s = -lambda),
// so that Z(s)^-1 = (s^2 M + s B + K)^-1 = sum_j U_j U_j^T / (a_j (s - s_j)).
// f_j = |s_j| / 2 pi, zeta_j = -Re(s_j) / |s_j| (paper eq. 1).
#pragma once

#include <Eigen/Core>
#include <complex>
#include <string>
#include <vector>

#include "identify/dynamics/mbk.hpp"

namespace identify {

enum class ModalStatus {
  kSuccess,
  kNumericalIssue,  ///< M not positive definite, or eigenvectors not independent
  kNoConvergence,   ///< the eigen-solver did not converge
  kDefective,       ///< a repeated pole without independent mode shapes (e.g. critical damping,
                    ///< a free DOF without damper): use the direct receptance
};
const char* ToString(ModalStatus s);

/// All 2n poles of a model. Valid iff status == kSuccess (poles are filled whenever the
/// eigen-solver converged, so that a defective system can still be reported).
struct ModalSolution {
  ModalStatus status = ModalStatus::kNumericalIssue;
  std::string message;
  Eigen::VectorXcd s;    ///< the 2n poles [rad/s]; conjugate pairs for a real (viscous) system
  Eigen::MatrixXcd U;    ///< n x 2n mode shapes in the DOFs (scale arbitrary: largest entry 1)
  Eigen::VectorXcd a;    ///< 2n normalisations a_j
  Eigen::MatrixXcd psi;  ///< 3 x 2n: G U_j, the mode shape at the measurement point (machine frame)
  /// The poles that are modes, as one would list them: the member with Im s > 0 of each pair,
  /// then the real (overdamped) poles, each group by increasing |s|.
  std::vector<int> modes;
  bool hysteretic = false;  ///< complex stiffness: the expansion holds for w > 0 only
  /// Causal hysteretic joints (K depends on s): `modes` are the roots of Z(s) u = 0 and their
  /// residues, but no finite sum of poles is the receptance; use DirectTransfer.
  bool frequency_dependent = false;

  int num_poles() const { return static_cast<int>(s.size()); }
  bool ok() const { return status == ModalStatus::kSuccess; }
};

/// Solves the eigenproblem. Never throws; failures are in the status.
ModalSolution ComputePoles(const Mbk& mbk);

/// With causal hysteretic joints (Mbk::frequency_dependent), the modes are the roots of the
/// nonlinear eigenproblem Z(s) u = 0: ComputePoles starts them from the system frozen at the
/// joints' reference frequencies (close: alpha is 0.1 for eta = 0.15) and calls this. It
/// refines every oscillating mode of `sol` to a root of `mbk`'s Z, starting from its s and U
/// (also a solution for a nearby `mbk`, as a Jacobian's differences need), and sets its residue
/// u u^T / (u^T Z'(s) u). On failure sets the status to kNoConvergence.
void RefineModes(const Mbk& mbk, ModalSolution* sol);

/// f [Hz] and zeta [-] of a pole.
double NaturalFrequencyHz(std::complex<double> s);
double DampingRatio(std::complex<double> s);

/// Modal assurance criterion |a^H b|^2 / (|a|^2 |b|^2) of two complex vectors (mode shapes,
/// residue or participation vectors): 1 for parallel vectors, 0 for orthogonal ones or a zero one.
double ModalAssuranceCriterion(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b);

/// Residue matrix at the measurement point of pole j (machine frame): psi_j psi_j^T / a_j
/// [m/N * rad/s], so that H(w) = sum_j R_j / (i w - s_j).
Eigen::Matrix3cd Residue(const ModalSolution& solution, int j);

/// One row of the modal table.
struct ModeSummary {
  int pole = -1;                  ///< index into ModalSolution::s
  double f_hz = 0.0;              ///< |s| / 2 pi
  double zeta = 0.0;              ///< -Re s / |s|
  bool overdamped = false;        ///< a real pole
  char dominant_direction = 'x';  ///< the direction of x, y, z in which the mode moves P most
  Eigen::Vector3d direction_share = Eigen::Vector3d::Zero();  ///< |psi_a|^2 / |psi|^2
};
/// The modal table, sorted by frequency (oscillatory modes first, then real poles).
std::vector<ModeSummary> ModalTable(const ModalSolution& solution);

/// The mode (index into ModalSolution::s; -1 if none) whose strain energy is most in DOF
/// `dof`'s spring: the frequency at which that joint's stiffness matters most.
int MostStrainingMode(const Mbk& mbk, const ModalSolution& solution, int dof);

/// Relative backward error of pole j: |Z(s_j) U_j| / ((|s|^2 |M| + |s| |B| + |K|) |U_j|).
double BackwardError(const Mbk& mbk, const ModalSolution& solution, int j);

}  // namespace identify
