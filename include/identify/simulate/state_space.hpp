// The machine model as a continuous-time state-space system, for time-domain simulation and
// export (paper eq. 6 written in first order):
//
//   d/dt [X; Xdot; q] = A [X; Xdot; q] + B F,      y = C [X; Xdot; q] + D F,
//
// F = (F_x, F_y, F_z) [N], the force at the measurement point P in the machine frame; outputs
// y = (u_x, u_y, u_z [m], v_x, v_y, v_z [m/s], a_x, a_y, a_z [m/s^2]) at P in the machine frame
// (no sensor rotation, no window decay: those belong to the test, see simulate/hammer_test.hpp).
// q are the internal coordinates of the Maxwell elements that realise hysteretic joints.
//
// Viscous joints are exact: C (sI - A)^-1 B + D equals G (s^2 M + s B + K)^-1 G^T (times 1, s,
// s^2). A hysteretic joint, complex stiffness k (1 + i eta) in the frequency domain, has no
// causal time-domain form with a frequency-independent complex stiffness (Kramers-Kronig); it
// is realised as a static spring k_0 in parallel with N Maxwell elements (spring k_m in series
// with a dashpot k_m tau_m, internal coordinate q_m, tau_m dq_m/dt = X_i - q_m):
//
//   k_r(s) = k_0 + sum_m k_m s tau_m / (1 + s tau_m),
//
// fitted (non-negative k_m, relaxation times log-spaced over the band widened by half a decade
// each side, elements_per_decade per decade) to the constant-loss-factor ("constant Q") law
//
//   k_cq(i w) = k (1 + i eta) (w / w_ref)^gamma,   gamma = (2 / pi) atan(eta),
//
// whose loss factor is exactly eta at every frequency and whose storage stiffness is k at the
// reference frequency and rises like w^gamma (about (2 eta / pi) ln(w / w_ref)). k_0 is then set
// so that Re k_r(i w_ref) = k exactly. The fit's quality (largest |k_r / k_cq - 1| and largest
// relative deviation of the loss factor over the band) is stored with each ladder; the
// default 3 elements per decade give both well below 1 %.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <string>
#include <vector>

#include "identify/dynamics/mbk.hpp"
#include "identify/model/chain_model.hpp"

namespace identify {

/// How hysteretic joints are realised in the time domain.
struct HysteresisOptions {
  double band_lo_hz = 1.0;     ///< the loss factor is flat from here ... [Hz]
  double band_hi_hz = 2000.0;  ///< ... to here [Hz]
  /// Frequency at which the storage stiffness equals k [Hz]; 0: for each joint the natural
  /// frequency of the mode that strains that joint most (largest share of k_i |U_ij|^2 among
  /// the oscillatory modes of the frequency-domain model), or sqrt(lo hi) if it has none.
  double reference_hz = 0.0;
  int elements_per_decade = 3;  ///< Maxwell elements per decade of relaxation time

  /// Empty if valid, else "field = value violates rule".
  std::string Validate() const;
};

/// The Maxwell ladder realising one hysteretic joint.
struct MaxwellLadder {
  int dof = -1;                               ///< the joint (index into ChainModel::dofs)
  double stiffness = 0.0;                     ///< k of the frequency-domain model [N m/rad | N/m]
  double loss_factor = 0.0;                   ///< eta [-]
  double reference_hz = 0.0;                  ///< storage stiffness = k here [Hz]
  double band_lo_hz = 0.0, band_hi_hz = 0.0;  ///< band of the fit [Hz]
  double k_static = 0.0;                      ///< k_0: the spring in parallel [N m/rad | N/m]
  std::vector<double> k;                      ///< k_m of each Maxwell element [N m/rad | N/m], >= 0
  std::vector<double> tau;                    ///< tau_m relaxation times [s] (dashpot = k_m tau_m)
  double max_relative_error = 0.0;            ///< max over the band of |k_r / k_cq - 1|
  double max_loss_factor_error = 0.0;         ///< max over the band of |eta_r / eta - 1|

  /// k_r(s) of the realisation at complex frequency s [rad/s].
  std::complex<double> Stiffness(std::complex<double> s) const;
};

/// k_cq(i w) = k (1 + i eta) (w / w_ref)^gamma, the constant-Q law the ladder is fitted to.
std::complex<double> ConstantQStiffness(double k, double eta, double reference_hz, double omega);

/// Fits a ladder to k, eta over [lo, hi] with storage k at reference_hz. Precondition: k > 0,
/// eta > 0, reference_hz > 0, options.Validate() empty.
MaxwellLadder FitMaxwellLadder(double k, double eta, double reference_hz, const HysteresisOptions& options);

/// A continuous-time state-space model with named inputs, outputs and states.
struct StateSpaceModel {
  Eigen::MatrixXd A, B, C, D;
  std::vector<std::string> state_names;   ///< X_<dof> [rad|m], Xdot_<dof>, q_<dof>_<m>
  std::vector<std::string> input_names;   ///< F_x, F_y, F_z
  std::vector<std::string> input_units;   ///< N
  std::vector<std::string> output_names;  ///< u_x .. a_z
  std::vector<std::string> output_units;  ///< m, m/s, m/s^2
  std::vector<MaxwellLadder> ladders;     ///< one per hysteretic joint (empty: exact model)
  int num_dofs = 0;

  int num_states() const { return static_cast<int>(A.rows()); }
  int num_inputs() const { return static_cast<int>(B.cols()); }
  int num_outputs() const { return static_cast<int>(C.rows()); }
  bool exact() const { return ladders.empty(); }  ///< no hysteretic joint approximated
};

/// Output rows of StateSpaceModel: displacement, velocity, acceleration at P (x, y, z each).
inline constexpr int kDisplacementRow = 0, kVelocityRow = 3, kAccelerationRow = 6;

/// Realises the model for the parameter values already in `mbk` (AssembleMbk).
/// Precondition: CheckMbk(model, mbk) is empty and options.Validate() is empty.
StateSpaceModel RealiseStateSpace(const ChainModel& model, const Mbk& mbk, const HysteresisOptions& options = {});

/// The same at the model's own (start) parameter values.
StateSpaceModel RealiseStateSpace(const ChainModel& model, const HysteresisOptions& options = {});

/// Transfer matrix C (sI - A)^-1 B + D at each complex frequency s_l: a vector of
/// num_outputs x num_inputs matrices (an independent route for tests and export checks).
std::vector<Eigen::MatrixXcd> StateSpaceTransfer(const StateSpaceModel& ss, const Eigen::VectorXcd& s);

/// The frequency-domain model whose hysteretic joints have the ladder's stiffness k_r(s) at
/// each s: the receptance G Z(s)^-1 G^T with Z = s^2 M + s B + K_r(s), lines x 9 (column 3a+b),
/// for testing the realisation against its own frequency-domain statement.
Eigen::ArrayXXcd LadderReceptance(const Mbk& mbk, const StateSpaceModel& ss, const Eigen::VectorXcd& s);

}  // namespace identify
