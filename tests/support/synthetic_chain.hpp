// Chains of any size for scaling benchmarks and tests: n bodies in series, each carried by the
// previous one through one compliant DOF (rotations about x, y, z in turn, one translation in
// four), with stiffness and damping chosen so that the modes spread over tens to hundreds of Hz.
#pragma once

#include <cmath>
#include <string>

#include "identify/model/chain_model.hpp"

namespace identify::testing {

inline ChainModel MakeSerialChain(int n, double damping_ratio = 0.03) {
  ChainModel m;
  m.name = "serial chain of " + std::to_string(n);
  for (int i = 0; i < n; ++i) {
    RigidBody b;
    b.name = "body" + std::to_string(i);
    b.mass = 1000.0 / (1.0 + 0.3 * i);
    b.cog = Eigen::Vector3d(0.3 * std::sin(i), 0.2 * std::cos(1.3 * i), 1.0 + 0.5 * i);
    const double r = 0.4;
    b.inertia = Eigen::Vector3d(b.mass * r * r, 0.8 * b.mass * r * r, 0.5 * b.mass * r * r).asDiagonal();
    b.parent = i - 1;
    m.bodies.push_back(b);
    CompliantDof d;
    d.name = "q" + std::to_string(i);
    d.body = i;
    d.kind = (i % 4 == 3) ? DofKind::kTranslation : DofKind::kRotation;
    d.axis = Eigen::Vector3d::Unit(i % 3);
    d.pivot = Eigen::Vector3d(0.1 * i, -0.05 * i, 0.5 * i);
    const double k = d.kind == DofKind::kRotation ? 2e9 / (1.0 + i) : 5e8;
    const double meff = d.kind == DofKind::kRotation ? 5e3 : 1e3;
    const double b_ = 2.0 * damping_ratio * std::sqrt(k * meff);
    d.stiffness = {k, k / 100, k * 100, false};
    d.damping = {b_, b_ / 100, b_ * 100, false};
    m.dofs.push_back(d);
  }
  NamedPoint p;
  p.name = "P";
  p.body = n - 1;
  p.position = Eigen::Vector3d(0.2, 0.1, 0.5 * n + 0.3);
  m.points.push_back(p);
  m.measurement_point = 0;
  return m;
}

}  // namespace identify::testing
