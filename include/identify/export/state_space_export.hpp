// `identify export --format statespace`: the model's continuous-time state-space realisation
// (simulate/state_space.hpp) as JSON (format identify-statespace/1) and as a MATLAB v5 .mat file
// (libmatio) that MATLAB, Octave (load) and scipy (scipy.io.loadmat) read directly.
//
//   dx/dt = A x + B u,   y = C x + D u,   u = (F_x, F_y, F_z) [N] at the measurement point,
//   y = (u_x, u_y, u_z [m], v_x, v_y, v_z [m/s], a_x, a_y, a_z [m/s^2]) at that point,
//   machine frame, SI units; x = (X [rad | m], Xdot [rad/s | m/s], Maxwell coordinates q).
//
// JSON: {"format": "identify-statespace/1", "model": {name, file, parameters, generator},
//        "equations", "frame", "point", "states": [..], "inputs": [{"name", "unit"}],
//        "outputs": [{"name", "unit"}], "A": [[..]], "B", "C", "D" (arrays of rows),
//        "exact": bool, "hysteresis": [{dof, k, eta, reference_hz, k_static, k_m, tau_m, ...}],
//        "observation": text}
// .mat: A, B, C, D (double), state_names, input_names, input_units, output_names, output_units
//       (cell arrays of char), parameter_names, parameter_units (cells), parameter_values
//       (double column), format, model_name, model_file, equations, frame, point, notes (char).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "identify/model/chain_model.hpp"
#include "identify/simulate/state_space.hpp"

namespace identify {

inline constexpr const char* kStateSpaceFormat = "identify-statespace/1";

nlohmann::json StateSpaceToJson(const ChainModel& model, const StateSpaceModel& ss);

/// Writes the .mat file atomically (matio writes a temporary file, which then replaces `path`).
/// Throws IoError naming the path if it cannot be written.
void WriteStateSpaceMat(const std::filesystem::path& path, const ChainModel& model, const StateSpaceModel& ss);

}  // namespace identify
