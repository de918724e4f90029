// Least-squares frequency-domain (LSFD) estimation of residues for known poles, with lower and
// upper residual terms, in the residue convention of modal/poles.hpp:
//   H_c(w) = sum_j [ R_jc / (i w - s_j) + conj(R_jc) / (i w - conj(s_j)) ] + UR_c - LR_c / w^2
// (receptance [m/N]; R_jc [m/N rad/s]; UR_c [m/N]; LR_c [N^-1 m rad^2/s^2]; s_j with Re < 0, Im > 0).
// The unknowns are real (Re R, Im R, UR, LR): the model is that of a real structure. Each channel
// is fitted on its own, weighted by FrfMatrix::weight.
#pragma once

#include <Eigen/Core>

#include "identify/estimation/frf_matrix.hpp"

namespace identify {

struct ResidueFit {
  Eigen::MatrixXcd residues;     ///< channels x poles: R_jc [m/N rad/s]
  Eigen::VectorXd upper;         ///< UR_c per channel [m/N]; 0 if not fitted
  Eigen::VectorXd lower;         ///< LR_c per channel [m/N rad^2/s^2]; 0 if not fitted
  Eigen::VectorXd weighted_rss;  ///< per channel: sum over lines of |w (H - H_model)|^2
};

/// Fits the residues of `poles` (Im s > 0) to every channel of `H`. With `misfit_without_each_pole`
/// set, that of MisfitWithoutEachPole() too, from the same weighted basis (built once per channel).
ResidueFit FitResidues(const FrfMatrix& H, const Eigen::VectorXcd& poles, bool lower_residual, bool upper_residual,
                       Eigen::MatrixXd* misfit_without_each_pole = nullptr);

/// The weighted misfit of every channel when each pole in turn is left out (same residual terms),
/// from the normal equations of the full fit: rss_without(c, j). For the significance of modes.
Eigen::MatrixXd MisfitWithoutEachPole(const FrfMatrix& H, const Eigen::VectorXcd& poles, bool lower_residual,
                                      bool upper_residual);

/// The modal model of one channel at the angular frequencies `omega` [rad/s] (receptance [m/N]).
Eigen::VectorXcd SynthesiseReceptance(const Eigen::VectorXcd& poles, const Eigen::VectorXcd& residues, double upper,
                                      double lower, const Eigen::VectorXd& omega);

}  // namespace identify
