// The physical parameters of a model that a fit may change, named as the tool prints them:
// k_<dof>, b_<dof> (the paper's unknowns), and for extended models eta_<dof> (hysteretic loss
// factor), kc_<dof>_<dof> (stiffness coupling), sensor_angle_x|y|z, blow_<b>_<c> (the blows nominally along b
// tilted towards c), window_decay.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "identify/model/chain_model.hpp"

namespace identify {

enum class ParameterKind {
  kStiffness,     ///< k of DOF `target` [N m/rad | N/m]
  kDamping,       ///< b of DOF `target` [N m s/rad | N s/m]
  kLossFactor,    ///< eta of (hysteretic) DOF `target` [-]
  kCoupling,      ///< c of coupling `target` [-]
  kSensorAngle,   ///< accelerometer frame rotation about axis `target` (0 x, 1 y, 2 z) [rad]
  kWindowDecay,   ///< exponential-window decay left in the data, sigma [1/s]
  kBlowAngle,     ///< component `target % 3` of the blows nominally along `target / 3` [rad]
  kBodyMass,      ///< mass of body `target` [kg] (its inertia scales with it)
  kBodyCog,       ///< COG coordinate `target % 3` (x, y, z) of body `target / 3` [m]
  kGravityScale,  ///< factor on the gravity stiffness Kp in K [-]
  kDofPivot,      ///< pivot coordinate `target % 3` (x, y, z) of rotation DOF `target / 3` [m]
  kDofAxisTurn,   ///< the turn of rotation DOF `target`'s axis about its turn_about [rad]
};

/// A rotation DOF's axis turned by `angle` [rad] from where it is now (about its turn_about).
Eigen::Vector3d TurnedAxis(const CompliantDof& dof, double angle);

struct ParameterInfo {
  std::string name;  ///< k_theta, b_theta, ...
  ParameterKind kind;
  int target = -1;  ///< DOF, coupling or axis index, by kind
  ParameterSpec spec;
  bool log_scale = false;  ///< fitted in log space (strictly positive quantities)
  std::string unit;        ///< SI unit for printing
};

/// Every parameter of the model, fixed or free, in a fixed order: for each DOF k then b (or
/// eta), then couplings, then the bodies' masses and centres of gravity that are not fixed,
/// then kp_scale where gravity is fitted, then the observation parameters present in the model
/// (sensor angles, blow angles, window decay).
std::vector<ParameterInfo> ListParameters(const ChainModel& model);

/// "blow_x_y": the tilt towards y of the blows nominally along x.
std::string BlowParameterName(int nominal, int component);

/// "pivot_y_<dof>": the fitted coordinate `axis` (0 x, 1 y, 2 z) of a rotation's pivot.
std::string PivotParameterName(const std::string& dof, int axis);

/// The values of all parameters from the model's start values.
Eigen::VectorXd StartValues(const std::vector<ParameterInfo>& params);

/// Index of the parameter called `name`, or -1.
int FindParameter(const std::vector<ParameterInfo>& params, const std::string& name);

/// The values of the parameters `to` (of one model) taken by name from `values` of the
/// parameters `from` (of another: a variant with more or fewer parameters); those `from` lacks
/// at their start values.
Eigen::VectorXd ValuesByName(const std::vector<ParameterInfo>& from, const Eigen::VectorXd& values,
                             const std::vector<ParameterInfo>& to);

/// A copy of the model whose start values (or fixed values) are `values`, clamped to the bounds
/// (the fitted model of the fit, written back in the same schema).
ChainModel WithParameterValues(const ChainModel& model, const std::vector<ParameterInfo>& params,
                               const Eigen::VectorXd& values);

}  // namespace identify
