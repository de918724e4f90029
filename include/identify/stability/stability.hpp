// Stability lobes of a machine model (and of a measured tip FRF) for one milling operation: the
// critical axial depth of cut at each spindle speed, by the zero-order solution (frequency domain,
// stability/zero_order.hpp) or by semi-discretization (time domain, stability/semi_discretization.hpp),
// with a 95 % band from the fit's covariance when the model carries one.
//
// The band is a linearisation (the delta method): the derivative of the critical depth at each
// speed with respect to every machine parameter in the covariance (stiffnesses, dampings, loss
// factors, couplings, masses; observation parameters do not change the machine) by central
// differences of half a standard deviation, then depth +- 1.96 sqrt(J Sigma J^T). For
// semi-discretization the derivative comes from the implicit function rho(a*, theta) = 1:
// da*/dtheta = -(d log rho / d theta) / (d log rho / d a), both by central differences at a*.
// Units: depth [m], speed [rpm], frequency [Hz].
#pragma once

#include <string>
#include <vector>

#include "identify/model/chain_model.hpp"
#include "identify/model/fit_record.hpp"
#include "identify/simulate/state_space.hpp"
#include "identify/stability/milling.hpp"
#include "identify/stability/semi_discretization.hpp"
#include "identify/stability/tip_receptance.hpp"
#include "identify/stability/zero_order.hpp"

namespace identify {

enum class StabilityMethod { kZeroOrder, kSemiDiscretization };
const char* ToString(StabilityMethod method);  ///< "zoa" | "sd"

struct StabilityOptions {
  MillingConditions cut;
  std::vector<double> rpm;  ///< requested speeds [rpm], increasing, > 0
  StabilityMethod method = StabilityMethod::kZeroOrder;
  SemiDiscretizationOptions sd;
  HysteresisOptions hysteresis;  ///< time-domain form of hysteretic joints (semi-discretization)
  double f_max_hz = 0.0;         ///< highest chatter frequency considered (0: twice the highest mode)
  bool band = true;              ///< the 95 % band when the model has a covariance
};

struct StabilityResult {
  StabilityMethod method = StabilityMethod::kZeroOrder;
  StabilityBoundary boundary;
  std::vector<double> depth_lo_m, depth_hi_m;  ///< the 95 % band (empty: none)
  std::string band_method;                     ///< how the band was made, or why there is none
  int band_parameters = 0;                     ///< parameters of the covariance the band propagates
  double min_depth_m = 0;  ///< lowest critical depth over the lobes (zero-order: refined; sd: over the speeds)
  double min_depth_chatter_hz = 0;
  std::vector<int> pockets;  ///< StablePockets of the boundary
  std::string source;        ///< "model" or the measurement's file
};

/// The lobes of the model at its (fitted) parameter values, with the band of `covariance` (a
/// fitted model file's, FitRecord::covariance; none if empty). Throws InputError when the model
/// has no measurement point or its matrices are not physical, NumericalError when its poles fail.
StabilityResult ModelStability(const ChainModel& model, const StabilityOptions& options,
                               const FittedCovariance& covariance = {});

/// The zero-order lobes of a measured tip receptance (no band).
StabilityResult MeasuredStability(const TipReceptance& tip, const StabilityOptions& options);

/// A range of requested speeds where the measured lobes leave the model's band (or, without a
/// band, differ from the model's depth at all): the largest difference there [m].
struct SpeedRange {
  double lo_rpm = 0, hi_rpm = 0;
  double largest_difference_m = 0;  ///< measured - model, the largest in magnitude
};
std::vector<SpeedRange> LobeDisagreements(const StabilityResult& model, const StabilityResult& measured);

}  // namespace identify
