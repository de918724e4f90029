#include "identify/simulate/time_response.hpp"

#include <cassert>
#include <unsupported/Eigen/MatrixFunctions>

namespace identify {

DiscreteStateSpace DiscretiseFirstOrderHold(const StateSpaceModel& ss, double dt) {
  assert(dt > 0);
  const Eigen::Index n = ss.num_states(), m = ss.num_inputs();
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n + 2 * m, n + 2 * m);
  E.topLeftCorner(n, n) = ss.A * dt;
  E.block(0, n, n, m) = ss.B * dt;
  E.block(n, n + m, m, m).setIdentity();  // (I / h) * h
  const Eigen::MatrixXd X = E.exp();
  DiscreteStateSpace d;
  d.dt = dt;
  d.Phi = X.topLeftCorner(n, n);
  d.Gamma1 = X.block(0, n + m, n, m);
  d.Gamma0 = X.block(0, n, n, m) - d.Gamma1;
  d.C = ss.C;
  d.D = ss.D;
  return d;
}

Eigen::MatrixXd SimulateForceHistory(const DiscreteStateSpace& d, const Eigen::MatrixXd& force) {
  const Eigen::Index N = force.rows();
  Eigen::MatrixXd y(N, d.C.rows());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(d.Phi.rows()), next(d.Phi.rows());
  for (Eigen::Index k = 0; k < N; ++k) {
    const auto f = force.row(k).transpose();
    y.row(k) = (d.C * x + d.D * f).transpose();
    if (k + 1 < N) {
      next.noalias() = d.Phi * x;
      next.noalias() += d.Gamma0 * f;
      next.noalias() += d.Gamma1 * force.row(k + 1).transpose();
      x.swap(next);
    }
  }
  return y;
}

Eigen::MatrixXd SimulateForceHistory(const StateSpaceModel& ss, const Eigen::MatrixXd& force, double dt) {
  return SimulateForceHistory(DiscretiseFirstOrderHold(ss, dt), force);
}

Eigen::MatrixXd ImpulseResponse(const StateSpaceModel& ss, int input, double dt, int samples) {
  assert(input >= 0 && input < ss.num_inputs() && samples >= 0);
  const Eigen::MatrixXd Phi = (ss.A * dt).exp();
  Eigen::MatrixXd y(samples, ss.num_outputs());
  Eigen::VectorXd x = ss.B.col(input), next(x.size());
  for (int k = 0; k < samples; ++k) {
    y.row(k) = (ss.C * x).transpose();
    next.noalias() = Phi * x;
    x.swap(next);
  }
  return y;
}

}  // namespace identify
