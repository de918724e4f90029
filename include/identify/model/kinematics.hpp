// Kinematics of the chain: where every body and point is for given DOF values X, exactly
// (finite rotations, templated on the scalar so that automatic differentiation can pass through)
// and linearised at the unstrained state (G, the body Jacobians), paper eqs. (2) and (5).
//
// Each DOF is defined in the body that carries it: its axis and pivot move with the DOFs before
// it in the chain. A point r of body b is placed by the DOFs carrying b, innermost (the DOF on b
// itself, last listed first) to outermost (the one nearest the ground).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "identify/model/chain_model.hpp"

namespace identify {

template <typename T>
using Vector3T = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Matrix3T = Eigen::Matrix<T, 3, 3>;

/// Placement of a body: a point r (unstrained coordinates) is at R r + p.
template <typename T>
struct Placement {
  Matrix3T<T> R = Matrix3T<T>::Identity();
  Vector3T<T> p = Vector3T<T>::Zero();
  Vector3T<T> operator*(const Vector3T<T>& r) const { return R * r + p; }
};

/// Rotation matrix of angle `phi` about the unit vector `n` (Rodrigues), generic in T.
template <typename T>
Matrix3T<T> AxisAngle(const Eigen::Vector3d& n, const T& phi) {
  using std::cos;
  using std::sin;
  const Matrix3T<T> K =
      (Matrix3T<T>() << T(0), T(-n.z()), T(n.y()), T(n.z()), T(0), T(-n.x()), T(-n.y()), T(n.x()), T(0)).finished();
  return Matrix3T<T>::Identity() + sin(phi) * K + (T(1) - cos(phi)) * (K * K);
}

/// The rigid motion of one DOF alone, for its value x.
template <typename T>
Placement<T> DofMotion(const CompliantDof& dof, const T& x) {
  Placement<T> m;
  if (dof.kind == DofKind::kRotation) {
    m.R = AxisAngle<T>(dof.axis, x);
    const Vector3T<T> c = dof.pivot.cast<T>();
    m.p = c - m.R * c;
  } else {
    m.p = dof.axis.cast<T>() * x;
  }
  return m;
}

/// Exact placement of every body for DOF values X (size num_dofs()).
template <typename T>
std::vector<Placement<T>> BodyPlacements(const ChainModel& model, const Eigen::Matrix<T, Eigen::Dynamic, 1>& X) {
  std::vector<Placement<T>> out(model.bodies.size());
  for (size_t b = 0; b < model.bodies.size(); ++b) {  // parents come first
    Placement<T> P;
    const int parent = model.bodies[b].parent;
    if (parent >= 0) P = out[static_cast<size_t>(parent)];
    // The DOFs on this body, in listed order: the first listed is the outer one.
    for (int i = 0; i < model.num_dofs(); ++i) {
      if (model.dofs[static_cast<size_t>(i)].body != static_cast<int>(b)) continue;
      const Placement<T> D = DofMotion(model.dofs[static_cast<size_t>(i)], X[i]);
      P.p = P.R * D.p + P.p;
      P.R = P.R * D.R;
    }
    out[b] = P;
  }
  return out;
}

/// Exact position of named point `point` for DOF values X.
template <typename T>
Vector3T<T> PointPosition(const ChainModel& model, int point, const Eigen::Matrix<T, Eigen::Dynamic, 1>& X) {
  const NamedPoint& pt = model.point(point);
  const Vector3T<T> r = pt.position.cast<T>();
  if (pt.body < 0) return r;
  return BodyPlacements<T>(model, X)[static_cast<size_t>(pt.body)] * r;
}

/// Gravitational potential V(X) = -sum_b m_b g (direction . r_cog,b(X)) [J], exact.
template <typename T>
T GravityPotential(const ChainModel& model, const Eigen::Matrix<T, Eigen::Dynamic, 1>& X) {
  const auto placements = BodyPlacements<T>(model, X);
  T V(0);
  for (size_t b = 0; b < model.bodies.size(); ++b) {
    const Vector3T<T> r = placements[b] * model.bodies[b].cog.cast<T>();
    V -= T(model.bodies[b].mass * model.gravity.g) * model.gravity.direction.cast<T>().dot(r);
  }
  return V;
}

/// Linear map from X to the displacement of a point of body `body` at r (unstrained): 3 x n,
/// column i = n_i x (r - c_i) for a rotation carrying the body, n_i for a translation, else 0.
Eigen::MatrixXd LinearDisplacementMap(const ChainModel& model, int body, const Eigen::Vector3d& r);

/// G of paper eq. (2)/(5): u_point = G X, 3 x n [m/rad or m/m].
Eigen::MatrixXd TipMap(const ChainModel& model, int point);

/// 6 x n Jacobian of body `body` at its COG: rows 0-2 the COG's velocity, rows 3-5 the body's
/// angular velocity, per unit DOF rate, at the unstrained state.
Eigen::MatrixXd BodyJacobian(const ChainModel& model, int body);

}  // namespace identify
