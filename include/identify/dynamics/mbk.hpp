// The equations of motion of the chain linearised at the unstrained state (paper eq. 6):
//   M Xddot + B Xdot + K X = G^T F,    u_P = G X,
// M from the kinetic energy of the rigid bodies, K = diag(k) (+ couplings) (+ Kp, the gravity
// stiffness, when the model includes it), B = diag(b). For a hysteretic joint the stiffness is
// complex, K + i K_loss with K_loss = diag(eta k), for w > 0.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <string>
#include <vector>

#include "identify/model/chain_model.hpp"
#include "identify/model/parameters.hpp"

namespace identify {

/// M, B, K, G of one model for one set of parameter values (the model's "data").
struct Mbk {
  Eigen::MatrixXd M;       ///< mass matrix n x n [kg m^2, kg m, kg]
  Eigen::MatrixXd B;       ///< damping matrix n x n
  Eigen::MatrixXd K;       ///< stiffness matrix n x n, including Kp if the model says so
  Eigen::MatrixXd K_loss;  ///< imaginary part of the stiffness (hysteretic joints) n x n; zero if none
  Eigen::MatrixXd Kp;      ///< gravity stiffness n x n [N m/rad], computed whether or not included
  Eigen::MatrixXd G;       ///< 3 x n tip map at the measurement point (paper eq. 2, 5)
  /// Observation: the measured response along sensor axis a is R.col(a) . u (R = Rz Ry Rx)
  /// for the force D.col(b) of nominal direction b, and the data equal H(i w + window_decay):
  /// H_obs = R^T H(i w + window_decay) D.
  Eigen::Matrix3d R_sensor = Eigen::Matrix3d::Identity();
  /// Column b: the force direction of the blows nominally along b (e_b plus its blow angles),
  /// so the measured column b of H is H D.col(b).
  Eigen::Matrix3d D_blow = Eigen::Matrix3d::Identity();
  double window_decay = 0.0;  ///< [1/s]
  bool hysteretic = false;    ///< any K_loss != 0
  /// A causal (constant-Q) hysteretic joint: its entry of K + i K_loss holds k (1 + i eta), its
  /// value at w_ref; at s it is k (1 + i eta) (s / i w_ref)^alpha, alpha = 2/pi atan(eta),
  /// analytic in the right half plane and real-positive-scaled on s = i w, w > 0.
  struct CausalJoint {
    int dof = -1;
    double k = 0.0, eta = 0.0;
    double omega_ref = 0.0;  ///< [rad/s]
    double alpha = 0.0;
    std::complex<double> Factor(std::complex<double> s) const;  ///< (s / i w_ref)^alpha
  };
  std::vector<CausalJoint> causal;  ///< empty: M, B, K, K_loss are the whole system

  int num_dofs() const { return static_cast<int>(M.rows()); }
  bool frequency_dependent() const { return !causal.empty(); }
  /// K + i K_loss at s, with every causal joint at s: the stiffness part of Z(s).
  Eigen::MatrixXcd StiffnessAt(std::complex<double> s) const;
  /// dK/ds at s (nonzero only on causal joints): alpha K_joint(s) / s.
  Eigen::MatrixXcd StiffnessSlopeAt(std::complex<double> s) const;
  /// Z(s) = s^2 M + s B + K(s) + i K_loss(s).
  Eigen::MatrixXcd DynamicStiffness(std::complex<double> s) const;
};

/// M = sum_b ( m_b Jv_b^T Jv_b + Jw_b^T I_b Jw_b ) (kinetic energy of the rigid bodies).
Eigen::MatrixXd MassMatrix(const ChainModel& model);

/// Kp = Hessian of the gravitational potential at X = 0, closed form: for DOFs i (outer) and j
/// (inner) carrying body b, d^2 r/dXi dXj = n_i x (n_j x (g_b - c_j)) (two rotations),
/// n_i x n_j (rotation outside a translation), 0 otherwise.
Eigen::MatrixXd GravityStiffness(const ChainModel& model);

/// Sensor rotation R = Rz(az) Ry(ay) Rx(ax) (columns: the sensor axes in the machine frame).
Eigen::Matrix3d SensorRotation(double ax, double ay, double az);

/// Builds M, Kp, G (which depend on the geometry only) and K, B, K_loss and the observation
/// for `values` (one per ListParameters(model)). Precondition: the model passed LoadChainModel.
Mbk AssembleMbk(const ChainModel& model, const std::vector<ParameterInfo>& params, const Eigen::VectorXd& values);

/// Updates only what depends on the parameters (K, B, K_loss, observation; M, Kp where bodies'
/// masses or COGs are fitted; M, Kp, G where pivots are) in `mbk`.
void UpdateMbk(const ChainModel& model, const std::vector<ParameterInfo>& params, const Eigen::VectorXd& values,
               Mbk* mbk);

/// The derivative of Z(s) = s^2 M + s B + K (+ i K_loss) with respect to one parameter:
/// dZ = dK + i dK_loss + s dB + s^2 dM (dM only for a body's mass or COG, or a pivot), and of
/// the tip map G (a pivot only). Observation parameters have all zero (they act on the
/// measurement, not on the machine).
struct MbkDerivative {
  Eigen::MatrixXd dK, dK_loss, dB, dM;
  /// The same as the list of its nonzero entries (most derivatives have one or two).
  struct Entry {
    int row, col;
    double dk, dk_loss, db, dm;
  };
  std::vector<Entry> entries;
  Eigen::MatrixXd dG;  ///< 3 x n, dG/dp; empty where G does not depend on p (all but a pivot)
  bool zero = true;    ///< an observation parameter
};
std::vector<MbkDerivative> MbkDerivatives(const ChainModel& model, const std::vector<ParameterInfo>& params,
                                          const Eigen::VectorXd& values);

/// Checks of a physically valid system: M symmetric positive definite, K and B symmetric
/// positive semi-definite. Returns an empty string or a message naming the DOF involved.
std::string CheckMbk(const ChainModel& model, const Mbk& mbk);

/// A mass matrix that passes CheckMbk but is nearly singular (smallest / largest eigenvalue below
/// 1e-8): some combination of DOFs moves almost no inertia, which gives a spurious, very high
/// mode and costs digits everywhere. Returns an empty string or a warning naming the DOFs.
std::string MassMatrixWarning(const ChainModel& model, const Mbk& mbk);

}  // namespace identify
