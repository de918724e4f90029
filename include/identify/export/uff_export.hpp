// `identify export --format uff`: one universal file that a modal package (pyuff, ME'scope, LMS,
// FEMtools, ...) opens to display the model's modes:
//   dataset 15  the model's named points as nodes 1..n (coordinates in m, unstrained, machine
//               frame; definition and displacement coordinate system 0 = global);
//   dataset 82  one trace line through the points in file order, for the wire-frame;
//   dataset 55  one complex mode shape per pole with Im s > 0 (analysis type 3, complex
//               eigenvalue; data characteristic 2, 3 DOF translation; specific data type 8,
//               displacement; data type 5, complex): the displacement of every point,
//               u = L(point) U_j / sqrt(a_j), so that modal A = 1 and modal B = -s_j and the
//               residue between two nodes is u_i u_k^T; record 8 holds s_j (eigenvalue) in rad/s;
//   dataset 58  the model's 3 x 3 receptance at the measurement point (written by the measurement
//               stage's UFF 58 writer), 9 FRFs on the analyser's lines.
// The ID lines of every dataset name the model and its units; the 58 datasets' ID lines carry the
// parameters.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <string>
#include <vector>

#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/model/chain_model.hpp"

namespace identify {

/// Displacement of every named point in each listed mode (points x 3 per mode), scaled to unit
/// modal A, and the modes' poles: what dataset 55 holds.
struct PointModeShapes {
  std::vector<std::complex<double>> s;       ///< poles [rad/s]
  std::vector<Eigen::MatrixX3cd> shapes;     ///< per mode: points x 3 [m / sqrt(N m s)]
};
PointModeShapes ModeShapesAtPoints(const ChainModel& model, const ModalSolution& solution);

std::string FormatUff15(const ChainModel& model);
std::string FormatUff82(const ChainModel& model);
std::string FormatUff55(const ChainModel& model, const PointModeShapes& modes);

}  // namespace identify
