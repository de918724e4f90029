#include "identify/fit/identification_problem.hpp"

#include <fmt/format.h>
#include <Eigen/Geometry>
#include "identify/common/dense_decompositions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "fit/assignment.hpp"
#include "identify/modal/sensitivity.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

Eigen::Matrix3d Skew(int axis) {
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  const Eigen::Vector3d e = Eigen::Vector3d::Unit(axis);
  S << 0, -e.z(), e.y(), e.z(), 0, -e.x(), -e.y(), e.x(), 0;
  return S;
}

// dR/d(angle about `axis`) for R = Rz(az) Ry(ay) Rx(ax).
Eigen::Matrix3d SensorRotationDerivative(const double angle[3], int axis) {
  const Eigen::Matrix3d Rx = Eigen::AngleAxisd(angle[0], Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(angle[1], Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(angle[2], Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (axis == 0) return Rz * Ry * Rx * Skew(0);
  if (axis == 1) return Rz * Ry * Skew(1) * Rx;
  return Rz * Skew(2) * Ry * Rx;
}

// Entry (a, b) of a machine-frame 3 x 3 matrix (a residue or its derivative) as the test sees
// it: sum_k,m R_ka X_km D_mb (sensor frame R, blow directions D).
cd ObservedEntry(const Eigen::Matrix3d& R, const Eigen::Matrix3d& D, const Eigen::Matrix3cd& X, int a, int b) {
  return (R.col(a).transpose().cast<cd>() * X * D.col(b).cast<cd>())(0, 0);
}

// The machine-frame entries (k, m) of H a channel (a, b) sees, with their weights R_ka D_mb:
// one term for a perfect test, a few for a rotated sensor or tilted blows.
struct Term {
  int k, m;
  double w;
};
std::vector<Term> ObservedTerms(const Eigen::Matrix3d& R, const Eigen::Matrix3d& D, int a, int b) {
  std::vector<Term> t;
  for (int k = 0; k < 3; ++k)
    for (int m = 0; m < 3; ++m)
      if (R(k, a) != 0.0 && D(m, b) != 0.0) t.push_back({k, m, R(k, a) * D(m, b)});
  return t;
}

// The relative step in x of the modal Jacobian's central differences (where a causal joint
// leaves no modal expansion): far above rounding in the residues, far below their curvature.
constexpr double kDifferenceStep = 1e-6;

// The modal Jacobian by central differences in x, each mode followed from its root at ws to the
// perturbed one (so the pairing holds): a causal joint's modes are roots of a nonlinear
// eigenproblem, whose residues' derivatives have no modal expansion. `r` holds the residuals at
// ws; one-sided differences where a perturbed point is not physical, a zero column where neither is.
void ModalJacobianByDifferences(const IdentificationProblem& problem, const FitWorkspace& ws,
                                const ModePairing& pairing, const double* r, Eigen::MatrixXd* J) {
  const int nr = problem.num_modal_residuals();
  J->setZero(nr, problem.num_free());
  const Eigen::VectorXd x0 = problem.XOf(ws.values);
  FitWorkspace w = ws;
  Eigen::VectorXd r_plus(nr), r_minus(nr);
  auto at = [&](const Eigen::VectorXd& x, Eigen::VectorXd* out) {
    w.values = problem.Values(x);
    UpdateMbk(problem.model(), problem.parameters(), w.values, &w.mbk);
    w.solution = ws.solution;
    RefineModes(w.mbk, &w.solution);
    if (!w.solution.ok()) return false;
    problem.ModalResiduals(w, pairing, out->data(), nullptr);
    return true;
  };
  const Eigen::Map<const Eigen::VectorXd> r0(r, nr);
  for (int q = 0; q < problem.num_free(); ++q) {
    const double h = kDifferenceStep * std::max(1.0, std::abs(x0[q]));
    Eigen::VectorXd xp = x0, xm = x0;
    xp[q] += h;
    xm[q] -= h;
    const bool ok_p = at(xp, &r_plus), ok_m = at(xm, &r_minus);
    if (ok_p && ok_m)
      J->col(q) = (r_plus - r_minus) / (2 * h);
    else if (ok_p)
      J->col(q) = (r_plus - r0) / h;
    else if (ok_m)
      J->col(q) = (r0 - r_minus) / h;
  }
}

// What the analytic modal Jacobian needs at a workspace, once for every mode: the derivatives of
// M, B, K and of the poles with respect to the machine's parameters, dp/dx, the sensor angles.
struct ModalDerivatives {
  std::vector<MbkDerivative> dZ;
  Eigen::MatrixXcd ds;
  Eigen::VectorXd dpdx;
  double angle[3] = {0, 0, 0};
};

// One measured mode's residual scale: sqrt(weight) of each kind and the mode's uncertainties.
struct ModeScale {
  double wf, wz, wr;
  double sigma_lnf, sigma_lnzeta, sigma_residue;
};

// The Jacobian rows (from `row`) of a measured mode paired with model pole j (observed pole s,
// residue `res`): frequency, damping, then the residue at each channel.
void ModeJacobian(const IdentificationProblem& problem, const FitWorkspace& ws, const ModalDerivatives& d, int j, cd s,
                  const Eigen::Matrix3cd& res, const ModeScale& sc, int row, Eigen::MatrixXd* J) {
  const double abs_s = std::abs(s);
  const std::vector<Eigen::Matrix3cd> dres = ResidueDerivatives(ws.mbk, ws.solution, d.dZ, j);
  const auto& channels = problem.data().channels;
  for (int q = 0; q < problem.num_free(); ++q) {
    const int p = problem.free()[static_cast<size_t>(q)];
    const ParameterInfo& info = problem.parameters()[static_cast<size_t>(p)];
    cd dsq = 0;  // d s_obs / dp
    Eigen::Matrix3cd dR = Eigen::Matrix3cd::Zero();
    Eigen::Matrix3d dRot = Eigen::Matrix3d::Zero(), dD = Eigen::Matrix3d::Zero();
    if (info.kind == ParameterKind::kWindowDecay) {
      dsq = -1.0;
    } else if (info.kind == ParameterKind::kSensorAngle) {
      dRot = SensorRotationDerivative(d.angle, info.target);
    } else if (info.kind == ParameterKind::kBlowAngle) {
      dD(info.target % 3, info.target / 3) = 1.0;
    } else {
      dsq = d.ds(j, p);
      dR = dres[static_cast<size_t>(p)];
    }
    const double dlnabs = (std::conj(s) * dsq).real() / (abs_s * abs_s);
    const double dlnf = dlnabs;
    const double dlnzeta = dsq.real() / s.real() - dlnabs;
    (*J)(row + 0, q) = sc.wf * dlnf / sc.sigma_lnf * d.dpdx[q];
    (*J)(row + 1, q) = sc.wz * dlnzeta / sc.sigma_lnzeta * d.dpdx[q];
    for (size_t c = 0; c < channels.size(); ++c) {
      const FitChannel& ch = channels[c];
      cd de = ObservedEntry(ws.mbk.R_sensor, ws.mbk.D_blow, dR, ch.response, ch.excitation);
      if (info.kind == ParameterKind::kSensorAngle)
        de = ObservedEntry(dRot, ws.mbk.D_blow, res, ch.response, ch.excitation);
      else if (info.kind == ParameterKind::kBlowAngle)
        de = ObservedEntry(ws.mbk.R_sensor, dD, res, ch.response, ch.excitation);
      de *= sc.wr / sc.sigma_residue * d.dpdx[q];
      (*J)(row + 2 + 2 * static_cast<int>(c), q) = de.real();
      (*J)(row + 3 + 2 * static_cast<int>(c), q) = de.imag();
    }
  }
}

// X(s) = Z(s)^-1 G^T (n x 3) per line, stored as a (3 n) x L matrix (entry q * 3 + b: DOF q,
// force direction b), and the receptance H = G X (lines x 9), by direct solution of Z(s).
void DirectTransferColumns(const Mbk& mbk, const Eigen::VectorXcd& s, Eigen::MatrixXcd* X, ReceptanceMatrix* H) {
  const int n = mbk.num_dofs(), L = static_cast<int>(s.size());
  X->resize(3 * n, L);
  H->resize(L, 9);
  const Eigen::MatrixXcd Gt = mbk.G.transpose().cast<cd>(), G = mbk.G.cast<cd>();
  Eigen::MatrixXcd Xl(n, 3);
  Eigen::Matrix3cd Hl;
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu(n);
  for (int l = 0; l < L; ++l) {
    lu.compute(mbk.DynamicStiffness(s[l]));
    Xl.noalias() = lu.solve(Gt);
    Hl.noalias() = G * Xl;
    for (int q = 0; q < n; ++q)
      for (int b = 0; b < 3; ++b) (*X)(3 * q + b, l) = Xl(q, b);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) (*H)(l, 3 * a + b) = Hl(a, b);
  }
}

// The same X by modal superposition, transposed (lines x 3 n, entry 3 q + b):
// sum_j psi_j U_j^T / (a_j (s - s_j)), each column a sum of the poles' line factors (the inner
// dimension, 2 n, is too small for a matrix product to pay).
Eigen::MatrixXcd ModalTransferRows(const ModalSolution& solution, int n, const Eigen::VectorXcd& s) {
  const int L = static_cast<int>(s.size()), P = solution.num_poles();
  Eigen::MatrixXcd out = Eigen::MatrixXcd::Zero(L, 3 * n);
  Eigen::ArrayXcd inv(L);
  for (int j = 0; j < P; ++j) {
    for (int l = 0; l < L; ++l) {
      const cd d = s[l] - solution.s[j];  // 1 / d without the library's rescaling: |d| is far from over- or underflow
      inv[l] = std::conj(d) / std::norm(d);
    }
    for (int q = 0; q < n; ++q)
      for (int b = 0; b < 3; ++b)
        out.col(3 * q + b).array() += (solution.U(q, j) * solution.psi(b, j) / solution.a[j]) * inv;
  }
  return out;
}

// A window decay left in accelerance data shows in the receptance as (s / i w)^p H(s): the
// acceleration of the windowed response is s^2 H(s), divided by -(w^2) on conversion. The
// factor per line, and its derivative with respect to the decay sigma.
struct WindowFactor {
  Eigen::VectorXcd factor, dfactor;
};

WindowFactor WindowFactorAt(const FitData& data, const Eigen::VectorXcd& s, double sigma_decay) {
  const int L = data.num_lines(), power = data.window_power;
  WindowFactor w{Eigen::VectorXcd::Ones(L), Eigen::VectorXcd::Zero(L)};
  if (sigma_decay != 0.0 && power > 0) {
    for (int l = 0; l < L; ++l) {
      const cd iw(0, data.omega[l]);
      w.factor[l] = std::pow(s[l] / iw, power);
      w.dfactor[l] = static_cast<double>(power) * std::pow(s[l] / iw, power - 1) / iw;
    }
  }
  return w;
}

// The observed receptance of a channel at line l: its machine-frame terms of H.
cd ObservedAt(const ReceptanceMatrix& H, const std::vector<Term>& terms, int l) {
  cd h = 0;
  for (const Term& t : terms) h += t.w * H(l, 3 * t.k + t.m);
  return h;
}

// A causal joint's entry k (1 + i eta) phi(s), phi = (s / i w_ref)^alpha(eta), differs from the
// frozen k (1 + i eta) that MbkDerivatives differentiates: per line, what to add to its dZ_tt
// for k_t, for eta_t (alpha' = 2 / (pi (1 + eta^2))), and for the window decay (dK/ds).
struct CausalLine {
  cd dk, deta, ds;
};

std::vector<std::vector<CausalLine>> CausalLines(const Mbk& mbk, const Eigen::VectorXcd& s) {
  const size_t L = static_cast<size_t>(s.size());
  std::vector<std::vector<CausalLine>> causal(mbk.causal.size(), std::vector<CausalLine>(L));
  for (size_t c = 0; c < mbk.causal.size(); ++c) {
    const Mbk::CausalJoint& cj = mbk.causal[c];
    const cd one_i_eta(1.0, cj.eta);
    const double dalpha = 2.0 / (std::numbers::pi * (1.0 + cj.eta * cj.eta));
    for (size_t l = 0; l < L; ++l) {
      const cd sl = s[static_cast<Eigen::Index>(l)];
      const cd phi = cj.Factor(sl), lnr = std::log(sl / cd(0.0, cj.omega_ref));
      causal[c][l] = {one_i_eta * (phi - 1.0), cj.k * (cd(0, 1) * (phi - 1.0) + one_i_eta * phi * lnr * dalpha),
                      cj.alpha * cj.k * one_i_eta * phi / sl};
    }
  }
  return causal;
}

// X^T (lines x 3 n) as the test sees it along the axes of T (the sensor's R, or the blows' D):
// column 3 q + a is sum_k T(k, a) X^T(3 q + k).
Eigen::MatrixXcd ObservedColumns(const Eigen::MatrixXcd& Xt, const Eigen::Matrix3d& T, int n) {
  if (T.isIdentity(0.0)) return Xt;
  Eigen::MatrixXcd out = Eigen::MatrixXcd::Zero(Xt.rows(), 3 * n);
  for (int q = 0; q < n; ++q)
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < 3; ++k)
        if (T(k, a) != 0.0) out.col(3 * q + a) += T(k, a) * Xt.col(3 * q + k);
  return out;
}

// What every column of the receptance Jacobian reads. dH_obs = R^T dH D = -(R^T X^T) dZ (X D),
// so a rotated sensor or tilted blows cost nothing: XR and XD are X seen along them, transposed
// (lines x 3 n) so that each entry's column runs over the lines and is worked on as one array.
struct ReceptanceJacobianContext {
  const IdentificationProblem& problem;
  const FitWorkspace& ws;
  const Eigen::ArrayXcd& s;
  const Eigen::ArrayXcd& s2;  // s^2
  const Eigen::MatrixXcd& XR;
  const Eigen::MatrixXcd& XD;
  const std::vector<std::vector<CausalLine>>& causal;
  const std::vector<std::vector<Term>>& terms;  // per channel
  const WindowFactor& window;
  const std::vector<MbkDerivative>& dZ;
  const Eigen::VectorXd& dpdx;
  const double* angle;
  const Eigen::ArrayXXd& scale;  // lines x channels: sqrt(a3 rho_c) / sigma_c(w)
};

// dZ/dp of a machine parameter as entries k + i k_loss + s b + s^2 m; the window decay's is
// dZ/ds = 2 s M + B + dK/ds (the causal joints' dK/ds added per line).
std::vector<MbkDerivative::Entry> MachineEntries(const Mbk& mbk, const ParameterInfo& info,
                                                 const std::vector<MbkDerivative::Entry>& entries) {
  if (info.kind != ParameterKind::kWindowDecay) return entries;
  std::vector<MbkDerivative::Entry> out;
  const int n = mbk.num_dofs();
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
      if (mbk.M(r, c) != 0 || mbk.B(r, c) != 0) out.push_back({r, c, mbk.B(r, c), 0.0, 2.0 * mbk.M(r, c), 0.0});
  return out;
}

// dH_obs / dp over all lines for each channel (sensor axis a, nominal force direction b), p a
// parameter of the machine (or the window decay): one column of `d` per channel.
void MachineDerivative(const ReceptanceJacobianContext& ctx, const ParameterInfo& info,
                       const std::vector<MbkDerivative::Entry>& entries, const Eigen::MatrixXd& dG,
                       Eigen::ArrayXXcd* d) {
  const Mbk& mbk = ctx.ws.mbk;
  const auto& channels = ctx.problem.data().channels;
  const int n = mbk.num_dofs(), C = static_cast<int>(channels.size());
  d->setZero(ctx.s.size(), C);
  Eigen::ArrayXcd coef, wb[3];
  for (const auto& e : MachineEntries(mbk, info, entries)) {
    coef = cd(e.dk, e.dk_loss) + e.db * ctx.s + e.dm * ctx.s2;
    bool made[3] = {false, false, false};
    for (int c = 0; c < C; ++c) {
      const int a = channels[static_cast<size_t>(c)].response, b = channels[static_cast<size_t>(c)].excitation;
      if (!made[b]) {  // shared by the channels of one blow direction
        wb[b] = coef * ctx.XD.col(3 * e.col + b).array();
        made[b] = true;
      }
      d->col(c) -= ctx.XR.col(3 * e.row + a).array() * wb[b];
    }
  }
  if (dG.size()) {  // H = G Z^-1 G^T with G moving: + R^T (dG X + X^T dG^T) D
    const Eigen::Matrix3d& R = mbk.R_sensor;
    const Eigen::Matrix3d& D = mbk.D_blow;
    for (int c = 0; c < C; ++c) {
      const int a = channels[static_cast<size_t>(c)].response, b = channels[static_cast<size_t>(c)].excitation;
      for (int q = 0; q < n; ++q) {
        const double rg = R.col(a).dot(dG.col(q)), gd = D.col(b).dot(dG.col(q));
        if (rg != 0.0) d->col(c) += rg * ctx.XD.col(3 * q + b).array();
        if (gd != 0.0) d->col(c) += gd * ctx.XR.col(3 * q + a).array();
      }
    }
  }
  for (size_t c2 = 0; c2 < ctx.causal.size(); ++c2) {
    const int t = mbk.causal[c2].dof;
    const bool own = info.target == t;
    if (info.kind != ParameterKind::kWindowDecay &&
        !(own && (info.kind == ParameterKind::kStiffness || info.kind == ParameterKind::kLossFactor)))
      continue;
    for (int l = 0; l < d->rows(); ++l) {
      const CausalLine& cl = ctx.causal[c2][static_cast<size_t>(l)];
      const cd dz = info.kind == ParameterKind::kWindowDecay ? cl.ds
                    : info.kind == ParameterKind::kStiffness ? cl.dk
                                                             : cl.deta;
      for (int c = 0; c < C; ++c) {
        const int a = channels[static_cast<size_t>(c)].response, b = channels[static_cast<size_t>(c)].excitation;
        (*d)(l, c) -= dz * ctx.XR(l, 3 * t + a) * ctx.XD(l, 3 * t + b);
      }
    }
  }
}

// Column q of the receptance Jacobian: the real and imaginary parts of a channel's derivatives lie
// next to each other, line after line, as a complex vector does in memory.
void ReceptanceJacobianColumn(const ReceptanceJacobianContext& ctx, int q, Eigen::MatrixXd* J) {
  const IdentificationProblem& problem = ctx.problem;
  const auto& channels = problem.data().channels;
  const int L = problem.data().num_lines(), C = problem.data().num_channels();
  const Eigen::Matrix3d& R = ctx.ws.mbk.R_sensor;
  const Eigen::Matrix3d& D = ctx.ws.mbk.D_blow;
  const ReceptanceMatrix& H = ctx.ws.H;
  const int p = problem.free()[static_cast<size_t>(q)];
  const ParameterInfo& info = problem.parameters()[static_cast<size_t>(p)];
  const bool observation_only = info.kind == ParameterKind::kSensorAngle || info.kind == ParameterKind::kBlowAngle;
  Eigen::ArrayXXcd d(L, C);
  if (observation_only) {
    // The terms of d(R^T H D) = dR^T H D or R^T H dD.
    const Eigen::Matrix3d dRot = info.kind == ParameterKind::kSensorAngle
                                     ? SensorRotationDerivative(ctx.angle, info.target)
                                     : Eigen::Matrix3d::Zero();
    Eigen::Matrix3d dD = Eigen::Matrix3d::Zero();
    if (info.kind == ParameterKind::kBlowAngle) dD(info.target % 3, info.target / 3) = 1.0;
    for (int c = 0; c < C; ++c) {
      const std::vector<Term> dterms = ObservedTerms(
          info.kind == ParameterKind::kSensorAngle ? dRot : R, info.kind == ParameterKind::kBlowAngle ? dD : D,
          channels[static_cast<size_t>(c)].response, channels[static_cast<size_t>(c)].excitation);
      for (int l = 0; l < L; ++l) d(l, c) = ObservedAt(H, dterms, l);
    }
  } else {
    MachineDerivative(ctx, info, ctx.dZ[static_cast<size_t>(p)].entries, ctx.dZ[static_cast<size_t>(p)].dG, &d);
  }
  const int power = problem.data().window_power;
  for (int c = 0; c < C; ++c) {
    Eigen::ArrayXcd dc = d.col(c) * ctx.window.factor.array();
    if (info.kind == ParameterKind::kWindowDecay && power > 0)  // the factor's own derivative
      for (int l = 0; l < L; ++l) dc[l] += ctx.window.dfactor[l] * ObservedAt(H, ctx.terms[static_cast<size_t>(c)], l);
    Eigen::Map<Eigen::ArrayXcd>(reinterpret_cast<cd*>(J->col(q).data() + 2 * c * L), L) =
        dc * (ctx.scale.col(c) * ctx.dpdx[q]);
  }
}

}  // namespace

IdentificationProblem::IdentificationProblem(const ChainModel& model, const FitData& data, ObjectiveWeights weights,
                                             ModalUncertaintyFloor floors)
    : model_(model), data_(data), weights_(weights), floors_(floors), params_(ListParameters(model)) {
  fixed_values_ = StartValues(params_);
  // A parameter whose bounds leave it no room is fixed, whatever its flag says.
  for (size_t p = 0; p < params_.size(); ++p)
    if (!params_[p].spec.fixed && params_[p].spec.upper > params_[p].spec.lower) free_.push_back(static_cast<int>(p));
  lower_x_.resize(num_free());
  upper_x_.resize(num_free());
  for (int q = 0; q < num_free(); ++q) {
    const ParameterSpec& s = params_[static_cast<size_t>(free_[static_cast<size_t>(q)])].spec;
    const bool lg = params_[static_cast<size_t>(free_[static_cast<size_t>(q)])].log_scale;
    lower_x_[q] = lg ? std::log(s.lower) : s.lower;
    upper_x_[q] = lg ? std::log(s.upper) : s.upper;
  }
  for (const MeasuredMode& m : data_.modes) {
    sigma_lnf_.push_back(std::max(m.f_hz_std / m.f_hz, floors_.frequency));
    sigma_lnzeta_.push_back(std::max(m.zeta_std / std::max(m.zeta, 1e-6), floors_.damping));
    sigma_residue_.push_back(std::max(floors_.residue * m.residues.norm(), 1e-300));
  }
}

std::vector<std::string> IdentificationProblem::free_names() const {
  std::vector<std::string> out;
  for (int p : free_) out.push_back(params_[static_cast<size_t>(p)].name);
  return out;
}

Eigen::VectorXd IdentificationProblem::StartX() const {
  Eigen::VectorXd x(num_free());
  for (int q = 0; q < num_free(); ++q) {
    const ParameterInfo& p = params_[static_cast<size_t>(free_[static_cast<size_t>(q)])];
    x[q] = p.log_scale ? std::log(p.spec.start) : p.spec.start;
  }
  return x;
}

Eigen::VectorXd IdentificationProblem::Values(const Eigen::VectorXd& x) const {
  Eigen::VectorXd v = fixed_values_;
  for (int q = 0; q < num_free(); ++q) {
    const int p = free_[static_cast<size_t>(q)];
    v[p] = params_[static_cast<size_t>(p)].log_scale ? std::exp(x[q]) : x[q];
  }
  return v;
}

Eigen::VectorXd IdentificationProblem::XOf(const Eigen::VectorXd& values) const {
  Eigen::VectorXd x(num_free());
  for (int q = 0; q < num_free(); ++q) {
    const int p = free_[static_cast<size_t>(q)];
    x[q] = params_[static_cast<size_t>(p)].log_scale ? std::log(values[p]) : values[p];
  }
  return x;
}

void IdentificationProblem::SensorAngles(const Eigen::VectorXd& values, double angle[3]) const {
  for (size_t p = 0; p < params_.size(); ++p)
    if (params_[p].kind == ParameterKind::kSensorAngle) angle[params_[p].target] = values[static_cast<Eigen::Index>(p)];
}

Eigen::VectorXd IdentificationProblem::ValueDerivative(const Eigen::VectorXd& x) const {
  Eigen::VectorXd d(num_free());
  for (int q = 0; q < num_free(); ++q)
    d[q] = params_[static_cast<size_t>(free_[static_cast<size_t>(q)])].log_scale ? std::exp(x[q]) : 1.0;
  return d;
}

FitWorkspace IdentificationProblem::MakeWorkspace() const {
  FitWorkspace ws;
  ws.values = fixed_values_;
  ws.mbk = AssembleMbk(model_, params_, fixed_values_);
  return ws;
}

bool IdentificationProblem::Evaluate(const Eigen::VectorXd& x, FitWorkspace* ws) const {
  ws->ok = false;
  if (!x.allFinite()) {
    ws->failure = "parameters not finite";
    return false;
  }
  ws->values = Values(x);
  UpdateMbk(model_, params_, ws->values, &ws->mbk);
  ws->solution = ComputePoles(ws->mbk);
  if (!ws->solution.ok()) {
    ws->failure = ws->solution.message.empty() ? ToString(ws->solution.status) : ws->solution.message;
    return false;
  }
  // Every pole must decay, beyond rounding: the eigen-solver leaves an undamped mode's real
  // part at +-1e-16 |s|, which must not decide between "stable" and "unstable". A pole at 0
  // (a DOF without stiffness, with a damper) is a rigid-body motion: its receptance is finite
  // for w > 0 and the pairing leaves it out (it is real).
  const double smax = ws->solution.s.size() ? ws->solution.s.cwiseAbs().maxCoeff() : 0.0;
  for (int j : ws->solution.modes) {
    const std::complex<double> s = ws->solution.s[j];
    if (std::abs(s) <= 1e-10 * smax) continue;
    if (s.real() > 1e-9 * std::abs(s)) {
      ws->failure = "unstable pole (the stiffness matrix is not positive definite)";
      return false;
    }
    if (!(-s.real() > 1e-9 * std::abs(s))) {
      ws->failure = fmt::format(
          "the mode at {:.6g} Hz is undamped (no damper or loss factor acts on it): its receptance is infinite at "
          "that frequency and cannot be fitted to measured FRFs; give the DOFs it moves a damping to fit",
          NaturalFrequencyHz(s));
      return false;
    }
  }
  ws->ok = true;
  return true;
}

std::complex<double> IdentificationProblem::ObservedPole(const FitWorkspace& ws, int pole) const {
  return ws.solution.s[pole] - ws.mbk.window_decay;
}

Eigen::VectorXcd IdentificationProblem::ModelResidues(const FitWorkspace& ws, int pole) const {
  const Eigen::Matrix3cd res = Residue(ws.solution, pole);
  Eigen::VectorXcd r(data_.num_channels());
  for (int c = 0; c < data_.num_channels(); ++c)
    r[c] = ObservedEntry(ws.mbk.R_sensor, ws.mbk.D_blow, res, data_.channels[static_cast<size_t>(c)].response,
                         data_.channels[static_cast<size_t>(c)].excitation);
  return r;
}

ModePairing IdentificationProblem::PairModes(const FitWorkspace& ws) const {
  const int m = static_cast<int>(data_.modes.size());
  ModePairing pairing;
  pairing.model_pole.assign(static_cast<size_t>(m), -1);
  pairing.mac.assign(static_cast<size_t>(m), 0.0);
  std::vector<int> candidates;
  for (int j : ws.solution.modes)
    if (ws.solution.s[j].imag() > 0) candidates.push_back(j);
  if (m == 0 || candidates.empty()) return pairing;
  const int n = static_cast<int>(candidates.size());
  // Cost of a pair: the objective's own modal terms for that pair (frequency, damping and
  // residue residuals squared), so that the pairing is the one that minimises the objective;
  // any other rule (frequency order, a separate MAC criterion) can pair two close modes crosswise
  // and leave the optimiser in a false minimum where the model's modes cross.
  Eigen::MatrixXd cost(m, n), mac(m, n);
  std::vector<Eigen::VectorXcd> model_res(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) model_res[static_cast<size_t>(k)] = ModelResidues(ws, candidates[static_cast<size_t>(k)]);
  const double wf = std::sqrt(weights_.frequency), wz = std::sqrt(weights_.damping), wr = std::sqrt(weights_.residue);
  for (int i = 0; i < m; ++i) {
    const MeasuredMode& mm = data_.modes[static_cast<size_t>(i)];
    for (int k = 0; k < n; ++k) {
      const cd s = ObservedPole(ws, candidates[static_cast<size_t>(k)]);
      const double abs_s = std::abs(s);
      const double rf = wf * std::log(abs_s / (2 * std::numbers::pi) / mm.f_hz) / sigma_lnf_[static_cast<size_t>(i)];
      const double rz = wz * std::log(std::max(-s.real() / abs_s, 1e-9) / std::max(mm.zeta, 1e-9)) /
                        sigma_lnzeta_[static_cast<size_t>(i)];
      const Eigen::VectorXcd& a = model_res[static_cast<size_t>(k)];
      const double rr = wr * (a - mm.residues).norm() / sigma_residue_[static_cast<size_t>(i)];
      mac(i, k) = ModalAssuranceCriterion(a, mm.residues);
      cost(i, k) = rf * rf + rz * rz + rr * rr;
    }
  }
  const std::vector<int> assign = internal::MinimumCostAssignment(cost);
  for (int i = 0; i < m; ++i) {
    const int k = assign[static_cast<size_t>(i)];
    if (k >= 0) {
      pairing.model_pole[static_cast<size_t>(i)] = candidates[static_cast<size_t>(k)];
      pairing.mac[static_cast<size_t>(i)] = mac(i, k);
    }
  }
  return pairing;
}

void IdentificationProblem::ModalResiduals(const FitWorkspace& ws, const ModePairing& pairing, double* r,
                                           Eigen::MatrixXd* J) const {
  const int m = static_cast<int>(data_.modes.size());
  const int C = data_.num_channels();
  const int per_mode = 2 + 2 * C;
  if (J && ws.mbk.frequency_dependent()) {
    // The residuals analytic, the Jacobian by differences (the receptance's stays analytic).
    ModalResiduals(ws, pairing, r, nullptr);
    ModalJacobianByDifferences(*this, ws, pairing, r, J);
    return;
  }
  if (J) J->setZero(num_modal_residuals(), num_free());

  // Derivatives of poles and residues with respect to the machine's parameters.
  ModalDerivatives d;
  if (J) {
    d.dZ = MbkDerivatives(model_, params_, ws.values);
    d.ds = PoleDerivatives(ws.mbk, ws.solution, d.dZ);
    d.dpdx = ValueDerivative(XOf(ws.values));
    SensorAngles(ws.values, d.angle);
  }
  const double wf = std::sqrt(weights_.frequency), wz = std::sqrt(weights_.damping), wr = std::sqrt(weights_.residue);

  for (int i = 0; i < m; ++i) {
    double* ri = r + i * per_mode;
    const MeasuredMode& mm = data_.modes[static_cast<size_t>(i)];
    const int j = pairing.model_pole[static_cast<size_t>(i)];
    if (j < 0) {  // no model mode for this measured mode: a fixed penalty, no gradient
      ri[0] = wf * kUnpairedPenalty;
      for (int k = 1; k < per_mode; ++k) ri[k] = 0.0;
      continue;
    }
    const ModeScale sc{wf,
                       wz,
                       wr,
                       sigma_lnf_[static_cast<size_t>(i)],
                       sigma_lnzeta_[static_cast<size_t>(i)],
                       sigma_residue_[static_cast<size_t>(i)]};
    const cd s = ObservedPole(ws, j);
    const double abs_s = std::abs(s);
    const double f = abs_s / (2 * std::numbers::pi);
    const double zeta = std::max(-s.real() / abs_s, 1e-9);
    ri[0] = wf * std::log(f / mm.f_hz) / sc.sigma_lnf;
    ri[1] = wz * std::log(zeta / std::max(mm.zeta, 1e-9)) / sc.sigma_lnzeta;
    const Eigen::Matrix3cd res = Residue(ws.solution, j);
    for (int c = 0; c < C; ++c) {
      const FitChannel& ch = data_.channels[static_cast<size_t>(c)];
      const cd e = (ObservedEntry(ws.mbk.R_sensor, ws.mbk.D_blow, res, ch.response, ch.excitation) - mm.residues[c]) /
                   sc.sigma_residue;
      ri[2 + 2 * c] = wr * e.real();
      ri[3 + 2 * c] = wr * e.imag();
    }
    if (J) ModeJacobian(*this, ws, d, j, s, res, sc, i * per_mode, J);
  }
}

void IdentificationProblem::ReceptanceResiduals(const FitWorkspace& ws, double* r, Eigen::MatrixXd* J) const {
  const int L = data_.num_lines(), C = data_.num_channels(), nq = num_free();
  const int n = ws.mbk.num_dofs();
  const double sigma_decay = ws.mbk.window_decay;
  const Eigen::VectorXcd s = (cd(0, 1) * data_.omega.cast<cd>()).array() + sigma_decay;
  // X(s) = Z(s)^-1 G^T: by direct solution where a causal joint makes K depend on s (no finite
  // modal sum is exact then), else from the modes, later and only if J is wanted.
  const bool direct = ws.mbk.frequency_dependent();
  Eigen::MatrixXcd X;
  if (direct)
    DirectTransferColumns(ws.mbk, s, &X, &ws.H);
  else
    ModalTransfer(ws.solution, s, &ws.H);
  const ReceptanceMatrix& H = ws.H;
  const Eigen::Matrix3d& R = ws.mbk.R_sensor;
  const Eigen::Matrix3d& D = ws.mbk.D_blow;
  std::vector<std::vector<Term>> terms(static_cast<size_t>(C));
  for (int c = 0; c < C; ++c)
    terms[static_cast<size_t>(c)] = ObservedTerms(R, D, data_.channels[static_cast<size_t>(c)].response,
                                                  data_.channels[static_cast<size_t>(c)].excitation);
  const WindowFactor window = WindowFactorAt(data_, s, sigma_decay);
  for (int c = 0; c < C; ++c) {
    const FitChannel& ch = data_.channels[static_cast<size_t>(c)];
    const double w = std::sqrt(weights_.receptance * ch.weight);
    double* rc = r + 2 * c * L;
    for (int l = 0; l < L; ++l) {
      const cd h = ObservedAt(H, terms[static_cast<size_t>(c)], l) * window.factor[l];
      const double scale = w / ch.sigma[l];
      rc[2 * l] = scale * (h.real() - ch.H[l].real());
      rc[2 * l + 1] = scale * (h.imag() - ch.H[l].imag());
    }
  }
  if (!J) return;
  J->resize(num_receptance_residuals(), nq);  // every entry is written below

  const std::vector<std::vector<CausalLine>> causal = CausalLines(ws.mbk, s);
  const Eigen::MatrixXcd Xt = direct ? Eigen::MatrixXcd(X.transpose()) : ModalTransferRows(ws.solution, n, s);
  const Eigen::MatrixXcd XR = ObservedColumns(Xt, R, n), XD = ObservedColumns(Xt, D, n);
  const std::vector<MbkDerivative> dZ = MbkDerivatives(model_, params_, ws.values);
  const Eigen::VectorXd dpdx = ValueDerivative(XOf(ws.values));
  double angle[3] = {0, 0, 0};
  SensorAngles(ws.values, angle);
  Eigen::ArrayXXd scale(L, C);
  for (int c = 0; c < C; ++c)
    scale.col(c) = std::sqrt(weights_.receptance * data_.channels[static_cast<size_t>(c)].weight) /
                   data_.channels[static_cast<size_t>(c)].sigma.array();
  const Eigen::ArrayXcd sa = s.array(), s2 = sa.square();
  const ReceptanceJacobianContext ctx{*this, ws, sa, s2, XR, XD, causal, terms, window, dZ, dpdx, angle, scale};
  for (int q = 0; q < nq; ++q) ReceptanceJacobianColumn(ctx, q, J);
}

double IdentificationProblem::Objective(const Eigen::VectorXd& x, bool with_receptance, FitWorkspace* ws) const {
  if (!Evaluate(x, ws)) return std::numeric_limits<double>::infinity();
  const ModePairing pairing = PairModes(*ws);
  Eigen::VectorXd r(num_modal_residuals());
  ModalResiduals(*ws, pairing, r.data(), nullptr);
  double total = r.squaredNorm();
  if (with_receptance) {
    Eigen::VectorXd rh(num_receptance_residuals());
    ReceptanceResiduals(*ws, rh.data(), nullptr);
    total += rh.squaredNorm();
  }
  return std::isfinite(total) ? total : std::numeric_limits<double>::infinity();
}

Eigen::MatrixXcd IdentificationProblem::ModelReceptanceAt(const FitWorkspace& ws, const Eigen::VectorXd& omega) const {
  const ReceptanceMatrix H = ObservedReceptance(ws.mbk, ws.solution, omega, data_.window_power);
  Eigen::MatrixXcd out(omega.size(), data_.num_channels());
  for (int c = 0; c < data_.num_channels(); ++c)
    out.col(c) =
        H.col(3 * data_.channels[static_cast<size_t>(c)].response + data_.channels[static_cast<size_t>(c)].excitation);
  return out;
}

Eigen::MatrixXcd IdentificationProblem::ModelReceptance(const FitWorkspace& ws) const {
  return ModelReceptanceAt(ws, data_.omega);
}

ObjectiveWeights ObjectiveWeightsOf(const FitData& data, const std::optional<ObjectiveWeights>& override) {
  if (override) return *override;
  const FitSettings& s = data.settings;
  return {s.weight_frequency, s.weight_damping, s.weight_receptance, s.weight_residue};
}

}  // namespace identify
