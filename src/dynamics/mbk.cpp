#include "identify/dynamics/mbk.hpp"

#include <fmt/format.h>
#include <cmath>
#include <numbers>
#include "identify/common/dense_decompositions.hpp"

#include "identify/model/kinematics.hpp"

namespace identify {

namespace {

// Masses and COGs of the bodies, as the parameters currently set them.
struct BodyState {
  std::vector<double> mass;
  std::vector<Eigen::Vector3d> cog;
};

BodyState NominalBodies(const ChainModel& model) {
  BodyState st;
  for (const auto& b : model.bodies) st.mass.push_back(b.mass), st.cog.push_back(b.cog);
  return st;
}

// Contribution of one body to M: m Jv^T Jv + Jw^T I Jw, I scaled with the mass.
Eigen::MatrixXd BodyMass(const ChainModel& model, int b, double mass, const Eigen::Vector3d& cog) {
  const RigidBody& body = model.bodies[static_cast<size_t>(b)];
  const Eigen::MatrixXd Jv = LinearDisplacementMap(model, b, cog);
  Eigen::MatrixXd Jw = BodyJacobian(model, b).bottomRows(3);
  const Eigen::Matrix3d I = body.inertia * (mass / body.mass);
  return mass * Jv.transpose() * Jv + Jw.transpose() * I * Jw;
}

// Contribution of one body to Kp (linear in its mass and in its COG); with `turned` >= 0 its
// derivative by the turn of that DOF's axis instead (dn = w x n in every d^2 r it enters).
Eigen::MatrixXd BodyGravityStiffness(const ChainModel& model, int b, double mass, const Eigen::Vector3d& cog,
                                     int turned = -1) {
  const int n = model.num_dofs();
  Eigen::MatrixXd Kp = Eigen::MatrixXd::Zero(n, n);
  const double weight = mass * model.gravity.g;
  const Eigen::Vector3d gdir = model.gravity.direction;
  for (int i = 0; i < n; ++i) {
    if (!model.Carries(i, b)) continue;
    for (int j = 0; j < n; ++j) {
      if (!model.Carries(j, b) || !model.Precedes(i, j)) continue;
      const CompliantDof& di = model.dofs[static_cast<size_t>(i)];
      const CompliantDof& dj = model.dofs[static_cast<size_t>(j)];
      if (di.kind != DofKind::kRotation) continue;  // an outer translation has no second derivative
      auto second = [&](const Eigen::Vector3d& ni, const Eigen::Vector3d& nj) -> Eigen::Vector3d {
        return dj.kind == DofKind::kRotation ? ni.cross(nj.cross(cog - dj.pivot)) : ni.cross(nj);
      };
      Eigen::Vector3d d2r = Eigen::Vector3d::Zero();
      if (turned < 0) {
        d2r = second(di.axis, dj.axis);
      } else {
        if (i == turned) d2r += second(di.turn_about.cross(di.axis), dj.axis);
        if (j == turned) d2r += second(di.axis, dj.turn_about.cross(dj.axis));
      }
      const double h = -weight * gdir.dot(d2r);  // V = -sum m g (dir . r)
      Kp(i, j) += h;
      if (i != j) Kp(j, i) += h;
    }
  }
  return Kp;
}

Eigen::MatrixXd MassMatrixOf(const ChainModel& model, const BodyState& st) {
  const int n = model.num_dofs();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (int b = 0; b < model.num_bodies(); ++b)
    M += BodyMass(model, b, st.mass[static_cast<size_t>(b)], st.cog[static_cast<size_t>(b)]);
  return 0.5 * (M + M.transpose());  // exact symmetry for the symmetric eigen-solvers downstream
}

Eigen::MatrixXd GravityStiffnessOf(const ChainModel& model, const BodyState& st) {
  const int n = model.num_dofs();
  Eigen::MatrixXd Kp = Eigen::MatrixXd::Zero(n, n);
  for (int b = 0; b < model.num_bodies(); ++b)
    Kp += BodyGravityStiffness(model, b, st.mass[static_cast<size_t>(b)], st.cog[static_cast<size_t>(b)]);
  return Kp;
}

bool HasBodyParameters(const std::vector<ParameterInfo>& params) {
  for (const auto& p : params)
    if (p.kind == ParameterKind::kBodyMass || p.kind == ParameterKind::kBodyCog) return true;
  return false;
}

bool HasGeometryParameters(const std::vector<ParameterInfo>& params) {
  for (const auto& p : params)
    if (p.kind == ParameterKind::kDofPivot || p.kind == ParameterKind::kDofAxisTurn) return true;
  return false;
}

// The model with its fitted pivots and axes where the values put them (M, Kp and G follow).
ChainModel WithGeometryAt(const ChainModel& model, const std::vector<ParameterInfo>& params,
                          const Eigen::VectorXd& values) {
  ChainModel moved = model;
  for (size_t p = 0; p < params.size(); ++p) {
    const double v = values[static_cast<Eigen::Index>(p)];
    if (params[p].kind == ParameterKind::kDofPivot)
      moved.dofs[static_cast<size_t>(params[p].target / 3)].pivot[params[p].target % 3] = v;
    if (params[p].kind == ParameterKind::kDofAxisTurn) {
      CompliantDof& d = moved.dofs[static_cast<size_t>(params[p].target)];
      d.axis = TurnedAxis(d, v - d.axis_turn.start);
    }
  }
  return moved;
}

BodyState BodiesAt(const ChainModel& model, const std::vector<ParameterInfo>& params, const Eigen::VectorXd& values) {
  BodyState st = NominalBodies(model);
  for (size_t p = 0; p < params.size(); ++p) {
    const double v = values[static_cast<Eigen::Index>(p)];
    if (params[p].kind == ParameterKind::kBodyMass) st.mass[static_cast<size_t>(params[p].target)] = v;
    if (params[p].kind == ParameterKind::kBodyCog)
      st.cog[static_cast<size_t>(params[p].target / 3)][params[p].target % 3] = v;
  }
  return st;
}

}  // namespace

Eigen::MatrixXd MassMatrix(const ChainModel& model) { return MassMatrixOf(model, NominalBodies(model)); }

Eigen::MatrixXd GravityStiffness(const ChainModel& model) { return GravityStiffnessOf(model, NominalBodies(model)); }

Eigen::Matrix3d SensorRotation(double ax, double ay, double az) {
  return (Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

void UpdateMbk(const ChainModel& model, const std::vector<ParameterInfo>& params, const Eigen::VectorXd& values,
               Mbk* mbk) {
  const int n = model.num_dofs();
  Eigen::VectorXd k = Eigen::VectorXd::Zero(n), b = Eigen::VectorXd::Zero(n), eta = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd coupling = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.couplings.size()));
  double angle[3] = {0, 0, 0};
  double kp_scale = model.gravity.stiffness_scale.start;
  mbk->window_decay = 0.0;
  Eigen::Matrix3d blow = Eigen::Matrix3d::Identity();
  if (HasGeometryParameters(params)) {  // M, Kp and G follow the fitted pivots, axes (and bodies)
    const ChainModel moved = WithGeometryAt(model, params, values);
    const BodyState st = BodiesAt(moved, params, values);
    mbk->M = MassMatrixOf(moved, st);
    mbk->Kp = GravityStiffnessOf(moved, st);
    mbk->G = TipMap(moved, moved.measurement_point);
  } else if (HasBodyParameters(params)) {  // M and Kp follow the fitted masses and COGs
    const BodyState st = BodiesAt(model, params, values);
    mbk->M = MassMatrixOf(model, st);
    mbk->Kp = GravityStiffnessOf(model, st);
  }
  for (size_t p = 0; p < params.size(); ++p) {
    const double v = values[static_cast<Eigen::Index>(p)];
    const int t = params[p].target;
    switch (params[p].kind) {
      case ParameterKind::kStiffness: k[t] = v; break;
      case ParameterKind::kDamping: b[t] = v; break;
      case ParameterKind::kLossFactor: eta[t] = v; break;
      case ParameterKind::kCoupling: coupling[t] = v; break;
      case ParameterKind::kSensorAngle: angle[t] = v; break;
      case ParameterKind::kWindowDecay: mbk->window_decay = v; break;
      case ParameterKind::kBlowAngle: blow(t % 3, t / 3) = v; break;
      case ParameterKind::kBodyMass:
      case ParameterKind::kBodyCog:
      case ParameterKind::kDofPivot:
      case ParameterKind::kDofAxisTurn: break;  // above
      case ParameterKind::kGravityScale: kp_scale = v; break;
    }
  }
  mbk->K = k.asDiagonal();
  for (size_t c = 0; c < model.couplings.size(); ++c) {
    const int i = model.couplings[c].dof_i, j = model.couplings[c].dof_j;
    const double kij = coupling[static_cast<Eigen::Index>(c)] * std::sqrt(std::max(0.0, k[i] * k[j]));
    mbk->K(i, j) += kij;
    mbk->K(j, i) += kij;
  }
  if (model.gravity.include_stiffness) mbk->K += kp_scale * mbk->Kp;
  mbk->B = b.asDiagonal();
  mbk->K_loss = (eta.array() * k.array()).matrix().asDiagonal();
  mbk->hysteretic = (eta.array() != 0.0).any();
  mbk->causal.clear();
  for (int i = 0; i < n; ++i) {
    const CompliantDof& d = model.dofs[static_cast<size_t>(i)];
    if (d.damping_model == DampingModel::kHysteretic && d.reference_hz > 0 && eta[i] != 0.0)
      mbk->causal.push_back(
          {i, k[i], eta[i], 2.0 * std::numbers::pi * d.reference_hz, 2.0 / std::numbers::pi * std::atan(eta[i])});
  }
  mbk->R_sensor = SensorRotation(angle[0], angle[1], angle[2]);
  mbk->D_blow = blow;
}

std::complex<double> Mbk::CausalJoint::Factor(std::complex<double> s) const {
  return std::pow(s / std::complex<double>(0.0, omega_ref), alpha);
}

Eigen::MatrixXcd Mbk::StiffnessAt(std::complex<double> s) const {
  using cd = std::complex<double>;
  Eigen::MatrixXcd Kc = K.cast<cd>() + cd(0, 1) * K_loss.cast<cd>();
  for (const CausalJoint& j : causal) Kc(j.dof, j.dof) += j.k * cd(1.0, j.eta) * (j.Factor(s) - 1.0);
  return Kc;
}

Eigen::MatrixXcd Mbk::StiffnessSlopeAt(std::complex<double> s) const {
  using cd = std::complex<double>;
  Eigen::MatrixXcd dK = Eigen::MatrixXcd::Zero(num_dofs(), num_dofs());
  for (const CausalJoint& j : causal) dK(j.dof, j.dof) = j.alpha * j.k * cd(1.0, j.eta) * j.Factor(s) / s;
  return dK;
}

Eigen::MatrixXcd Mbk::DynamicStiffness(std::complex<double> s) const {
  using cd = std::complex<double>;
  return s * s * M.cast<cd>() + s * B.cast<cd>() + StiffnessAt(s);
}

Mbk AssembleMbk(const ChainModel& model, const std::vector<ParameterInfo>& params, const Eigen::VectorXd& values) {
  Mbk mbk;
  mbk.M = MassMatrix(model);
  mbk.Kp = GravityStiffness(model);
  mbk.G = TipMap(model, model.measurement_point);
  UpdateMbk(model, params, values, &mbk);
  return mbk;
}

namespace {

// What the derivatives of M, B, K depend on at the parameter values: stiffness, loss factor and
// coupling per target, the bodies' masses and COGs, the gravity stiffness scale.
struct DerivativePoint {
  Eigen::VectorXd k, eta, coupling;
  BodyState st;
  double kp_scale = 0.0;
};

DerivativePoint PointAt(const ChainModel& model, const std::vector<ParameterInfo>& params,
                        const Eigen::VectorXd& values) {
  const int n = model.num_dofs();
  DerivativePoint at;
  at.k = at.eta = Eigen::VectorXd::Zero(n);
  at.coupling = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.couplings.size()));
  for (size_t p = 0; p < params.size(); ++p) {
    const double v = values[static_cast<Eigen::Index>(p)];
    if (params[p].kind == ParameterKind::kStiffness) at.k[params[p].target] = v;
    if (params[p].kind == ParameterKind::kLossFactor) at.eta[params[p].target] = v;
    if (params[p].kind == ParameterKind::kCoupling) at.coupling[params[p].target] = v;
  }
  at.st = BodiesAt(model, params, values);
  at.kp_scale = model.gravity.stiffness_scale.start;
  for (size_t p = 0; p < params.size(); ++p)
    if (params[p].kind == ParameterKind::kGravityScale) at.kp_scale = values[static_cast<Eigen::Index>(p)];
  return at;
}

// d/dk_t: the joint's own stiffness, its loss stiffness eta k, and the couplings K_ij = c sqrt(k_i k_j)
// it takes part in.
void StiffnessDerivative(const ChainModel& model, const DerivativePoint& at, int t, MbkDerivative* d) {
  d->dK(t, t) = 1.0;
  d->dK_loss(t, t) = at.eta[t];
  for (size_t c = 0; c < model.couplings.size(); ++c) {
    const int i = model.couplings[c].dof_i, j = model.couplings[c].dof_j;
    if (i != t && j != t) continue;
    const int other = i == t ? j : i;
    const double dkij =
        at.k[t] > 0 ? 0.5 * at.coupling[static_cast<Eigen::Index>(c)] * std::sqrt(at.k[other] / at.k[t]) : 0.0;
    d->dK(i, j) += dkij;
    d->dK(j, i) += dkij;
  }
}

// d/dg_a of body b's COG: d(m Jv^T Jv)/dg_a with dJv/dg_a = columns n_i x e_a (rotations carrying
// the body); Kp is linear in the COG, so its difference quotient over a unit step is exact.
void CogDerivative(const ChainModel& model, const DerivativePoint& at, int t, MbkDerivative* d) {
  const int n = model.num_dofs();
  const int b = t / 3, a = t % 3;
  const double m = at.st.mass[static_cast<size_t>(b)];
  const Eigen::Vector3d& cog = at.st.cog[static_cast<size_t>(b)];
  const Eigen::MatrixXd Jv = LinearDisplacementMap(model, b, cog);
  Eigen::MatrixXd dJ = Eigen::MatrixXd::Zero(3, n);
  for (int i = 0; i < n; ++i) {
    const CompliantDof& dof = model.dofs[static_cast<size_t>(i)];
    if (model.Carries(i, b) && dof.kind == DofKind::kRotation) dJ.col(i) = dof.axis.cross(Eigen::Vector3d::Unit(a));
  }
  d->dM = m * (dJ.transpose() * Jv + Jv.transpose() * dJ);
  if (model.gravity.include_stiffness) {
    const Eigen::Vector3d g1 = cog + Eigen::Vector3d::Unit(a);
    d->dK = at.kp_scale * (BodyGravityStiffness(model, b, m, g1) - BodyGravityStiffness(model, b, m, cog));
  }
}

// d/dc_a of rotation t / 3's pivot: the DOF's column of every carried body's Jv and of G moves by
// -n x e_a (its rotation part stays), so dM = sum_b m_b (dJv^T Jv + Jv^T dJv); Kp is affine in
// the pivot, so its difference quotient over a unit step is exact.
void PivotDerivative(const ChainModel& model, const DerivativePoint& at, int t, MbkDerivative* d) {
  const int n = model.num_dofs();
  const int i = t / 3, a = t % 3;
  const CompliantDof& dof = model.dofs[static_cast<size_t>(i)];
  const Eigen::Vector3d dcol = -dof.axis.cross(Eigen::Vector3d::Unit(a));
  for (int b = 0; b < model.num_bodies(); ++b) {
    if (!model.Carries(i, b)) continue;
    const Eigen::MatrixXd Jv = LinearDisplacementMap(model, b, at.st.cog[static_cast<size_t>(b)]);
    Eigen::MatrixXd dJ = Eigen::MatrixXd::Zero(3, n);
    dJ.col(i) = dcol;
    d->dM += at.st.mass[static_cast<size_t>(b)] * (dJ.transpose() * Jv + Jv.transpose() * dJ);
  }
  if (model.gravity.include_stiffness) {
    ChainModel moved = model;
    moved.dofs[static_cast<size_t>(i)].pivot[a] += 1.0;
    d->dK = at.kp_scale * (GravityStiffnessOf(moved, at.st) - GravityStiffnessOf(model, at.st));
  }
  d->dG = Eigen::MatrixXd::Zero(3, n);
  if (model.measurement_point >= 0 && model.Carries(i, model.point(model.measurement_point).body)) d->dG.col(i) = dcol;
}

// d/dpsi of the turn of DOF t's axis: dn = w x n moves the DOF's column of every carried body's
// Jv (dn x (g - c) for a rotation, dn for a translation), Jw (dn; a translation has none) and of G
// (dn x (P - c), or dn).
void AxisTurnDerivative(const ChainModel& model, const DerivativePoint& at, int t, MbkDerivative* d) {
  const int n = model.num_dofs();
  const CompliantDof& dof = model.dofs[static_cast<size_t>(t)];
  const Eigen::Vector3d dn = dof.turn_about.cross(dof.axis);
  for (int b = 0; b < model.num_bodies(); ++b) {
    if (!model.Carries(t, b)) continue;
    const RigidBody& body = model.bodies[static_cast<size_t>(b)];
    const double m = at.st.mass[static_cast<size_t>(b)];
    const Eigen::Vector3d& cog = at.st.cog[static_cast<size_t>(b)];
    const Eigen::MatrixXd J = BodyJacobian(model, b);
    const Eigen::MatrixXd Jv = LinearDisplacementMap(model, b, cog), Jw = J.bottomRows(3);
    Eigen::MatrixXd dJv = Eigen::MatrixXd::Zero(3, n), dJw = Eigen::MatrixXd::Zero(3, n);
    const bool rotation = dof.kind == DofKind::kRotation;
    dJv.col(t) = rotation ? Eigen::Vector3d(dn.cross(cog - dof.pivot)) : dn;
    if (rotation) dJw.col(t) = dn;
    const Eigen::Matrix3d I = body.inertia * (m / body.mass);
    d->dM += m * (dJv.transpose() * Jv + Jv.transpose() * dJv) + dJw.transpose() * I * Jw + Jw.transpose() * I * dJw;
    if (model.gravity.include_stiffness) d->dK += at.kp_scale * BodyGravityStiffness(model, b, m, cog, t);
  }
  d->dG = Eigen::MatrixXd::Zero(3, n);
  if (model.measurement_point >= 0) {
    const NamedPoint& P = model.point(model.measurement_point);
    if (model.Carries(t, P.body))
      d->dG.col(t) = dof.kind == DofKind::kRotation ? Eigen::Vector3d(dn.cross(P.position - dof.pivot)) : dn;
  }
}

// The derivative of M, B, K, K_loss by one parameter (none by an observation parameter).
MbkDerivative DerivativeBy(const ChainModel& model, const ParameterInfo& param, const DerivativePoint& at) {
  const int n = model.num_dofs();
  MbkDerivative d;
  d.dK = d.dK_loss = d.dB = d.dM = Eigen::MatrixXd::Zero(n, n);
  const int t = param.target;
  d.zero = false;
  switch (param.kind) {
    case ParameterKind::kStiffness: StiffnessDerivative(model, at, t, &d); break;
    case ParameterKind::kDamping: d.dB(t, t) = 1.0; break;
    case ParameterKind::kLossFactor: d.dK_loss(t, t) = at.k[t]; break;
    case ParameterKind::kCoupling: {
      const int i = model.couplings[static_cast<size_t>(t)].dof_i, j = model.couplings[static_cast<size_t>(t)].dof_j;
      const double s = std::sqrt(std::max(0.0, at.k[i] * at.k[j]));
      d.dK(i, j) = d.dK(j, i) = s;
      break;
    }
    case ParameterKind::kSensorAngle:
    case ParameterKind::kWindowDecay:
    case ParameterKind::kBlowAngle: d.zero = true; break;
    case ParameterKind::kGravityScale: d.dK = GravityStiffnessOf(model, at.st); break;
    case ParameterKind::kBodyMass:  // M and Kp are linear in a body's mass
      d.dM = BodyMass(model, t, 1.0, at.st.cog[static_cast<size_t>(t)]);
      if (model.gravity.include_stiffness)
        d.dK = at.kp_scale * BodyGravityStiffness(model, t, 1.0, at.st.cog[static_cast<size_t>(t)]);
      break;
    case ParameterKind::kBodyCog: CogDerivative(model, at, t, &d); break;
    case ParameterKind::kDofPivot: PivotDerivative(model, at, t, &d); break;
    case ParameterKind::kDofAxisTurn: AxisTurnDerivative(model, at, t, &d); break;
  }
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
      if (d.dK(r, c) != 0 || d.dK_loss(r, c) != 0 || d.dB(r, c) != 0 || d.dM(r, c) != 0)
        d.entries.push_back({r, c, d.dK(r, c), d.dK_loss(r, c), d.dB(r, c), d.dM(r, c)});
  return d;
}

}  // namespace

std::vector<MbkDerivative> MbkDerivatives(const ChainModel& model, const std::vector<ParameterInfo>& params,
                                          const Eigen::VectorXd& values) {
  const ChainModel moved = HasGeometryParameters(params) ? WithGeometryAt(model, params, values) : ChainModel();
  const ChainModel& geometry = HasGeometryParameters(params) ? moved : model;
  const DerivativePoint at = PointAt(geometry, params, values);
  std::vector<MbkDerivative> out;
  out.reserve(params.size());
  for (const ParameterInfo& param : params) out.push_back(DerivativeBy(geometry, param, at));
  return out;
}

std::string CheckMbk(const ChainModel& model, const Mbk& mbk) {
  const int n = mbk.num_dofs();
  const double scale = std::max(1e-300, mbk.M.cwiseAbs().maxCoeff());
  if ((mbk.M - mbk.M.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) return "mass matrix is not symmetric";
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(mbk.M);
  const double emin = es.eigenvalues().minCoeff(), emax = es.eigenvalues().maxCoeff();
  if (!(emin > 1e-13 * emax)) {
    // Name the DOF that carries (almost) no inertia: the largest entry of the null vector.
    Eigen::Index dof = 0;
    es.eigenvectors().col(0).cwiseAbs().maxCoeff(&dof);
    return fmt::format(
        "mass matrix is singular or not positive definite (smallest eigenvalue {:.3g}, largest {:.3g}): DOF '{}' "
        "moves (almost) no mass or inertia; check 'moves', the axis and the bodies' masses",
        emin, emax, model.dofs[static_cast<size_t>(dof)].name);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ek(mbk.K, Eigen::EigenvaluesOnly);
  const double kscale = std::max(1e-300, mbk.K.cwiseAbs().maxCoeff());
  if (ek.eigenvalues().minCoeff() < -1e-9 * kscale)
    return fmt::format(
        "stiffness matrix is not positive semi-definite (smallest eigenvalue {:.3g} N m/rad): the "
        "machine is statically unstable (a coupling |c| too large, or gravity stiffness Kp larger "
        "than the joint stiffness)",
        ek.eigenvalues().minCoeff());
  for (int i = 0; i < n; ++i)
    if (mbk.B(i, i) < 0) return fmt::format("damping of DOF '{}' is negative", model.dofs[static_cast<size_t>(i)].name);
  return {};
}

std::string MassMatrixWarning(const ChainModel& model, const Mbk& mbk) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(mbk.M);
  if (es.info() != Eigen::Success) return {};
  const double emin = es.eigenvalues().minCoeff(), emax = es.eigenvalues().maxCoeff();
  if (!(emin > 0) || emin >= 1e-8 * emax) return {};
  // The DOFs that make up the combination without inertia: the large entries of its vector.
  const Eigen::VectorXd v = es.eigenvectors().col(0).cwiseAbs();
  std::vector<std::string> names;
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (v[i] >= 0.25 * v.maxCoeff()) names.push_back("'" + model.dofs[static_cast<size_t>(i)].name + "'");
  std::string who;
  for (size_t i = 0; i < names.size(); ++i) who += (i == 0 ? "" : i + 1 == names.size() ? " and " : ", ") + names[i];
  return fmt::format(
      "mass matrix is nearly singular (smallest eigenvalue {:.3g}, largest {:.3g}): {} {}; expect a spurious, very "
      "high mode and about {:.0f} digits lost in every result",
      emin, emax, names.size() == 1 ? "DOF" : "DOFs",
      who + (names.size() == 1 ? " moves almost no mass or inertia"
                               : " move almost the same way (their difference moves almost no mass)"),
      std::log10(emax / emin));
}

}  // namespace identify
