#include "identify/simulate/state_space.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include "identify/common/dense_decompositions.hpp"

#include "identify/modal/poles.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Non-negative least squares min |A x - b|, x >= 0, by the active-set method of Lawson and
// Hanson (small problems: a few tens of unknowns).
Eigen::VectorXd NonNegativeLeastSquares(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
  const Eigen::Index n = A.cols();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  std::vector<bool> passive(static_cast<size_t>(n), false);
  auto solve_passive = [&](Eigen::VectorXd* z) {
    std::vector<Eigen::Index> idx;
    for (Eigen::Index j = 0; j < n; ++j)
      if (passive[static_cast<size_t>(j)]) idx.push_back(j);
    Eigen::MatrixXd Ap(A.rows(), static_cast<Eigen::Index>(idx.size()));
    for (size_t k = 0; k < idx.size(); ++k) Ap.col(static_cast<Eigen::Index>(k)) = A.col(idx[k]);
    const Eigen::VectorXd zp = Ap.colPivHouseholderQr().solve(b);
    z->setZero(n);
    for (size_t k = 0; k < idx.size(); ++k) (*z)[idx[k]] = zp[static_cast<Eigen::Index>(k)];
  };
  const double tol = 1e-12 * A.norm() * std::max(1.0, b.norm());
  for (int outer = 0; outer < 3 * n + 10; ++outer) {
    const Eigen::VectorXd w = A.transpose() * (b - A * x);
    Eigen::Index jmax = -1;
    double wmax = tol;
    for (Eigen::Index j = 0; j < n; ++j)
      if (!passive[static_cast<size_t>(j)] && w[j] > wmax) wmax = w[j], jmax = j;
    if (jmax < 0) break;
    passive[static_cast<size_t>(jmax)] = true;
    for (int inner = 0; inner < 3 * n + 10; ++inner) {
      Eigen::VectorXd z;
      solve_passive(&z);
      bool feasible = true;
      for (Eigen::Index j = 0; j < n; ++j)
        if (passive[static_cast<size_t>(j)] && z[j] <= 0) feasible = false;
      if (feasible) {
        x = z;
        break;
      }
      double alpha = 1.0;
      for (Eigen::Index j = 0; j < n; ++j)
        if (passive[static_cast<size_t>(j)] && z[j] <= 0) alpha = std::min(alpha, x[j] / (x[j] - z[j]));
      x += alpha * (z - x);
      for (Eigen::Index j = 0; j < n; ++j)
        if (passive[static_cast<size_t>(j)] && x[j] <= 1e-15) passive[static_cast<size_t>(j)] = false, x[j] = 0.0;
    }
  }
  return x;
}

// The reference frequency of a hysteretic joint: the mode that strains it most.
double AutoReferenceHz(const Mbk& mbk, const ModalSolution& sol, int dof, const HysteresisOptions& o) {
  const int j = MostStrainingMode(mbk, sol, dof);
  const double f = j >= 0 ? NaturalFrequencyHz(sol.s[j]) : std::sqrt(o.band_lo_hz * o.band_hi_hz);
  return std::clamp(f, o.band_lo_hz, o.band_hi_hz);
}

}  // namespace

std::string HysteresisOptions::Validate() const {
  if (!(band_lo_hz > 0) || !std::isfinite(band_lo_hz))
    return fmt::format("hysteresis band_lo_hz = {} violates band_lo_hz > 0", band_lo_hz);
  if (!(band_hi_hz > band_lo_hz) || !std::isfinite(band_hi_hz))
    return fmt::format("hysteresis band_hi_hz = {} violates band_hi_hz > band_lo_hz = {}", band_hi_hz, band_lo_hz);
  if (!(reference_hz >= 0) || !std::isfinite(reference_hz))
    return fmt::format("hysteresis reference_hz = {} violates reference_hz >= 0 (0: automatic)", reference_hz);
  if (elements_per_decade < 1 || elements_per_decade > 20)
    return fmt::format("hysteresis elements_per_decade = {} violates 1 <= elements_per_decade <= 20",
                       elements_per_decade);
  return {};
}

cd MaxwellLadder::Stiffness(cd s) const {
  cd kr = k_static;
  for (size_t m = 0; m < k.size(); ++m) kr += k[m] * s * tau[m] / (1.0 + s * tau[m]);
  return kr;
}

cd ConstantQStiffness(double k, double eta, double reference_hz, double omega) {
  const double gamma = 2.0 / std::numbers::pi * std::atan(eta);
  return k * cd(1.0, eta) * std::pow(omega / (kTwoPi * reference_hz), gamma);
}

MaxwellLadder FitMaxwellLadder(double k, double eta, double reference_hz, const HysteresisOptions& o) {
  assert(k > 0 && eta > 0 && reference_hz > 0 && o.Validate().empty());
  MaxwellLadder L;
  L.stiffness = k;
  L.loss_factor = eta;
  L.reference_hz = reference_hz;
  L.band_lo_hz = o.band_lo_hz;
  L.band_hi_hz = o.band_hi_hz;
  // Relaxation times over the band widened by half a decade each side: an element's loss peaks
  // at w tau = 1 and is about a decade wide, so the ends of the band need elements beyond it.
  const double log_lo = std::log10(o.band_lo_hz) - 0.5, log_hi = std::log10(o.band_hi_hz) + 0.5;
  const int N = static_cast<int>(std::ceil((log_hi - log_lo) * o.elements_per_decade)) + 1;
  for (int m = 0; m < N; ++m) {
    const double f = std::pow(10.0, log_lo + (log_hi - log_lo) * m / (N - 1));
    L.tau.push_back(1.0 / (kTwoPi * f));
  }
  // Least squares in the relative complex error at 20 lines per decade over the band, unknowns
  // x = (k_0, k_m) / k; one heavily weighted row pins the storage stiffness at the reference.
  const int per_decade = 20;
  const int lines = static_cast<int>(std::ceil(std::log10(o.band_hi_hz / o.band_lo_hz) * per_decade)) + 1;
  Eigen::MatrixXd Am(2 * lines + 1, N + 1);
  Eigen::VectorXd bm(2 * lines + 1);
  auto basis = [&](double w, int c) -> cd {  // stiffness of unknown c per unit x_c, over k
    if (c == 0) return 1.0;
    const cd st = cd(0, w) * L.tau[static_cast<size_t>(c - 1)];
    return st / (1.0 + st);
  };
  for (int l = 0; l < lines; ++l) {
    const double f = o.band_lo_hz * std::pow(o.band_hi_hz / o.band_lo_hz, static_cast<double>(l) / (lines - 1));
    const double w = kTwoPi * f;
    const cd target = ConstantQStiffness(1.0, eta, reference_hz, w);
    const double scale = 1.0 / std::abs(target);
    for (int c = 0; c <= N; ++c) {
      const cd v = basis(w, c) * scale;
      Am(2 * l, c) = v.real();
      Am(2 * l + 1, c) = v.imag();
    }
    bm[2 * l] = target.real() * scale;
    bm[2 * l + 1] = target.imag() * scale;
  }
  const double w_ref = kTwoPi * reference_hz, pin = 1e3;
  for (int c = 0; c <= N; ++c) Am(2 * lines, c) = pin * basis(w_ref, c).real();
  bm[2 * lines] = pin * 1.0;
  const Eigen::VectorXd x = NonNegativeLeastSquares(Am, bm);
  L.k_static = k * x[0];
  for (int m = 0; m < N; ++m) L.k.push_back(k * x[m + 1]);
  // Exactly k at the reference frequency (the pinned row leaves a residual of order 1e-6).
  L.k_static += k - L.Stiffness(cd(0, w_ref)).real();
  // Drop elements the fit did not use (fewer internal states).
  for (int m = N - 1; m >= 0; --m)
    if (L.k[static_cast<size_t>(m)] <= 1e-12 * k) {
      L.k.erase(L.k.begin() + m);
      L.tau.erase(L.tau.begin() + m);
    }
  for (int l = 0; l <= 50 * std::log10(o.band_hi_hz / o.band_lo_hz); ++l) {
    const double f = o.band_lo_hz * std::pow(10.0, l / 50.0);
    if (f > o.band_hi_hz * (1 + 1e-12)) break;
    const cd kr = L.Stiffness(cd(0, kTwoPi * f));
    const cd kq = ConstantQStiffness(k, eta, reference_hz, kTwoPi * f);
    L.max_relative_error = std::max(L.max_relative_error, std::abs(kr / kq - 1.0));
    L.max_loss_factor_error = std::max(L.max_loss_factor_error, std::abs(kr.imag() / kr.real() / eta - 1.0));
  }
  return L;
}

StateSpaceModel RealiseStateSpace(const ChainModel& model, const Mbk& mbk, const HysteresisOptions& options) {
  assert(options.Validate().empty());
  const int n = mbk.num_dofs();
  StateSpaceModel ss;
  ss.num_dofs = n;

  // Hysteretic joints: one ladder each, replacing the joint's k (1 + i eta).
  Eigen::MatrixXd K = mbk.K;
  if (mbk.hysteretic) {
    const ModalSolution sol = options.reference_hz > 0 ? ModalSolution{} : ComputePoles(mbk);
    for (int i = 0; i < n; ++i) {
      const double k_loss = mbk.K_loss(i, i);
      if (k_loss == 0.0) continue;
      const double k = mbk.K(i, i) - (model.gravity.include_stiffness ? mbk.Kp(i, i) : 0.0);
      // A causal joint's k is its storage stiffness at its own reference frequency; only the
      // frequency-independent k (1 + i eta) leaves it to the options.
      double f_ref = options.reference_hz > 0 ? options.reference_hz : AutoReferenceHz(mbk, sol, i, options);
      for (const Mbk::CausalJoint& cj : mbk.causal)
        if (cj.dof == i) f_ref = cj.omega_ref / kTwoPi;
      MaxwellLadder L = FitMaxwellLadder(k, k_loss / k, f_ref, options);
      L.dof = i;
      double sum = L.k_static;
      for (double km : L.k) sum += km;
      K(i, i) += sum - k;
      ss.ladders.push_back(std::move(L));
    }
  }
  int q = 0;
  for (const auto& L : ss.ladders) q += static_cast<int>(L.k.size());
  const int ns = 2 * n + q;

  const Eigen::LLT<Eigen::MatrixXd> llt(mbk.M);
  const Eigen::MatrixXd Minv = llt.solve(Eigen::MatrixXd::Identity(n, n));
  ss.A = Eigen::MatrixXd::Zero(ns, ns);
  ss.A.block(0, n, n, n).setIdentity();
  ss.A.block(n, 0, n, n) = -Minv * K;
  ss.A.block(n, n, n, n) = -Minv * mbk.B;
  for (int i = 0; i < n; ++i) ss.state_names.push_back("X_" + model.dofs[static_cast<size_t>(i)].name);
  for (int i = 0; i < n; ++i) ss.state_names.push_back("Xdot_" + model.dofs[static_cast<size_t>(i)].name);
  int c = 2 * n;
  for (const auto& L : ss.ladders) {
    for (size_t m = 0; m < L.k.size(); ++m, ++c) {
      ss.A.block(n, c, n, 1) = Minv.col(L.dof) * L.k[m];  // the element pulls X_i towards q_m
      ss.A(c, L.dof) = 1.0 / L.tau[m];
      ss.A(c, c) = -1.0 / L.tau[m];
      ss.state_names.push_back(fmt::format("q_{}_{}", model.dofs[static_cast<size_t>(L.dof)].name, m + 1));
    }
  }
  ss.B = Eigen::MatrixXd::Zero(ns, 3);
  ss.B.block(n, 0, n, 3) = Minv * mbk.G.transpose();
  ss.C = Eigen::MatrixXd::Zero(9, ns);
  ss.C.block(kDisplacementRow, 0, 3, n) = mbk.G;
  ss.C.block(kVelocityRow, n, 3, n) = mbk.G;
  ss.C.block(kAccelerationRow, 0, 3, ns) = mbk.G * ss.A.block(n, 0, n, ns);
  ss.D = Eigen::MatrixXd::Zero(9, 3);
  ss.D.block(kAccelerationRow, 0, 3, 3) = mbk.G * ss.B.block(n, 0, n, 3);
  ss.input_names = {"F_x", "F_y", "F_z"};
  ss.input_units = {"N", "N", "N"};
  ss.output_names = {"u_x", "u_y", "u_z", "v_x", "v_y", "v_z", "a_x", "a_y", "a_z"};
  ss.output_units = {"m", "m", "m", "m/s", "m/s", "m/s", "m/s^2", "m/s^2", "m/s^2"};
  return ss;
}

StateSpaceModel RealiseStateSpace(const ChainModel& model, const HysteresisOptions& options) {
  const auto params = ListParameters(model);
  return RealiseStateSpace(model, AssembleMbk(model, params, StartValues(params)), options);
}

std::vector<Eigen::MatrixXcd> StateSpaceTransfer(const StateSpaceModel& ss, const Eigen::VectorXcd& s) {
  const Eigen::Index ns = ss.num_states();
  const Eigen::MatrixXcd A = ss.A.cast<cd>(), B = ss.B.cast<cd>(), C = ss.C.cast<cd>(), D = ss.D.cast<cd>();
  std::vector<Eigen::MatrixXcd> out;
  out.reserve(static_cast<size_t>(s.size()));
  for (Eigen::Index l = 0; l < s.size(); ++l) {
    const Eigen::MatrixXcd Z = s[l] * Eigen::MatrixXcd::Identity(ns, ns) - A;
    out.push_back(C * Z.partialPivLu().solve(B) + D);
  }
  return out;
}

Eigen::ArrayXXcd LadderReceptance(const Mbk& mbk, const StateSpaceModel& ss, const Eigen::VectorXcd& s) {
  Eigen::ArrayXXcd H(s.size(), 9);
  Eigen::MatrixXcd K = mbk.K.cast<cd>() + cd(0, 1) * mbk.K_loss.cast<cd>();
  for (const auto& L : ss.ladders) K(L.dof, L.dof) = mbk.K(L.dof, L.dof) - L.stiffness;  // k(1+i eta) out
  const Eigen::MatrixXcd Gt = mbk.G.transpose().cast<cd>();
  for (Eigen::Index l = 0; l < s.size(); ++l) {
    Eigen::MatrixXcd Z = s[l] * s[l] * mbk.M.cast<cd>() + s[l] * mbk.B.cast<cd>() + K;
    for (const auto& L : ss.ladders) Z(L.dof, L.dof) += L.Stiffness(s[l]);
    const Eigen::Matrix3cd Hl = mbk.G.cast<cd>() * Z.partialPivLu().solve(Gt);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) H(l, 3 * a + b) = Hl(a, b);
  }
  return H;
}

}  // namespace identify
