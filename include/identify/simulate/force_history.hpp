// Force histories in and response histories out, for `identify simulate MODEL --force F.csv`.
//
// force-history/1 (input), CSV with '\n' or "\r\n" line ends:
//   optional comment lines starting with '#', then the header row `time_s` followed by one or
//   more of `F_x`, `F_y`, `F_z` (each at most once, any order; a missing component is zero), then
//   one row per sample: time [s] and the forces [N] at the measurement point along the machine
//   axes. At least two samples, uniformly spaced (t_k = t_0 + k dt within 1e-6 dt, dt > 0). The
//   force is taken linear between samples and the machine at rest at t_0.
//     # cutting force at the tool tip
//     time_s,F_x,F_y
//     0,0,0
//     0.0001,120.5,-40.2
//
// response-history/1 (output): `# key: value` header lines (format, model, parameters, point,
//   frame, method, units), the row time_s,u_x,u_y,u_z,v_x,v_y,v_z,a_x,a_y,a_z and one row per
//   input sample: displacement [m], velocity [m/s] and acceleration [m/s^2] at the measurement
//   point, machine frame, the model's own motion (no sensor rotation or window).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>

#include "identify/common/diagnostics.hpp"
#include "identify/model/chain_model.hpp"
#include "identify/simulate/state_space.hpp"

namespace identify {

struct ForceHistory {
  double t0 = 0.0;        ///< time of the first sample [s]
  double dt = 0.0;        ///< sample interval [s]
  Eigen::MatrixXd force;  ///< samples x 3: F_x, F_y, F_z [N]
};

/// Parses force-history/1 text; errors name the line and column (`force.csv:7: error: field
/// 'F_x': value "1;2" is not a number`). Returns nullopt iff an error was appended.
std::optional<ForceHistory> ParseForceHistory(std::string_view text, const std::string& file, Diagnostics* diagnostics);

/// response-history/1 text for the model's response `y` (samples x 9, SimulateForceHistory).
std::string FormatResponseHistory(const ChainModel& model, const StateSpaceModel& ss, const ForceHistory& force,
                                  const Eigen::MatrixXd& y);

}  // namespace identify
