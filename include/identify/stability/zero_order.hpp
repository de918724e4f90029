// The zero-order (average tooth) solution of milling stability (Altintas & Budak 1995).
//
// The regenerative force averaged over a tooth period is F = (N a Kt / 4 pi) alpha (u(t) - u(t - tau))
// (stability/milling.hpp), so chatter at w_c needs det(I + Lambda G0(i w_c)) = 0 with the oriented FRF
// G0 = alpha G and Lambda = -(N / 4 pi) a Kt (1 - exp(-i w_c tau)). Its two eigenvalues are
// Lambda = -1 / mu, mu the eigenvalues of G0, and each gives a critical depth and tooth period:
//   a_lim = -(2 pi / (N Kt)) Re(Lambda) (1 + kappa^2) = 2 pi / (N Kt Re mu),   kappa = Im Lambda / Re Lambda,
//   tau = (pi - 2 atan(kappa) + 2 k pi) / w_c,   n = 60 / (N tau)   (lobe k = 0, 1, ...),
// a chatter frequency being possible only where a_lim > 0 (Re mu > 0). Sweeping w_c over a fine
// grid draws one (n, a_lim) curve per lobe and eigenvalue branch; the boundary at a speed is the
// lowest of them there (each curve interpolated linearly onto the requested speeds).
// Units: depth [m], speed [rpm], frequency [rad/s] inside, [Hz] where named so.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "identify/stability/milling.hpp"
#include "identify/stability/tip_receptance.hpp"

namespace identify {

/// The critical depth at each requested speed.
struct StabilityBoundary {
  std::vector<double> rpm;         ///< the requested speeds [rpm], increasing
  std::vector<double> depth_m;     ///< critical axial depth [m]; +inf where no lobe reaches the speed
  std::vector<double> chatter_hz;  ///< chatter frequency at the boundary [Hz] (NaN if none)
  std::vector<int> lobe;           ///< k of the lowest lobe (-1 if none)

  int size() const { return static_cast<int>(rpm.size()); }
};

/// The oriented FRF's eigenvalues mu (the two roots of det(mu I - alpha G) = 0).
Eigen::Vector2cd OrientedFrfEigenvalues(const Eigen::Matrix2d& alpha, const Eigen::Matrix2cd& G);

/// The lobes at the requested speeds (`rpm` increasing, > 0).
StabilityBoundary ZeroOrderLobes(const MillingConditions& cut, const TipReceptance& tip,
                                 const std::vector<double>& rpm);

/// The lowest critical depth over every lobe and speed [m] (the asymptotic limit, below which the
/// cut is stable at any speed): 2 pi / (N Kt max_w max Re mu), refined between grid lines by a
/// golden-section search when the receptance can be evaluated anywhere. Also returns the chatter
/// frequency there [Hz].
double ZeroOrderMinimumDepth(const MillingConditions& cut, const TipReceptance& tip, double* chatter_hz = nullptr);

/// Evenly spaced speeds lo..hi [rpm] (points >= 2).
std::vector<double> SpeedGrid(double lo_rpm, double hi_rpm, int points);

/// The stable pockets: the local maxima of the boundary over the requested speeds (strictly
/// above both neighbours' plateau), deepest first, at most `count`. Returns indices into rpm.
std::vector<int> StablePockets(const StabilityBoundary& boundary, int count = 5);

}  // namespace identify
