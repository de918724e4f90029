// Exact discretisation of a state-space model and its response to sampled force histories.
//
// First-order hold: the force is taken linear between its samples, and for such a force the
// discrete recursion is exact (no integration error):
//   x_{k+1} = Phi x_k + Gamma0 F_k + Gamma1 F_{k+1},    y_k = C x_k + D F_k,
//   Phi = e^{A h},  Gamma0 + Gamma1 = int_0^h e^{A s} ds B,  Gamma1 = int_0^h e^{A (h-s)} (s/h) ds B,
// all read off one matrix exponential of [[A, B, 0], [0, 0, I/h], [0, 0, 0]] h (Eigen's
// MatrixFunctions, scaling and squaring), so stiff states (short Maxwell relaxation times) are
// as exact as slow ones.
#pragma once

#include <Eigen/Core>

#include "identify/simulate/state_space.hpp"

namespace identify {

/// The discretised model for one time step.
struct DiscreteStateSpace {
  double dt = 0.0;         ///< h [s]
  Eigen::MatrixXd Phi;     ///< e^{A h}
  Eigen::MatrixXd Gamma0;  ///< weight of F_k
  Eigen::MatrixXd Gamma1;  ///< weight of F_{k+1}
  Eigen::MatrixXd C, D;    ///< as in the continuous model
};

/// Exact first-order-hold discretisation. Precondition: dt > 0.
DiscreteStateSpace DiscretiseFirstOrderHold(const StateSpaceModel& ss, double dt);

/// Response from rest to the force samples `force` (rows: samples k = 0.. at t = k dt; columns:
/// the model's inputs, F_x, F_y, F_z [N]), linear between samples. Returns samples x outputs
/// (u, v, a at P, see StateSpaceModel). Exact for a piecewise-linear force.
Eigen::MatrixXd SimulateForceHistory(const StateSpaceModel& ss, const Eigen::MatrixXd& force, double dt);
Eigen::MatrixXd SimulateForceHistory(const DiscreteStateSpace& dss, const Eigen::MatrixXd& force);

/// Response to a unit impulse (1 N s) in input `input` at t = 0, sampled at t = k dt, k = 0 ..
/// samples-1, from t = 0+ (so without the Dirac part D delta(t) of the acceleration):
/// y_k = C e^{A k dt} B. Returns samples x outputs.
Eigen::MatrixXd ImpulseResponse(const StateSpaceModel& ss, int input, double dt, int samples);

}  // namespace identify
