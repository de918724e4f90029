// The damped single-DOF oscillator m x'' + b x' + k x = F in closed form (any textbook, e.g.
// Inman, Engineering Vibration, eqs. 1.36 and 3.8, underdamped case 0 < zeta < 1), and the
// one-body, one-translation ChainModel that is this oscillator.
#pragma once

#include <cmath>
#include <complex>

#include "identify/model/chain_model.hpp"

namespace identify::reference {

class SingleDofOscillator {
 public:
  SingleDofOscillator(double m, double k, double b) : m_(m), k_(k), b_(b) {
    wn_ = std::sqrt(k / m);
    zeta_ = b / (2.0 * std::sqrt(k * m));
    wd_ = wn_ * std::sqrt(1.0 - zeta_ * zeta_);
  }
  /// Displacement after a unit impulse (1 N s) at t = 0: h(t) = e^{-zeta wn t} sin(wd t) / (m wd).
  double ImpulseDisplacement(double t) const { return std::exp(-zeta_ * wn_ * t) * std::sin(wd_ * t) / (m_ * wd_); }
  /// Its velocity h'(t).
  double ImpulseVelocity(double t) const {
    const double s = zeta_ * wn_;
    return std::exp(-s * t) * (wd_ * std::cos(wd_ * t) - s * std::sin(wd_ * t)) / (m_ * wd_);
  }
  /// Displacement under a unit step force from rest at t = 0 (the integral of h).
  double StepDisplacement(double t) const {
    const double s = zeta_ * wn_;
    return (1.0 - std::exp(-s * t) * (std::cos(wd_ * t) + s / wd_ * std::sin(wd_ * t))) / k_;
  }
  /// Receptance 1 / (k - m w^2 + i w b).
  std::complex<double> Receptance(double w) const { return 1.0 / std::complex<double>(k_ - m_ * w * w, w * b_); }
  double wn() const { return wn_; }
  double zeta() const { return zeta_; }

  /// One body of mass m on one translation along x with spring k and damper b; P on the body.
  ChainModel AsChainModel() const {
    ChainModel model;
    model.name = "single DOF oscillator";
    RigidBody body;
    body.name = "mass";
    body.mass = m_;
    body.inertia = Eigen::Matrix3d::Identity();
    model.bodies.push_back(body);
    CompliantDof d;
    d.name = "x";
    d.kind = DofKind::kTranslation;
    d.axis = Eigen::Vector3d::UnitX();
    d.body = 0;
    d.stiffness = {k_, k_, k_, true};
    d.damping = {b_, b_, b_, true};
    model.dofs.push_back(d);
    NamedPoint p;
    p.name = "P";
    p.body = 0;
    p.position = Eigen::Vector3d(0.1, 0.2, 0.3);
    model.points.push_back(p);
    model.measurement_point = 0;
    return model;
  }

 private:
  double m_, k_, b_, wn_, zeta_, wd_;
};

}  // namespace identify::reference
