// The local optimisers of the fit: the simplex (NLopt) and Levenberg-Marquardt (Ceres) on the
// modal or the whole objective, and the mode-assignment moves. Only src/fit sees NLopt and Ceres.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>

#include "identify/fit/fit.hpp"
#include "identify/fit/identification_problem.hpp"

namespace identify::internal {

struct LocalResult {
  Eigen::VectorXd x;
  double cost = 0;  ///< sum r^2 of the objective minimised
  /// kConverged, kIterationLimit or kSolverFailure; kNoPhysicalStart where the start is not a
  /// physical model (cost +inf).
  FitTermination termination = FitTermination::kNoPhysicalStart;
  int iterations = 0;
  std::string message;  ///< the optimiser's own words, for warnings
  bool converged() const { return termination == FitTermination::kConverged; }
};

/// Nelder-Mead simplex on the modal objective (receptance too if `with_receptance`).
LocalResult Simplex(const IdentificationProblem& problem, const Eigen::VectorXd& x0, int max_evaluations,
                    bool with_receptance, FitWorkspace* ws);

/// Levenberg-Marquardt on the modal residuals (and the receptance residuals if
/// `with_receptance`), re-pairing the modes until the pairing no longer changes.
LocalResult LevenbergMarquardt(const IdentificationProblem& problem, const Eigen::VectorXd& x0, bool with_receptance,
                               int max_iterations);

struct AssignmentMoveOptions {
  int max_rounds = 4;           ///< rounds, each keeping the best exchange (FitOptions::assignment_rounds)
  int screen_iterations = 6;    ///< Levenberg-Marquardt iterations that screen one exchange
  int polish_iterations = 100;  ///< Levenberg-Marquardt iterations after a round's best exchange
};

/// Exchanges the natural frequencies (k/M_ii) of pairs of DOFs and keeps the best improvement
/// of the modal objective after a short Levenberg-Marquardt, until none improves.
/// `known_optimum`, if given, is asked after each round whether x is an optimum already found
/// elsewhere; if so the moves stop there (the rest of the way is known).
LocalResult AssignmentMoves(const IdentificationProblem& problem, const LocalResult& start,
                            const AssignmentMoveOptions& options,
                            const std::function<bool(const Eigen::VectorXd&)>& known_optimum = nullptr);

/// Records how a refinement ended in `result`, made by EvaluateAt at its end point: its
/// termination where `result` holds an estimate (a refinement that left one stopped in one of
/// the three ways that do), and a warning where it stopped before its tolerance.
void RecordRefinement(const LocalResult& refinement, FitResult* result);

}  // namespace identify::internal
