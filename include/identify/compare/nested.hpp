// Nested chains: a chain that holds every compliant DOF of another (same kind, axis, pivot and
// body) and more describes the smaller one too, with its extra DOFs rigid. Its best fit can then
// be no worse than the smaller chain's (up to what its bounds allow: at its upper bound an extra
// DOF is stiff, not rigid); when a multistart ends more than 1 % worse, the comparison would blame
// the structure for the optimiser, so compare.hpp refines it from the smaller chain's optimum.
#pragma once

#include <Eigen/Core>

#include "identify/model/chain_model.hpp"

namespace identify {

/// True if `outer` has every body of `inner` (same name, mass, centre of gravity, inertia and
/// carrier), every compliant DOF of `inner` (same name, kind, damping model, axis, pivot and body)
/// and every coupling, the same measurement point, observation and gravity stiffness setting, and
/// at least one DOF more. Positions are compared to 1e-9 m, masses and inertias to 1e-9 relative.
bool IsNested(const ChainModel& inner, const ChainModel& outer);

/// All parameter values of `outer` (ListParameters order) that reproduce `inner` at
/// `inner_values` (ListParameters(inner) order): the parameters they share take inner's values,
/// the stiffness of every extra DOF its upper bound (as rigid as its bounds allow), the other
/// parameters of the extra DOFs their start values. Precondition: IsNested(inner, outer).
Eigen::VectorXd NestedValues(const ChainModel& inner, const Eigen::VectorXd& inner_values, const ChainModel& outer);

}  // namespace identify
