// The tool tip's receptance in the plane of the cut: G(w) = [[Gxx, Gxy], [Gyx, Gyy]], G_ab = u_a / F_b
// [m/N] at angular frequency w [rad/s], exp(+i w t), machine frame, at the measurement point P
// (the tool tip). From a model it is the x, y block of the 3 x 3 receptance of the machine itself
// (modal/receptance.hpp; no sensor rotation, blow tilt or window decay: those belong to the test),
// summed over the modes or, for causal hysteretic joints, solved line by line. From a
// measurement it is the measured Hxx, Hxy, Hyx, Hyy, interpolated linearly between lines.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "identify/common/diagnostics.hpp"
#include "identify/dynamics/mbk.hpp"
#include "identify/measurement/frf_data.hpp"
#include "identify/modal/poles.hpp"

namespace identify {

/// The tip receptance sampled on a grid of angular frequencies, with (optionally) a way to
/// evaluate it anywhere in between.
struct TipReceptance {
  Eigen::VectorXd omega;            ///< [rad/s], increasing, > 0
  std::vector<Eigen::Matrix2cd> G;  ///< [m/N], one per entry of omega
  /// G at any w in [omega.front(), omega.back()] (empty: interpolate the samples).
  std::function<Eigen::Matrix2cd(double)> evaluate;
  std::string source;  ///< "model" or the measurement's file

  int size() const { return static_cast<int>(omega.size()); }
  Eigen::Matrix2cd At(double w) const;  ///< evaluate(w), or the linear interpolation of G
};

/// The x, y block of the machine's receptance at each w: modal superposition when the solution
/// is valid and not frequency dependent, else the direct solution (one LU per line).
std::vector<Eigen::Matrix2cd> ModelTipReceptance(const Mbk& mbk, const ModalSolution& solution,
                                                 const Eigen::VectorXd& omega);

/// A grid for the chatter frequency of a model: log-spaced from half the lowest to twice the
/// highest oscillating mode's frequency (capped at f_max_hz if > 0), fine enough that the
/// half-power band of the most lightly damped mode holds about 12 lines; `max_points` caps it.
Eigen::VectorXd ChatterFrequencyGrid(const ModalSolution& solution, double f_max_hz = 0.0, int max_points = 20000);

/// The model's tip receptance on `omega`, evaluable anywhere (for refining the minimum).
TipReceptance ModelTipReceptanceOn(const Mbk& mbk, const ModalSolution& solution, const Eigen::VectorXd& omega);

/// Lines whose coherence is below this in Hxx or Hyy are left out of the measured tip receptance
/// (noise there would draw lobes of its own; the cross terms, small, may be less coherent).
inline constexpr double kMinCoherence = 0.5;

/// The measured tip receptance: the channels Hxx, Hxy, Hyx, Hyy of `data` (as receptance), on the
/// lines where Hxx and Hyy have a coherence of at least kMinCoherence (all lines if the file has
/// no coherence). Throws InputError naming the file and the missing channel.
TipReceptance MeasuredTipReceptance(const FrfData& data);

}  // namespace identify
