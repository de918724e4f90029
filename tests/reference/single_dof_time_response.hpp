// Time responses of the damped single-DOF oscillator m x'' + b x' + k x = F in closed form
// (underdamped, 0 < zeta < 1; any textbook, e.g. Inman, Engineering Vibration, eqs. 1.36 and 3.8):
//   impulse  h(t) = e^{-s t} sin(wd t) / (m wd),                    s = zeta w0, wd = w0 sqrt(1 - zeta^2)
//   step     u(t) = (1 - e^{-s t} (cos wd t + (s / wd) sin wd t)) / k
//   ramp F=t u(t) = (t - 2 zeta / w0 + e^{-s t} ((2 zeta / w0) cos wd t + ((2 zeta^2 - 1) / wd) sin wd t)) / k
// and the one-body, one-translation ChainModel that is this oscillator.
#pragma once

#include <cmath>

#include "identify/model/chain_model.hpp"
#include "reference/single_dof_oscillator.hpp"

namespace identify::reference {

struct SingleDofTimeResponse {
  SingleDofOscillator osc;

  double s() const { return osc.zeta() * osc.w0(); }
  double wd() const { return osc.w0() * std::sqrt(1.0 - osc.zeta() * osc.zeta()); }
  double ImpulseDisplacement(double t) const { return osc.ImpulseResponse(t); }
  double ImpulseVelocity(double t) const {
    return std::exp(-s() * t) * (wd() * std::cos(wd() * t) - s() * std::sin(wd() * t)) / (osc.m * wd());
  }
  double StepDisplacement(double t) const {
    return (1.0 - std::exp(-s() * t) * (std::cos(wd() * t) + s() / wd() * std::sin(wd() * t))) / osc.k;
  }
  double RampDisplacement(double t) const {
    const double z = osc.zeta(), w0 = osc.w0();
    return (t - 2 * z / w0 +
            std::exp(-s() * t) * (2 * z / w0 * std::cos(wd() * t) + (2 * z * z - 1) / wd() * std::sin(wd() * t))) /
           osc.k;
  }

  /// One body of mass m on one translation along x with spring k and damper b; P on the body.
  ChainModel AsChainModel() const {
    ChainModel model;
    model.name = "single DOF oscillator";
    RigidBody body;
    body.name = "mass";
    body.mass = osc.m;
    body.inertia = Eigen::Matrix3d::Identity();
    model.bodies.push_back(body);
    CompliantDof d;
    d.name = "x";
    d.kind = DofKind::kTranslation;
    d.axis = Eigen::Vector3d::UnitX();
    d.body = 0;
    d.stiffness = {osc.k, osc.k, osc.k, true};
    d.damping = {osc.b, osc.b, osc.b, true};
    model.dofs.push_back(d);
    NamedPoint p;
    p.name = "P";
    p.body = 0;
    p.position = Eigen::Vector3d(0.1, 0.2, 0.3);
    model.points.push_back(p);
    model.measurement_point = 0;
    return model;
  }
};

}  // namespace identify::reference
