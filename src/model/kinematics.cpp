#include "identify/model/kinematics.hpp"

namespace identify {

Eigen::MatrixXd LinearDisplacementMap(const ChainModel& model, int body, const Eigen::Vector3d& r) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3, model.num_dofs());
  for (int i = 0; i < model.num_dofs(); ++i) {
    if (!model.Carries(i, body)) continue;
    const CompliantDof& d = model.dofs[static_cast<size_t>(i)];
    J.col(i) = d.kind == DofKind::kRotation ? Eigen::Vector3d(d.axis.cross(r - d.pivot)) : d.axis;
  }
  return J;
}

Eigen::MatrixXd TipMap(const ChainModel& model, int point) {
  const NamedPoint& p = model.point(point);
  return LinearDisplacementMap(model, p.body, p.position);
}

Eigen::MatrixXd BodyJacobian(const ChainModel& model, int body) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, model.num_dofs());
  J.topRows(3) = LinearDisplacementMap(model, body, model.bodies[static_cast<size_t>(body)].cog);
  for (int i = 0; i < model.num_dofs(); ++i) {
    const CompliantDof& d = model.dofs[static_cast<size_t>(i)];
    if (model.Carries(i, body) && d.kind == DofKind::kRotation) J.block<3, 1>(3, i) = d.axis;
  }
  return J;
}

}  // namespace identify
