#include "identify/stability/zero_order.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace identify {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// One eigenvalue branch at one chatter frequency: its critical depth and phase.
struct LobePoint {
  double omega = 0;     ///< w_c [rad/s]
  double depth = kInf;  ///< a_lim [m]; inf where no chatter is possible (Re mu <= 0)
  double eps = 0;       ///< pi - 2 atan(kappa) [rad], the phase of the wave left by the last tooth
};

/// Both branches over the grid, each continued from line to line (the eigenvalues are swapped
/// where that keeps them closer to the previous line's).
std::vector<std::array<LobePoint, 2>> Branches(const MillingConditions& cut, const TipReceptance& tip) {
  const Eigen::Matrix2d alpha = DirectionalCoefficients(cut);
  std::vector<std::array<LobePoint, 2>> out(static_cast<size_t>(tip.size()));
  Eigen::Vector2cd previous;
  for (int i = 0; i < tip.size(); ++i) {
    Eigen::Vector2cd mu = OrientedFrfEigenvalues(alpha, tip.G[static_cast<size_t>(i)]);
    if (i > 0 && std::abs(mu[0] - previous[1]) + std::abs(mu[1] - previous[0]) <
                     std::abs(mu[0] - previous[0]) + std::abs(mu[1] - previous[1]))
      std::swap(mu[0], mu[1]);
    previous = mu;
    for (int b = 0; b < 2; ++b) {
      LobePoint& p = out[static_cast<size_t>(i)][static_cast<size_t>(b)];
      p.omega = tip.omega[i];
      if (mu[b].real() > 0) {
        p.depth = 2 * kPi / (cut.teeth * cut.kt * mu[b].real());
        p.eps = kPi - 2 * std::atan(-mu[b].imag() / mu[b].real());
      }
    }
  }
  return out;
}

double LobeSpeed(const MillingConditions& cut, const LobePoint& p, int k) {
  return 60.0 * p.omega / (cut.teeth * (p.eps + 2 * kPi * k));
}

/// Lowers the boundary wherever the segment p -> q of lobe k passes over a requested speed.
void LowerBoundary(const MillingConditions& cut, const LobePoint& p, const LobePoint& q, int k,
                   StabilityBoundary* out) {
  const double n1 = LobeSpeed(cut, p, k), n2 = LobeSpeed(cut, q, k);
  const auto first = std::lower_bound(out->rpm.begin(), out->rpm.end(), std::min(n1, n2));
  const auto last = std::upper_bound(first, out->rpm.end(), std::max(n1, n2));
  for (auto it = first; it != last; ++it) {
    const size_t s = static_cast<size_t>(it - out->rpm.begin());
    const double t = n2 != n1 ? (*it - n1) / (n2 - n1) : 0.0;
    const double depth = p.depth + t * (q.depth - p.depth);
    if (depth < out->depth_m[s]) {
      out->depth_m[s] = depth;
      out->chatter_hz[s] = (p.omega + t * (q.omega - p.omega)) / (2 * kPi);
      out->lobe[s] = k;
    }
  }
}

/// The lobes k whose segment p -> q can reach speeds in [lo, hi].
std::pair<int, int> LobeRange(const MillingConditions& cut, const LobePoint& p, const LobePoint& q, double lo,
                              double hi) {
  auto k_at = [&](const LobePoint& x, double n) { return (60.0 * x.omega / (cut.teeth * n) - x.eps) / (2 * kPi); };
  const double k_min = std::min(k_at(p, hi), k_at(q, hi)), k_max = std::max(k_at(p, lo), k_at(q, lo));
  return {std::max(0, static_cast<int>(std::floor(k_min))), static_cast<int>(std::min(1e6, std::ceil(k_max)))};
}

double LargestRealEigenvalue(const Eigen::Matrix2d& alpha, const Eigen::Matrix2cd& G) {
  const Eigen::Vector2cd mu = OrientedFrfEigenvalues(alpha, G);
  return std::max(mu[0].real(), mu[1].real());
}

}  // namespace

Eigen::Vector2cd OrientedFrfEigenvalues(const Eigen::Matrix2d& alpha, const Eigen::Matrix2cd& G) {
  const Eigen::Matrix2cd G0 = alpha.cast<std::complex<double>>() * G;
  const std::complex<double> half_trace = 0.5 * (G0(0, 0) + G0(1, 1));
  const std::complex<double> det = G0(0, 0) * G0(1, 1) - G0(0, 1) * G0(1, 0);
  const std::complex<double> root = std::sqrt(half_trace * half_trace - det);
  // The larger root without cancellation; the other from the product of the roots.
  const std::complex<double> big =
      std::abs(half_trace + root) >= std::abs(half_trace - root) ? half_trace + root : half_trace - root;
  const std::complex<double> small = big != 0.0 ? det / big : 0.0;
  return {big, small};
}

StabilityBoundary ZeroOrderLobes(const MillingConditions& cut, const TipReceptance& tip,
                                 const std::vector<double>& rpm) {
  StabilityBoundary out;
  out.rpm = rpm;
  out.depth_m.assign(rpm.size(), kInf);
  out.chatter_hz.assign(rpm.size(), std::numeric_limits<double>::quiet_NaN());
  out.lobe.assign(rpm.size(), -1);
  if (rpm.empty() || tip.size() < 2) return out;
  const auto branches = Branches(cut, tip);
  for (size_t i = 0; i + 1 < branches.size(); ++i)
    for (size_t b = 0; b < 2; ++b) {
      const LobePoint& p = branches[i][b];
      const LobePoint& q = branches[i + 1][b];
      if (!std::isfinite(p.depth) || !std::isfinite(q.depth)) continue;
      const auto [k0, k1] = LobeRange(cut, p, q, rpm.front(), rpm.back());
      for (int k = k0; k <= k1; ++k) LowerBoundary(cut, p, q, k, &out);
    }
  return out;
}

double ZeroOrderMinimumDepth(const MillingConditions& cut, const TipReceptance& tip, double* chatter_hz) {
  const Eigen::Matrix2d alpha = DirectionalCoefficients(cut);
  int best = -1;
  double best_re = 0;
  for (int i = 0; i < tip.size(); ++i) {
    const double re = LargestRealEigenvalue(alpha, tip.G[static_cast<size_t>(i)]);
    if (re > best_re) best_re = re, best = i;
  }
  if (best < 0) {
    if (chatter_hz) *chatter_hz = std::numeric_limits<double>::quiet_NaN();
    return kInf;
  }
  double w_best = tip.omega[best];
  if (tip.evaluate && best > 0 && best + 1 < tip.size()) {
    // Golden-section search for the largest Re mu between the neighbouring lines.
    const double g = (std::sqrt(5.0) - 1) / 2;
    double a = tip.omega[best - 1], b = tip.omega[best + 1];
    double c = b - g * (b - a), d = a + g * (b - a);
    double fc = LargestRealEigenvalue(alpha, tip.At(c)), fd = LargestRealEigenvalue(alpha, tip.At(d));
    for (int it = 0; it < 80 && b - a > 1e-13 * b; ++it) {
      if (fc > fd)
        b = d, d = c, fd = fc, c = b - g * (b - a), fc = LargestRealEigenvalue(alpha, tip.At(c));
      else
        a = c, c = d, fc = fd, d = a + g * (b - a), fd = LargestRealEigenvalue(alpha, tip.At(d));
    }
    const double w = 0.5 * (a + b), re = LargestRealEigenvalue(alpha, tip.At(w));
    if (re > best_re) best_re = re, w_best = w;
  }
  if (chatter_hz) *chatter_hz = w_best / (2 * kPi);
  return 2 * kPi / (cut.teeth * cut.kt * best_re);
}

std::vector<double> SpeedGrid(double lo_rpm, double hi_rpm, int points) {
  std::vector<double> rpm(static_cast<size_t>(std::max(points, 2)));
  for (size_t i = 0; i < rpm.size(); ++i) rpm[i] = lo_rpm + (hi_rpm - lo_rpm) * double(i) / double(rpm.size() - 1);
  return rpm;
}

std::vector<int> StablePockets(const StabilityBoundary& boundary, int count) {
  std::vector<int> peaks;
  const auto& d = boundary.depth_m;
  for (int i = 1; i + 1 < boundary.size(); ++i) {
    if (!std::isfinite(d[static_cast<size_t>(i)])) continue;
    int j = i + 1;  // the end of a plateau of equal depths
    while (j < boundary.size() && d[static_cast<size_t>(j)] == d[static_cast<size_t>(i)]) ++j;
    if (d[static_cast<size_t>(i)] > d[static_cast<size_t>(i - 1)] && j < boundary.size() &&
        d[static_cast<size_t>(i)] > d[static_cast<size_t>(j)])
      peaks.push_back(i);
  }
  std::sort(peaks.begin(), peaks.end(),
            [&](int a, int b) { return d[static_cast<size_t>(a)] > d[static_cast<size_t>(b)]; });
  if (static_cast<int>(peaks.size()) > count) peaks.resize(static_cast<size_t>(count));
  return peaks;
}

}  // namespace identify
