#include "identify/compare/nested.hpp"

#include <cassert>
#include <cmath>

#include "identify/model/parameters.hpp"

namespace identify {
namespace {

bool Close(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).norm() <= 1e-9; }
bool CloseRelative(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)); }

bool SameBody(const ChainModel& ma, int a, const ChainModel& mb, int b) {
  if (a < 0 || b < 0) return a == b;
  const RigidBody &x = ma.bodies[static_cast<size_t>(a)], &y = mb.bodies[static_cast<size_t>(b)];
  return x.name == y.name;
}

}  // namespace

bool IsNested(const ChainModel& inner, const ChainModel& outer) {
  if (outer.num_dofs() <= inner.num_dofs() || inner.bodies.size() != outer.bodies.size()) return false;
  for (size_t i = 0; i < inner.bodies.size(); ++i) {
    const RigidBody& x = inner.bodies[i];
    const int j = outer.FindBody(x.name);
    if (j < 0) return false;
    const RigidBody& y = outer.bodies[static_cast<size_t>(j)];
    if (!CloseRelative(x.mass, y.mass) || !Close(x.cog, y.cog) ||
        (x.inertia - y.inertia).norm() > 1e-9 * std::max(x.inertia.norm(), y.inertia.norm()) ||
        !SameBody(inner, x.parent, outer, y.parent))
      return false;
  }
  for (const CompliantDof& d : inner.dofs) {
    const int j = outer.FindDof(d.name);
    if (j < 0) return false;
    const CompliantDof& e = outer.dofs[static_cast<size_t>(j)];
    if (e.kind != d.kind || e.damping_model != d.damping_model || !Close(e.axis, d.axis) ||
        (d.kind == DofKind::kRotation && !Close(e.pivot, d.pivot)) || !SameBody(inner, d.body, outer, e.body))
      return false;
  }
  for (const StiffnessCoupling& c : inner.couplings) {
    bool found = false;
    for (const StiffnessCoupling& o : outer.couplings)
      found =
          found || (outer.dofs[static_cast<size_t>(o.dof_i)].name == inner.dofs[static_cast<size_t>(c.dof_i)].name &&
                    outer.dofs[static_cast<size_t>(o.dof_j)].name == inner.dofs[static_cast<size_t>(c.dof_j)].name);
    if (!found) return false;
  }
  if (inner.measurement_point < 0 || outer.measurement_point < 0 ||
      !Close(inner.point(inner.measurement_point).position, outer.point(outer.measurement_point).position))
    return false;
  if (inner.gravity.include_stiffness != outer.gravity.include_stiffness) return false;
  if (inner.observation.active != outer.observation.active) return false;
  return true;
}

Eigen::VectorXd NestedValues(const ChainModel& inner, const Eigen::VectorXd& inner_values, const ChainModel& outer) {
  const std::vector<ParameterInfo> pi = ListParameters(inner), po = ListParameters(outer);
  assert(inner_values.size() == static_cast<Eigen::Index>(pi.size()));
  Eigen::VectorXd v = ValuesByName(pi, inner_values, po);
  for (size_t q = 0; q < po.size(); ++q)  // a stiffness the inner model lacks: at its upper bound
    if (FindParameter(pi, po[q].name) < 0 && po[q].kind == ParameterKind::kStiffness && !po[q].spec.fixed)
      v[static_cast<Eigen::Index>(q)] = po[q].spec.upper;
  return v;
}

}  // namespace identify
