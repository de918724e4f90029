// Milling stability in the time domain by first-order semi-discretization (Insperger & Stepan,
// "Updated semi-discretization method for periodic delay-differential equations with discrete
// delay", Int. J. Numer. Meth. Engng 61 (2004) 117-141), from the machine's state space
// (simulate/state_space.hpp: A, B, C with the fitted damping, hysteretic joints as Maxwell
// ladders).
//
// With the cutting force of stability/milling.hpp acting at the tool tip P,
//   x' = (A + a B2 H(t) C2) x(t) - a B2 H(t) C2 x(t - tau),
// B2 the inputs F_x, F_y, C2 the outputs u_x, u_y [m], H(t) the time-periodic directional matrix
// (period tau, the tooth period) with the screen function of the cutting teeth. The tooth period
// is cut into m intervals of length dt = tau / m; on interval i, H is replaced by its mean H_i
// and the delayed tip displacement y(t - tau) = C2 x(t - tau) by the straight line through its
// values y_{i-m}, y_{i-m+1} at the interval's ends. Each interval is then solved exactly:
//   x_{i+1} = P_i x_i - a (W0_i - W1_i) B2 H_i y_{i-m} - a W1_i B2 H_i y_{i-m+1},
//   P_i = exp(A_i dt),  W0_i = int_0^dt exp(A_i (dt - s)) ds,  W1_i = int_0^dt exp(A_i (dt - s)) s / dt ds,
// A_i = A + a B2 H_i C2 (P_i, W0_i B2, W1_i B2 from one exponential of an augmented matrix). The
// map z_{i+1} = D_i z_i of z_i = (x_i, y_{i-1}, ..., y_{i-m}) over one tooth period is the
// monodromy matrix Phi = D_{m-1} ... D_0; the cut is stable iff its spectral radius is below 1.
// The critical depth at a speed is the lowest depth at which it reaches 1, found by bracketing
// and the Illinois (regula falsi) method on log of the spectral radius.
// Units: depth [m], speed [rpm], time [s], frequency [Hz].
#pragma once

#include <Eigen/Core>
#include <complex>
#include <vector>

#include "identify/simulate/state_space.hpp"
#include "identify/stability/milling.hpp"
#include "identify/stability/zero_order.hpp"

namespace identify {

/// The structure as the cut sees it: x' = A x + B2 F, y = C2 x (F = (F_x, F_y) [N], y = (u_x, u_y) [m]).
struct CuttingStructure {
  Eigen::MatrixXd A;   ///< n x n
  Eigen::MatrixXd B2;  ///< n x 2
  Eigen::MatrixXd C2;  ///< 2 x n
  int num_states() const { return static_cast<int>(A.rows()); }
};

/// The x, y inputs and displacement outputs at P of a realised model.
CuttingStructure CuttingStructureOf(const StateSpaceModel& ss);

struct SemiDiscretizationOptions {
  int intervals = 40;        ///< m, intervals per tooth period
  double tolerance = 1e-4;   ///< relative tolerance of the critical depth
  int max_evaluations = 40;  ///< spectral radii per speed (bracketing and refinement)
  int threads = 0;           ///< speeds in parallel (0: all cores)
};

/// Floquet multiplier of largest modulus of the monodromy matrix at `rpm` and depth `depth_m`.
std::complex<double> CriticalMultiplier(const CuttingStructure& s, const MillingConditions& cut,
                                        const std::vector<Eigen::Matrix2d>& H, double rpm, double depth_m);

/// The critical depth at one speed, started from `hint_m` (> 0; e.g. the zero-order depth).
struct CriticalDepth {
  double depth_m = 0;               ///< [m]; +inf if none below 1 m
  std::complex<double> multiplier;  ///< the critical Floquet multiplier there
  int evaluations = 0;              ///< monodromy matrices computed
};
CriticalDepth SemiDiscretizationDepth(const CuttingStructure& s, const MillingConditions& cut,
                                      const std::vector<Eigen::Matrix2d>& H, double rpm, double hint_m,
                                      const SemiDiscretizationOptions& options);

/// The chatter frequency [Hz] of a critical multiplier at `rpm`: arg(mu) / (2 pi tau) plus the
/// multiple of the tooth-passing frequency closest to `near_hz` (e.g. the zero-order chatter
/// frequency or the dominant mode; the multiplier alone fixes it only up to such multiples).
double ChatterFrequency(std::complex<double> multiplier, double tau, double near_hz);

/// The boundary at the requested speeds, each started from hints_m (one per speed, > 0, e.g.
/// the zero-order lobes), near_hz as in ChatterFrequency (one per speed, may be NaN).
StabilityBoundary SemiDiscretizationLobes(const CuttingStructure& s, const MillingConditions& cut,
                                          const std::vector<double>& rpm, const std::vector<double>& hints_m,
                                          const std::vector<double>& near_hz, const SemiDiscretizationOptions& options);

}  // namespace identify
