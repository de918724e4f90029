#include "identify/modal/poles.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include "identify/common/dense_decompositions.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

// Poles closer than this (relative to the largest |s|) are one repeated pole, whose mode shapes
// are made orthogonal.
constexpr double kRepeatedPole = 1e-6;
// Keeps the balancing scale finite for a zero stiffness.
constexpr double kStiffnessFloor = 1e-300;

// z_i^T A z_j with A = [[0, M], [M, B]] and z = [s U; U]: the bilinear form that makes the
// state-space modes orthogonal; its diagonal is a_j.
cd StateForm(const Eigen::MatrixXd& M, const Eigen::MatrixXd& B, cd si, const Eigen::VectorXcd& ui, cd sj,
             const Eigen::VectorXcd& uj) {
  const cd uMu = ui.transpose() * (M.cast<cd>() * uj);
  const cd uBu = ui.transpose() * (B.cast<cd>() * uj);
  return (si + sj) * uMu + uBu;
}

}  // namespace

const char* ToString(ModalStatus s) {
  switch (s) {
    case ModalStatus::kSuccess: return "success";
    case ModalStatus::kNumericalIssue: return "numerical issue";
    case ModalStatus::kNoConvergence: return "no convergence";
    case ModalStatus::kDefective: return "defective";
  }
  return "?";
}

double NaturalFrequencyHz(cd s) { return std::abs(s) / (2.0 * std::numbers::pi); }
double DampingRatio(cd s) { return std::abs(s) > 0 ? -s.real() / std::abs(s) : 1.0; }

double ModalAssuranceCriterion(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) {
  const double d = a.squaredNorm() * b.squaredNorm();
  return d > 0 ? std::norm(a.dot(b)) / d : 0.0;
}

namespace {

// Null vector of Z(s) = s^2 M + s B + K by two steps of inverse iteration: Z is singular to
// working precision at an eigenvalue, so the LU solve amplifies its null direction.
Eigen::VectorXcd NullVector(const Eigen::MatrixXcd& Z) {
  const Eigen::Index n = Z.rows();
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu(Z);
  Eigen::VectorXcd u = Eigen::VectorXcd::Ones(n);
  for (Eigen::Index i = 0; i < n; ++i) u[i] += 0.1 * static_cast<double>(i);  // not orthogonal to anything
  for (int it = 0; it < 2; ++it) {
    u = lu.solve(u);
    const double norm = u.cwiseAbs().maxCoeff();
    if (!(norm > 0) || !std::isfinite(norm)) break;
    u /= norm;
  }
  return u;
}

// Fills a, psi, modes and the status from s and U (common to both eigenvector routes).
void FinishSolution(const Mbk& mbk, const Eigen::MatrixXcd& Mc, const Eigen::MatrixXcd& Bc, const Eigen::MatrixXd& Minv,
                    ModalSolution* sol) {
  const Eigen::Index n = sol->U.rows();
  const Eigen::Index m = sol->s.size();
  for (Eigen::Index j = 0; j < m; ++j) {  // scale: largest entry 1 (real), so printouts are readable
    Eigen::Index imax = 0;
    sol->U.col(j).cwiseAbs().maxCoeff(&imax);
    const cd pivot = sol->U(imax, j);
    if (std::abs(pivot) > 0 && std::isfinite(std::abs(pivot))) sol->U.col(j) /= pivot;
  }
  sol->a.resize(m);
  const Eigen::MatrixXcd MU = Mc * sol->U, BU = Bc * sol->U;
  double amax = 0.0;
  for (Eigen::Index j = 0; j < m; ++j) {
    const cd uMu = sol->U.col(j).transpose() * MU.col(j);
    const cd uBu = sol->U.col(j).transpose() * BU.col(j);
    sol->a[j] = 2.0 * sol->s[j] * uMu + uBu;
    amax = std::max(amax, std::abs(sol->a[j]) / std::max(1.0, std::abs(sol->s[j])));
  }
  sol->psi = mbk.G.cast<cd>() * sol->U;

  // Modes: Im s > 0 (one of each conjugate pair), then real poles; each by |s|.
  const double smax = std::max(1.0, sol->s.cwiseAbs().maxCoeff());
  std::vector<int> osc, real;
  for (int j = 0; j < static_cast<int>(m); ++j) {
    if (std::abs(sol->s[j].imag()) <= 1e-12 * smax)
      real.push_back(j);
    else if (sol->s[j].imag() > 0)
      osc.push_back(j);
  }
  auto by_abs = [&](int x, int y) { return std::abs(sol->s[x]) < std::abs(sol->s[y]); };
  std::sort(osc.begin(), osc.end(), by_abs);
  std::sort(real.begin(), real.end(), by_abs);
  sol->modes = osc;
  sol->modes.insert(sol->modes.end(), real.begin(), real.end());

  // Validity of the expansion: sum_j s_j U_j U_j^T / a_j = M^-1 holds only if the modes are
  // complete and independent (it fails for a defective or badly resolved repeated pole).
  Eigen::MatrixXcd S1 = Eigen::MatrixXcd::Zero(n, n);
  for (Eigen::Index j = 0; j < m; ++j) {
    if (!(std::abs(sol->a[j]) > 1e-13 * amax * std::max(1.0, std::abs(sol->s[j])))) {
      sol->status = ModalStatus::kDefective;
      return;
    }
    S1.noalias() += (sol->s[j] / sol->a[j]) * (sol->U.col(j) * sol->U.col(j).transpose());
  }
  const double err = (S1 - Minv.cast<cd>()).norm() / Minv.norm();
  sol->status = err < 1e-7 ? ModalStatus::kSuccess : ModalStatus::kDefective;
}

}  // namespace

// Each mode by the Rayleigh-functional iteration s <- s - u^T Z(s) u / u^T Z'(s) u,
// u <- Z(s)^-1 Z'(s) u, which converges cubically for a complex-symmetric Z; the residue is
// u u^T / (u^T Z'(s) u).
void RefineModes(const Mbk& mbk, ModalSolution* sol) {
  const Eigen::MatrixXcd Mc = mbk.M.cast<cd>(), Bc = mbk.B.cast<cd>();
  auto slope = [&](cd s) -> Eigen::MatrixXcd { return 2.0 * s * Mc + Bc + mbk.StiffnessSlopeAt(s); };
  for (int j : sol->modes) {
    cd s = sol->s[j];
    if (!(s.imag() > 0)) continue;  // an overdamped pole: left at the reference frequency's
    Eigen::VectorXcd u = sol->U.col(j);
    bool converged = false;
    for (int it = 0; it < 40 && !converged; ++it) {
      const cd step = (u.transpose() * (mbk.DynamicStiffness(s) * u))(0, 0) / (u.transpose() * (slope(s) * u))(0, 0);
      if (!std::isfinite(std::abs(step))) break;
      s -= step;
      converged = std::abs(step) <= 1e-14 * std::abs(s);
      const Eigen::VectorXcd x = Eigen::PartialPivLU<Eigen::MatrixXcd>(mbk.DynamicStiffness(s)).solve(slope(s) * u);
      const double norm = x.cwiseAbs().maxCoeff();
      if (!(norm > 0) || !std::isfinite(norm)) {  // Z(s) singular to working precision: s is the root
        converged = true;
        break;
      }
      u = x / norm;
    }
    if (!converged) {
      sol->status = ModalStatus::kNoConvergence;
      sol->message = "the modes of the causal hysteretic joints did not converge";
      return;
    }
    const Eigen::VectorXcd v = NullVector(mbk.DynamicStiffness(s));  // the last step's u if Z(s) is exactly singular
    if (std::isfinite(v.cwiseAbs().sum())) u = v;
    Eigen::Index imax = 0;
    u.cwiseAbs().maxCoeff(&imax);
    u /= u[imax];
    sol->s[j] = s;
    sol->U.col(j) = u;
    sol->a[j] = (u.transpose() * (slope(s) * u))(0, 0);
    sol->psi.col(j) = mbk.G.cast<cd>() * u;
  }
  auto by_abs = [&](int x, int y) { return std::abs(sol->s[x]) < std::abs(sol->s[y]); };
  auto first_real = std::find_if(sol->modes.begin(), sol->modes.end(), [&](int j) { return !(sol->s[j].imag() > 0); });
  std::sort(sol->modes.begin(), first_real, by_abs);
}

namespace {

// The state-space eigenproblem of mbk. Its poles are computed in the coordinates of M = L L^T,
// balanced: with Kt = L^-1 K L^-T, Bt = L^-1 B L^-T and c = sqrt(|Kt|), the state
// [c L^T X; L^T Xdot] obeys A = [0, c I; -Kt / c, -Bt], whose blocks are of one size; the QR
// iterations converge about three times faster than on [0 I; -M^-1 K, -M^-1 B], whose blocks
// differ by |K|/|M|. The eigenvectors, when asked for, are those of the original state [X; Xdot].
struct StateSpaceProblem {
  const Mbk& mbk;
  Eigen::MatrixXd Minv, Kt, Bt, Klt;  // Klt: L^-1 K_loss L^-T (hysteretic systems)
  Eigen::MatrixXcd Mc, Bc, Kc;        // M, B and K + i K_loss, complex
  double c = 1.0;

  StateSpaceProblem(const Mbk& m, const Eigen::LLT<Eigen::MatrixXd>& llt) : mbk(m) {
    const int n = mbk.num_dofs();
    Minv = llt.solve(Eigen::MatrixXd::Identity(n, n));
    Mc = mbk.M.cast<cd>();
    Bc = mbk.B.cast<cd>();
    Kc = mbk.K.cast<cd>() + cd(0, 1) * mbk.K_loss.cast<cd>();
    const Eigen::MatrixXd L = llt.matrixL();
    auto congruence = [&](const Eigen::MatrixXd& X) -> Eigen::MatrixXd {
      const Eigen::MatrixXd Y = L.triangularView<Eigen::Lower>().solve(X);
      return L.triangularView<Eigen::Lower>().solve(Y.transpose()).transpose();
    };
    Kt = congruence(mbk.K);
    Bt = congruence(mbk.B);
    if (mbk.hysteretic) Klt = congruence(mbk.K_loss);
    c = std::sqrt(std::max(Kt.norm(), kStiffnessFloor));
  }

  // The poles (and with `vectors` the eigenvectors); false if the eigensolver did not converge.
  bool Solve(bool vectors, Eigen::VectorXcd* lambda, Eigen::MatrixXcd* V) const {
    return mbk.hysteretic ? SolveComplex(vectors, lambda, V) : SolveReal(vectors, lambda, V);
  }

 private:
  bool SolveReal(bool vectors, Eigen::VectorXcd* lambda, Eigen::MatrixXcd* V) const {
    const int n = mbk.num_dofs();
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
    if (!vectors) {
      A.topRightCorner(n, n) = c * Eigen::MatrixXd::Identity(n, n);
      A.bottomLeftCorner(n, n) = -Kt / c;
      A.bottomRightCorner(n, n) = -Bt;
    } else {
      A.topRightCorner(n, n).setIdentity();
      A.bottomLeftCorner(n, n) = -Minv * mbk.K;
      A.bottomRightCorner(n, n) = -Minv * mbk.B;
    }
    Eigen::EigenSolver<Eigen::MatrixXd> es(A, vectors);
    if (es.info() != Eigen::Success) return false;
    *lambda = es.eigenvalues();
    if (vectors) *V = es.eigenvectors();
    return true;
  }

  bool SolveComplex(bool vectors, Eigen::VectorXcd* lambda, Eigen::MatrixXcd* V) const {
    const int n = mbk.num_dofs();
    const Eigen::MatrixXcd Ktc = Kt.cast<cd>() + cd(0, 1) * Klt.cast<cd>();
    Eigen::MatrixXcd A = Eigen::MatrixXcd::Zero(2 * n, 2 * n);
    if (!vectors) {
      A.topRightCorner(n, n) = c * Eigen::MatrixXcd::Identity(n, n);
      A.bottomLeftCorner(n, n) = -Ktc / c;
      A.bottomRightCorner(n, n) = -Bt.cast<cd>();
    } else {
      A.topRightCorner(n, n).setIdentity();
      A.bottomLeftCorner(n, n) = -Minv.cast<cd>() * Kc;
      A.bottomRightCorner(n, n) = -Minv.cast<cd>() * Bc;
    }
    Eigen::ComplexEigenSolver<Eigen::MatrixXcd> es(A, vectors);
    if (es.info() != Eigen::Success) return false;
    *lambda = es.eigenvalues();
    if (vectors) *V = es.eigenvectors();
    return true;
  }
};

// Fast route: mode shapes by inverse iteration on Z(s_j), one per conjugate pair.
Eigen::MatrixXcd ShapesByInverseIteration(const StateSpaceProblem& problem, const Eigen::VectorXcd& lambda) {
  const auto n2 = lambda.size();
  Eigen::MatrixXcd U(problem.mbk.num_dofs(), n2);
  std::vector<bool> filled(static_cast<size_t>(n2), false);
  for (Eigen::Index j = 0; j < n2; ++j) {
    if (filled[static_cast<size_t>(j)]) continue;
    const cd s = lambda[j];
    U.col(j) = NullVector(s * s * problem.Mc + s * problem.Bc + problem.Kc);
    filled[static_cast<size_t>(j)] = true;
    if (!problem.mbk.hysteretic && s.imag() != 0.0) {  // its conjugate partner: the conjugate vector
      for (Eigen::Index k = j + 1; k < n2; ++k) {
        if (!filled[static_cast<size_t>(k)] && lambda[k] == std::conj(s)) {
          U.col(k) = U.col(j).conjugate();
          filled[static_cast<size_t>(k)] = true;
          break;
        }
      }
    }
  }
  return U;
}

// Careful route, for (nearly) repeated poles: the eigensolver's vectors made orthogonal within each
// cluster of poles in the state-space bilinear form (Gram-Schmidt), which keeps them mode shapes
// of the same pole and the modal expansion exact.
void OrthogonaliseRepeatedPoles(const Mbk& mbk, ModalSolution* sol) {
  const Eigen::VectorXcd& lambda = sol->s;
  const auto n2 = lambda.size();
  const double smax = std::max(1.0, lambda.cwiseAbs().maxCoeff());
  std::vector<bool> done(static_cast<size_t>(n2), false);
  for (Eigen::Index j = 0; j < n2; ++j) {
    if (done[static_cast<size_t>(j)]) continue;
    std::vector<Eigen::Index> cluster{j};
    for (Eigen::Index k = j + 1; k < n2; ++k)
      if (!done[static_cast<size_t>(k)] && std::abs(lambda[k] - lambda[j]) <= kRepeatedPole * smax)
        cluster.push_back(k);
    for (Eigen::Index k : cluster) done[static_cast<size_t>(k)] = true;
    for (size_t p = 0; p < cluster.size(); ++p) {
      const Eigen::Index jp = cluster[p];
      for (size_t q = 0; q < p; ++q) {
        const Eigen::Index jq = cluster[q];
        const cd aq = StateForm(mbk.M, mbk.B, sol->s[jq], sol->U.col(jq), sol->s[jq], sol->U.col(jq));
        if (std::abs(aq) == 0.0) continue;
        const cd c = StateForm(mbk.M, mbk.B, sol->s[jq], sol->U.col(jq), sol->s[jp], sol->U.col(jp)) / aq;
        sol->U.col(jp) -= c * sol->U.col(jq);
      }
    }
  }
}

}  // namespace

ModalSolution ComputePoles(const Mbk& mbk) {
  if (mbk.frequency_dependent()) {
    Mbk frozen = mbk;  // every causal joint at its reference frequency
    frozen.causal.clear();
    ModalSolution sol = ComputePoles(frozen);
    sol.frequency_dependent = true;
    if (sol.ok()) RefineModes(mbk, &sol);
    return sol;
  }
  ModalSolution sol;
  sol.hysteretic = mbk.hysteretic;
  Eigen::LLT<Eigen::MatrixXd> llt(mbk.M);
  if (llt.info() != Eigen::Success) {
    sol.status = ModalStatus::kNumericalIssue;
    sol.message = "mass matrix is not positive definite";
    return sol;
  }
  const StateSpaceProblem problem(mbk, llt);
  Eigen::VectorXcd lambda;
  Eigen::MatrixXcd V;  // full eigenvectors, careful route only
  if (!problem.Solve(false, &lambda, &V)) {
    sol.status = ModalStatus::kNoConvergence;
    sol.message = "the eigen-solver did not converge";
    return sol;
  }
  sol.s = lambda;
  sol.U = ShapesByInverseIteration(problem, lambda);
  FinishSolution(mbk, problem.Mc, problem.Bc, problem.Minv, &sol);
  if (sol.ok()) return sol;

  if (!problem.Solve(true, &lambda, &V)) {
    sol.status = ModalStatus::kNoConvergence;
    sol.message = "the eigen-solver did not converge";
    return sol;
  }
  sol.s = lambda;
  sol.U = V.topRows(mbk.num_dofs());
  OrthogonaliseRepeatedPoles(mbk, &sol);
  FinishSolution(mbk, problem.Mc, problem.Bc, problem.Minv, &sol);
  if (!sol.ok())
    sol.message =
        "a repeated pole has no independent mode shapes (critically damped joint, or a free DOF without a damper): "
        "modal superposition is not valid; receptances are computed by direct solution";
  return sol;
}

Eigen::Matrix3cd Residue(const ModalSolution& solution, int j) {
  const Eigen::Vector3cd psi = solution.psi.col(j);
  return psi * psi.transpose() / solution.a[j];
}

std::vector<ModeSummary> ModalTable(const ModalSolution& solution) {
  std::vector<ModeSummary> out;
  for (int j : solution.modes) {
    ModeSummary m;
    m.pole = j;
    m.f_hz = NaturalFrequencyHz(solution.s[j]);
    m.zeta = DampingRatio(solution.s[j]);
    m.overdamped = std::abs(solution.s[j].imag()) <= 1e-12 * std::max(1.0, std::abs(solution.s[j]));
    // Direction at P: the residue's diagonal |R_aa| is the modal flexibility along a.
    const Eigen::Vector3d amp = solution.psi.col(j).cwiseAbs2();
    const double total = amp.sum();
    m.direction_share = total > 0 ? Eigen::Vector3d(amp / total) : Eigen::Vector3d::Zero();
    Eigen::Index dir = 0;
    amp.maxCoeff(&dir);
    m.dominant_direction = "xyz"[dir];
    out.push_back(m);
  }
  return out;
}

int MostStrainingMode(const Mbk& mbk, const ModalSolution& sol, int dof) {
  if (!sol.ok()) return -1;
  double best = -1.0;
  int pick = -1;
  for (int j : sol.modes) {
    if (!(sol.s[j].imag() > 0)) continue;
    double total = 0.0;
    for (int l = 0; l < mbk.num_dofs(); ++l) total += std::abs(mbk.K(l, l)) * std::norm(sol.U(l, j));
    const double share = total > 0 ? std::abs(mbk.K(dof, dof)) * std::norm(sol.U(dof, j)) / total : 0.0;
    if (share > best) best = share, pick = j;
  }
  return pick;
}

double BackwardError(const Mbk& mbk, const ModalSolution& solution, int j) {
  const cd s = solution.s[j];
  const Eigen::MatrixXcd Z = mbk.DynamicStiffness(s);
  const double scale = std::norm(s) * mbk.M.norm() + std::abs(s) * mbk.B.norm() + mbk.K.norm() + mbk.K_loss.norm();
  return (Z * solution.U.col(j)).norm() / (scale * solution.U.col(j).norm());
}

}  // namespace identify
