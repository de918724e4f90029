// The paper's step (ii): can a chain's tip map G reproduce the measured displacement pattern of
// each mode at P? (Cosson et al. 2002, section 3, eqs. 2-5.)
//
// The measured pattern of a mode comes from its residues at P (modal estimate): for a symmetric
// model the 3 x 3 residue matrix is psi psi^T / a, so the measured block (responses x, y, z by
// the excitation directions of the test, x and y here) is psi psi_E^T / a: rank one, its left
// singular vector is the direction of psi (complex in general: non-proportional damping), and
// sigma_2 / sigma_1 says how far the measured block is from rank one (noise, or an effect the
// symmetric model lacks). The chain's DOF vector that reproduces it best is the least-squares
// solution of eq. (3), X = G^+ psi through the SVD of G (eq. 4 when G is square), and the
// residual |psi - G X| / |psi| is the share of the pattern the chain cannot produce.
//
// A G of rank 3 spans every direction at P: it reproduces every pattern exactly (residual 0),
// so this step discriminates only between chains whose G cannot span the measured directions
// (rank 2 or less, e.g. a chain of rotations about parallel axes). With one measurement point
// the step cannot see anything else; the fits of compare.hpp can.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "identify/fit/fit_data.hpp"
#include "identify/model/chain_model.hpp"

namespace identify {

/// The measured displacement pattern of one mode at P.
struct MeasuredTipPattern {
  int mode = -1;  ///< index into FitData::modes
  double f_hz = 0, zeta = 0;
  /// Direction of the displacement at P along the responses in `responses` (unit norm; phase
  /// such that its largest entry is real and positive). Empty if the mode has no usable residues.
  Eigen::VectorXcd psi;
  std::vector<int> responses;  ///< 0 x, 1 y, 2 z: the rows of psi
  int excitations = 0;         ///< columns of the residue block (excitation directions)
  double rank_one_ratio = 0;   ///< sigma_2 / sigma_1 of the block (0 with one excitation)
};

/// Patterns of every measured mode of `data` (its residues per fit channel). Only responses
/// measured for every excitation direction present are used (a complete block).
std::vector<MeasuredTipPattern> MeasuredTipPatterns(const FitData& data);

/// How one chain's G reproduces the measured patterns.
struct TipReproduction {
  Eigen::MatrixXd G;                ///< 3 x n tip map at the measurement point [m/rad | m/m]
  Eigen::VectorXd singular_values;  ///< of G restricted to the measured responses
  int rank = 0;                     ///< numerical rank (singular values above 1e-9 of the largest)
  int num_responses = 0;            ///< rows of G used (measured response directions)
  bool spans_all = false;           ///< rank == num_responses: every pattern is reproduced exactly
  /// Per pattern (same order as the input): |psi - G X| / |psi| [-], and X = G^+ psi (the
  /// minimum-norm least-squares DOF vector of the unit pattern, complex) [rad | m per m at P].
  std::vector<double> residual;
  std::vector<Eigen::VectorXcd> X;
  double worst_residual = 0;
};

/// Least squares of eq. (3) through the SVD of G for every pattern. Patterns without psi get a
/// NaN residual and an empty X.
TipReproduction ReproduceTipPatterns(const ChainModel& model, const std::vector<MeasuredTipPattern>& patterns);

/// The same for a given tip map (3 x n) (for tests and other points).
TipReproduction ReproduceTipPatterns(const Eigen::MatrixXd& G, const std::vector<MeasuredTipPattern>& patterns);

}  // namespace identify
