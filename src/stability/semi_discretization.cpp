#include "identify/stability/semi_discretization.hpp"

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "identify/common/parallel.hpp"

namespace identify {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// What interval i contributes to the map: x_{i+1} = P x_i + Q0 y_{i-m} + Q1 y_{i-m+1}.
struct IntervalMap {
  Eigen::MatrixXd P;       ///< n x n
  Eigen::MatrixXd Q0, Q1;  ///< n x 2; empty while no tooth cuts
};

/// P, W0 B2 and W1 B2 of one interval from exp of [[A_i, B2, 0], [0, 0, I/dt], [0, 0, 0]] dt.
IntervalMap SolveInterval(const CuttingStructure& s, const Eigen::Matrix2d& H, double depth, double dt) {
  const int n = s.num_states();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 4, n + 4);
  M.topLeftCorner(n, n) = s.A + depth * s.B2 * H * s.C2;
  M.block(0, n, n, 2) = s.B2;
  M.block(n, n + 2, 2, 2) = Eigen::Matrix2d::Identity() / dt;
  const Eigen::MatrixXd E = (M * dt).exp();
  IntervalMap map;
  map.P = E.topLeftCorner(n, n);
  const Eigen::MatrixXd W0B = E.block(0, n, n, 2), W1B = E.block(0, n + 2, n, 2);
  map.Q0 = -depth * (W0B - W1B) * H;
  map.Q1 = -depth * W1B * H;
  return map;
}

/// Pi <- D Pi for the map of one interval; z = (x, y_{i-1}, ..., y_{i-m}), rows n + 2 (j - 1) hold y_{i-j}.
void ApplyInterval(const CuttingStructure& s, const IntervalMap& map, int m, const Eigen::MatrixXd& Pi,
                   Eigen::MatrixXd* next) {
  const int n = s.num_states();
  next->topRows(n).noalias() = map.P * Pi.topRows(n);
  if (map.Q0.size() > 0) {
    next->topRows(n).noalias() += map.Q0 * Pi.middleRows(n + 2 * (m - 1), 2);
    next->topRows(n).noalias() += map.Q1 * Pi.middleRows(n + 2 * (m - 2), 2);
  }
  next->middleRows(n, 2).noalias() = s.C2 * Pi.topRows(n);
  if (m > 1) next->middleRows(n + 2, 2 * (m - 1)) = Pi.middleRows(n, 2 * (m - 1));
}

std::complex<double> LargestEigenvalue(const Eigen::MatrixXd& Phi) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(Phi, false);
  const Eigen::VectorXcd& ev = es.eigenvalues();
  Eigen::Index k = 0;
  ev.cwiseAbs().maxCoeff(&k);
  return ev[k];
}

}  // namespace

CuttingStructure CuttingStructureOf(const StateSpaceModel& ss) {
  CuttingStructure s;
  s.A = ss.A;
  s.B2 = ss.B.leftCols(2);
  s.C2 = ss.C.middleRows(kDisplacementRow, 2);
  return s;
}

std::complex<double> CriticalMultiplier(const CuttingStructure& s, const MillingConditions& cut,
                                        const std::vector<Eigen::Matrix2d>& H, double rpm, double depth_m) {
  const int n = s.num_states(), m = static_cast<int>(H.size());  // m >= 2: y_{i-m+1} is history
  const double dt = ToothPeriod(cut, rpm) / m;
  const int dim = n + 2 * m;
  IntervalMap free_map;
  free_map.P = (s.A * dt).exp();
  Eigen::MatrixXd Pi = Eigen::MatrixXd::Identity(dim, dim), next(dim, dim);
  for (int i = 0; i < m; ++i) {
    const Eigen::Matrix2d& Hi = H[static_cast<size_t>(i)];
    if (Hi.isZero(0.0)) {
      ApplyInterval(s, free_map, m, Pi, &next);
    } else {
      ApplyInterval(s, SolveInterval(s, Hi, depth_m, dt), m, Pi, &next);
    }
    Pi.swap(next);
  }
  return LargestEigenvalue(Pi);
}

CriticalDepth SemiDiscretizationDepth(const CuttingStructure& s, const MillingConditions& cut,
                                      const std::vector<Eigen::Matrix2d>& H, double rpm, double hint_m,
                                      const SemiDiscretizationOptions& options) {
  CriticalDepth out;
  auto f = [&](double a, std::complex<double>* mu) {
    ++out.evaluations;
    *mu = CriticalMultiplier(s, cut, H, rpm, a);
    return std::log(std::abs(*mu));
  };
  double lo = 0, hi = 0, f_lo = 0, f_hi = 0;
  std::complex<double> mu_lo, mu_hi;
  // Bracket the first crossing of |mu| = 1 from the hint: down until stable, or up until unstable,
  // by steps that start at 5 % (a zero-order hint is often that close) and double in log each time.
  double a = std::isfinite(hint_m) && hint_m > 0 ? std::min(hint_m, 1.0) : 1e-3;
  double step = 1.05;
  double fa = f(a, &mu_hi);
  if (fa >= 0) {
    hi = a, f_hi = fa;
    for (lo = a / step; (f_lo = f(lo, &mu_lo)) >= 0; step *= step, lo = hi / step) {
      hi = lo, f_hi = f_lo, mu_hi = mu_lo;
      if (lo < 1e-9 || out.evaluations >= options.max_evaluations) return out.depth_m = lo, out.multiplier = mu_lo, out;
    }
  } else {
    lo = a, f_lo = fa, mu_lo = mu_hi;
    for (hi = a * step; (f_hi = f(hi, &mu_hi)) < 0; step *= step, hi = lo * step) {
      lo = hi, f_lo = f_hi, mu_lo = mu_hi;
      if (hi > 1.0 || out.evaluations >= options.max_evaluations)
        return out.depth_m = kInf, out.multiplier = mu_hi, out;
    }
  }
  // Illinois: regula falsi that halves the weight of an end kept twice.
  int side = 0;
  while (hi - lo > options.tolerance * hi && out.evaluations < options.max_evaluations) {
    const double c = std::clamp((lo * f_hi - hi * f_lo) / (f_hi - f_lo), lo, hi);
    std::complex<double> mu;
    const double fc = f(c, &mu);
    if (fc >= 0) {
      hi = c, f_hi = fc, mu_hi = mu;
      if (side == -1) f_lo /= 2;
      side = -1;
    } else {
      lo = c, f_lo = fc, mu_lo = mu;
      if (side == 1) f_hi /= 2;
      side = 1;
    }
  }
  out.depth_m = f_hi - f_lo != 0 ? (lo * f_hi - hi * f_lo) / (f_hi - f_lo) : 0.5 * (lo + hi);
  out.depth_m = std::clamp(out.depth_m, lo, hi);
  out.multiplier = mu_hi;
  return out;
}

double ChatterFrequency(std::complex<double> multiplier, double tau, double near_hz) {
  const double base = std::abs(std::arg(multiplier)) / (2 * kPi);  // in [0, 1/2] tooth-passing periods
  if (!std::isfinite(near_hz)) return base / tau;
  // Candidates |base + j| / tau and |j - base| / tau (the conjugate multiplier), nearest to near_hz.
  const double j = std::round(near_hz * tau - base), j2 = std::round(near_hz * tau + base);
  const double f1 = std::abs(base + j) / tau, f2 = std::abs(j2 - base) / tau;
  return std::abs(f1 - near_hz) <= std::abs(f2 - near_hz) ? f1 : f2;
}

StabilityBoundary SemiDiscretizationLobes(const CuttingStructure& s, const MillingConditions& cut,
                                          const std::vector<double>& rpm, const std::vector<double>& hints_m,
                                          const std::vector<double>& near_hz,
                                          const SemiDiscretizationOptions& options) {
  const std::vector<Eigen::Matrix2d> H = PeriodicDirectionalMatrix(cut, std::max(2, options.intervals));
  StabilityBoundary out;
  out.rpm = rpm;
  out.depth_m.assign(rpm.size(), kInf);
  out.chatter_hz.assign(rpm.size(), std::numeric_limits<double>::quiet_NaN());
  out.lobe.assign(rpm.size(), -1);
  ParallelFor(static_cast<int>(rpm.size()), options.threads, [&](int i) {
    const size_t k = static_cast<size_t>(i);
    const double hint = k < hints_m.size() ? hints_m[k] : 1e-3;
    const CriticalDepth d = SemiDiscretizationDepth(s, cut, H, rpm[k], hint, options);
    out.depth_m[k] = d.depth_m;
    if (std::isfinite(d.depth_m)) {
      const double tau = ToothPeriod(cut, rpm[k]);
      const double f = ChatterFrequency(d.multiplier, tau, k < near_hz.size() ? near_hz[k] : NAN);
      out.chatter_hz[k] = f;
      // The lobe of the zero-order convention: tau f = k + eps / (2 pi), eps in (0, 2 pi).
      out.lobe[k] = static_cast<int>(std::floor(f * tau));
    }
  });
  return out;
}

}  // namespace identify
