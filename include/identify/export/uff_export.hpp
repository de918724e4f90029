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
// Metadata: dataset 151 names the model and the program, 164 the units (SI: m, N, s); the ID
// lines of each 55 name the model, its units and its parameters (as many as fit in two lines);
// each 58's ID lines name its channel.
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
  std::vector<std::complex<double>> s;    ///< poles [rad/s]
  std::vector<Eigen::MatrixX3cd> shapes;  ///< per mode: points x 3 [m / sqrt(N m s)]
};
PointModeShapes ModeShapesAtPoints(const ChainModel& model, const ModalSolution& solution);

/// The whole file: 151 (header: model, program), 164 (units: SI), 15, 82, 55 and the 9 FRFs of the
/// model's receptance H_ab at the measurement point (machine frame, m/N) on `freq_hz` as 58.
std::string FormatModelUff(const ChainModel& model, const Mbk& mbk, const ModalSolution& solution,
                           const Eigen::VectorXd& freq_hz);

std::string FormatUff151(const ChainModel& model);
std::string FormatUff164();
std::string FormatUff15(const ChainModel& model);
std::string FormatUff82(const ChainModel& model);
std::string FormatUff55(const ChainModel& model, const PointModeShapes& modes);

}  // namespace identify
