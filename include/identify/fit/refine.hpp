// A fit without the multistart: Levenberg-Marquardt on the whole objective (modal terms and
// receptance) from given parameter values, then the result as Identify's (modal table, misfit,
// intervals). For fits that are warm-started from a known optimum, such as the held-out fits of
// `identify compare` (a part of the data, started from the fit of the whole): the multistart has
// already found the basin, and a part of the data only moves the optimum within it.
#pragma once

#include <Eigen/Core>

#include "identify/fit/fit.hpp"

namespace identify {

struct RefineOptions {
  int max_iterations = 200;     ///< of the Levenberg-Marquardt refinement
  bool with_covariance = true;  ///< intervals and identifiability (an SVD of the Jacobian)
};

/// Refines all free parameters of `model` against `data` from `values` (all parameter values,
/// in ListParameters order; clamped to the bounds). `fit_options` supplies the objective weights
/// (default: the model file's, FitData::settings), the identifiability factor and the blow directions (freed as
/// Identify frees them; start at the model's values); its multistart settings are unused.
/// Never throws for numerical trouble: ok() is false when `values` is not a physical model,
/// converged() false when the refinement stopped before its tolerance (termination says why).
/// starts_total is 1 and starts_reached_best 1 if ok().
FitResult RefineFit(const ChainModel& model, const FitData& data, const Eigen::VectorXd& values,
                    const FitOptions& fit_options, const RefineOptions& options = {});

}  // namespace identify
