// The description of a machine: rigid bodies carried by one another, the compliant degrees of
// freedom between them, named points, gravity, and how the test observes it. Immutable once
// loaded (like Pinocchio's Model); everything computed from it lives elsewhere (dynamics/,
// modal/), and what a model file holds besides the machine, the fit's settings and a fitted
// model's covariance, is a FitRecord (model/fit_record.hpp).
//
// Frames: one global frame (for DROOP & REIN the gantry frame: x along the guideways, y along the
// crossbeam, z up). All coordinates are given in the unstrained state, in metres.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace identify {

enum class DofKind { kRotation, kTranslation };
const char* ToString(DofKind kind);  ///< "rotation" | "translation"

/// How a joint dissipates energy.
enum class DampingModel {
  kViscous,  ///< force b * velocity (the paper's dampers)
  /// structural: complex stiffness k (1 + i eta) for w > 0, eta in `loss_factor`; frequency
  /// independent, or, with a reference frequency, causal (constant Q, see CompliantDof)
  kHysteretic,
};

/// A physical parameter that the fit may change: its value and the box it may move in.
struct ParameterSpec {
  double start = 0.0;  ///< start value of the fit, or the value if fixed [SI]
  double lower = 0.0;  ///< lower bound [SI]; > 0 for parameters fitted in log space
  double upper = 0.0;  ///< upper bound [SI]
  bool fixed = false;  ///< true: not fitted, `start` is the value
};

/// A rigid body of the chain.
struct RigidBody {
  std::string name;
  std::string description;
  double mass = 0.0;                                  ///< m [kg], > 0
  Eigen::Vector3d cog = Eigen::Vector3d::Zero();      ///< centre of gravity [m], global frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< I about the COG, global axes [kg m^2]
  int parent = -1;  ///< index of the body that carries this one; -1: the ground (rigid)
  /// The mass and the COG's coordinates may be fitted (a mass missing from a model, say):
  /// fixed at `mass` and `cog` unless given with bounds. A fitted mass scales the inertia
  /// tensor with it (`inertia` is that of `mass`).
  ParameterSpec mass_spec{0, 0, 0, true};
  ParameterSpec cog_spec[3] = {{0, 0, 0, true}, {0, 0, 0, true}, {0, 0, 0, true}};
};

/// A compliant degree of freedom: a small rotation about `axis` through `pivot`, or a small
/// translation along `axis`, of `body` and everything it carries, with a spring and a damper.
struct CompliantDof {
  std::string name;  ///< theta, beta, ...: parameters are named k_<name>, b_<name>
  std::string description;
  DofKind kind = DofKind::kRotation;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit vector (normalised on load)
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();  ///< a point of the axis [m] (rotations only)
  /// Coordinates of the pivot to fit (a rocking whose axis is known but not where it passes: a
  /// foundation on its mounts); fixed by default. Only those across the axis are identifiable.
  ParameterSpec pivot_spec[3] = {{0, 0, 0, true}, {0, 0, 0, true}, {0, 0, 0, true}};
  /// The axis turned about `turn_about` by this angle [rad] from the direction the file gives
  /// (`axis` holds the turned axis; its start is the angle it is turned by now): an axis known
  /// only to lie in a plane (a rocking about a horizontal line of unknown heading, a compliance
  /// whose direction leans from the machine's axes). Fixed at 0 by default.
  ParameterSpec axis_turn = {0, 0, 0, true};
  Eigen::Vector3d turn_about = Eigen::Vector3d::UnitZ();  ///< unit vector
  int body = -1;                                          ///< the body this DOF moves (with all bodies it carries)
  ParameterSpec stiffness;                                ///< k [N m/rad] (rotation) or [N/m] (translation)
  ParameterSpec damping;                                  ///< b [N m s/rad] or [N s/m]; unused by a hysteretic joint
  DampingModel damping_model = DampingModel::kViscous;
  ParameterSpec loss_factor;  ///< eta [-] of a hysteretic joint
  /// 0: the textbook k (1 + i eta), the same at every frequency (not causal: no real material
  /// has a storage stiffness that ignores a loss spread over all frequencies). > 0: the causal
  /// constant-Q joint k (1 + i eta) (w / w_ref)^(2/pi atan eta) (Kjartansson): the same loss
  /// factor at every frequency and k the storage stiffness at this frequency [Hz]. The family is
  /// the same for every w_ref (k absorbs it); it only says where k is meant.
  double reference_hz = 0.0;
};

/// An off-diagonal stiffness between two DOFs: K_ij = K_ji = c sqrt(k_i k_j), |c| < 1.
struct StiffnessCoupling {
  int dof_i = -1, dof_j = -1;
  ParameterSpec coefficient;  ///< c [-]; parameter name kc_<dof_i>_<dof_j>
};

/// A named point fixed to a body (the impact and measurement point P, joint centres, ...).
struct NamedPoint {
  std::string name;
  std::string description;
  int body = -1;                                       ///< -1: fixed to the ground
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< [m], unstrained, global frame
};

struct Gravity {
  double g = 9.81;                                        ///< [m/s^2]
  Eigen::Vector3d direction = -Eigen::Vector3d::UnitZ();  ///< unit vector
  bool include_stiffness = false;                         ///< K = diag(k) + Kp (paper eq. 6) when true
  /// K = diag(k) + scale Kp when included: 1 is physics; a fitted scale tells how much stiffer
  /// or softer than gravity the data say the geometric term is.
  ParameterSpec stiffness_scale{1.0, 1.0, 1.0, true};
};

/// How the measurement sees the machine, beyond the machine itself (all zero for a perfect
/// test): a rotated accelerometer, hammer blows off their nominal directions and
/// exponential-window damping left in the data.
struct Observation {
  ParameterSpec sensor_angle_x{0, 0, 0, true}, sensor_angle_y{0, 0, 0, true},
      sensor_angle_z{0, 0, 0, true};  ///< [rad]; R = Rz Ry Rx
  /// blow[b][c]: component along axis c of the mean force direction of the blows nominally
  /// along b (small angle, rad; the diagonal is unused): the force is e_b + sum_c blow[b][c] e_c.
  /// A hand-held hammer's blows scatter by a degree or more, and the H1 average of a few blows
  /// keeps their mean tilt, which mixes the other columns of H into each measured one.
  std::array<std::array<ParameterSpec, 3>, 3> blow = [] {
    std::array<std::array<ParameterSpec, 3>, 3> a;
    for (auto& row : a) row.fill({0, 0, 0, true});
    return a;
  }();
  ParameterSpec window_decay{0, 0, 0, true};  ///< sigma [1/s]: the data equal H(i w + sigma)
  bool active = false;                        ///< any of the above present in the model file
};

/// The whole description. Bodies are stored parents first; DOFs in the file's order, which is
/// the order of X in every matrix the tool prints.
class ChainModel {
 public:
  std::string name;
  std::string description;
  std::string source_file;  ///< path it was loaded from, for messages
  std::vector<RigidBody> bodies;
  std::vector<CompliantDof> dofs;
  std::vector<StiffnessCoupling> couplings;
  std::vector<NamedPoint> points;
  int measurement_point = -1;  ///< index into points: where the FRFs are measured (P)
  Gravity gravity;
  Observation observation;

  int num_dofs() const { return static_cast<int>(dofs.size()); }
  int num_bodies() const { return static_cast<int>(bodies.size()); }

  /// True if `dof` moves `body`: the DOF's body is `body` or carries it.
  bool Carries(int dof, int body) const;
  /// True if DOF i acts outside DOF j in the chain (i is applied after j to a point carried by
  /// both): i's body is a proper ancestor of j's, or they share a body and i is listed first or
  /// is j itself (the gravity stiffness's diagonal needs Precedes(i, i)). Both must carry a
  /// common body. Matters only for second-order (gravity) terms.
  bool Precedes(int i, int j) const;
  /// Is body `ancestor` equal to `body` or one of the bodies carrying it?
  bool IsAncestorOrSelf(int ancestor, int body) const;

  int FindBody(const std::string& n) const;
  int FindDof(const std::string& n) const;
  int FindPoint(const std::string& n) const;
  const NamedPoint& point(int i) const { return points[static_cast<size_t>(i)]; }
};

}  // namespace identify
