// Least-squares frequency-domain (LSFD) estimation of residues for known poles, with lower and
// upper residual terms, in the residue convention of modal/poles.hpp:
//   H_c(w) = sum_j [ R_jc / (i w - s_j) + conj(R_jc) / (i w - conj(s_j)) ] + UR_c - LR_c / w^2
// (receptance [m/N]; R_jc [m/N rad/s]; UR_c [m/N]; LR_c [N^-1 m rad^2/s^2]; s_j with Re < 0, Im > 0).
// The unknowns are real (Re R, Im R, UR, LR): the model is that of a real structure. Each channel
// is fitted on its own, weighted by FrfMatrix::weight.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "identify/estimation/frf_matrix.hpp"

namespace identify {

struct ResidueFit {
  Eigen::MatrixXcd residues;     ///< channels x poles: R_jc [m/N rad/s]
  Eigen::VectorXd upper;         ///< UR_c per channel [m/N]; 0 if not fitted
  Eigen::VectorXd lower;         ///< LR_c per channel [m/N rad^2/s^2]; 0 if not fitted
  Eigen::VectorXd weighted_rss;  ///< per channel: sum over lines of |w (H - H_model)|^2
};

/// The LSFD problem of a set of poles with each channel factored once: the Householder QR of the
/// weighted [A y] (A the basis, scaled to unit columns; y the data) leaves a triangle of
/// 2 poles + residual terms + 1 columns, from which the fit and its misfit follow, the misfit
/// without each pole too, and from which a pole is removed by factoring that small triangle again
/// without its two columns (Q is orthogonal: ||A x - y|| is ||R [x; -1]||), instead of fitting the
/// lines anew.
class ResidueProblem {
 public:
  /// `poles` with Im s > 0, on the lines and weights of `H`.
  ResidueProblem(const FrfMatrix& H, const Eigen::VectorXcd& poles, bool lower_residual, bool upper_residual);

  int num_poles() const { return poles_; }
  /// The fit of the poles still in the problem, in their order.
  ResidueFit Fit() const;
  /// rss_without(c, j): the weighted misfit of channel c with pole j left out (the same residual
  /// terms). For the significance of modes.
  Eigen::MatrixXd MisfitWithoutEachPole() const;
  /// Leaves pole j (0 <= j < num_poles()) out from now on; the later poles move down by one.
  void RemovePole(int j);

 private:
  struct Channel {
    Eigen::MatrixXd R;      // the triangle of [A y]: columns 2j, 2j+1 pole j, then UR, LR, y
    Eigen::VectorXd scale;  // of the columns of A
  };
  std::vector<Channel> channels_;
  int poles_ = 0;
  bool lower_ = false, upper_ = false;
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
