// The main job: fit every free stiffness and damping of a model to measured FRFs, robustly
// (independent of the start vector) and with honest uncertainty.
//
//  1. Simplex (NLopt LN_NELDERMEAD) from many starts, a space-filling (Latin hypercube) design
//     over the box, on both cores, on the modal part of the objective (frequencies, dampings,
//     residues of paired modes): its minima are few and wide.
//  2. From each simplex result, Ceres (Levenberg-Marquardt, analytic Jacobian) on the modal
//     residuals, then mode-assignment moves: several parameter sets reproduce the measured
//     frequencies with the modes assigned to different DOFs; exchanging the natural frequency
//     k_i/M_ii of two DOFs jumps between them, and the residues decide.
//  3. The best distinct optima are refined by Ceres on the whole objective (with the receptance
//     of every line); the best is the estimate, the next one is reported if it is nearly as good.
//  4. Covariance from the Jacobian at the optimum, scaled by the residual variance; 95 %
//     intervals, correlations, and the parameter combinations the data cannot determine.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "identify/common/progress.hpp"
#include "identify/fit/fit_data.hpp"
#include "identify/fit/identification_problem.hpp"
#include "identify/model/chain_model.hpp"

namespace identify {

/// Two fit-variable vectors closer than this in every component (2 % in log p) are the same
/// optimum: the multistart's end points, and the refined optima, are grouped by it.
inline constexpr double kSameOptimumDistance = 0.02;
/// Two optima whose objectives are within this ratio (1 %) are equally good: the starts within
/// it of the best "reached the best optimum", and a nested chain's optimum must be better by
/// more to count as a missed one (compare/).
inline constexpr double kSameObjectiveRatio = 1.01;

struct FitOptions {
  int starts = 64;              ///< multistart size (the first start is the model's start vector)
  unsigned long long seed = 1;  ///< of the space-filling design
  /// Width of the start design around the model's start values, in decades each side
  /// (clipped to the bounds); 0: the whole box of the bounds.
  double start_spread_decades = 0.0;
  int threads = 0;                  ///< 0: all cores
  int simplex_max_evaluations = 0;  ///< per start; 0: 30 per free parameter
  /// Levenberg-Marquardt iterations after each start's simplex, on the search objective: they
  /// take the simplex's end point the rest of the way to its minimum.
  int search_iterations = 50;
  /// Levenberg-Marquardt iterations of each polish on the modal terms with the measurement's own
  /// uncertainties (of the distinct search optima, and after the assignment moves).
  int polish_iterations = 100;
  int refine_max_iterations = 200;          ///< Levenberg-Marquardt iterations of the final refinement
  int refine_candidates = 3;                ///< distinct optima refined on the whole objective
  std::optional<ObjectiveWeights> weights;  ///< default: the model file's fit.weights (FitData::settings)
  bool assignment_moves = true;             ///< step 2's DOF exchanges (off: the plain multistart)
  /// Uncertainties the global stage (steps 1-2) assumes for the modal terms. Wider than the
  /// measurement's, for frequencies above all: the measured frequencies alone are met by many
  /// parameter sets, and it is the residues (amplitude and direction at P) that tell them apart,
  /// so the search must not drown them. The refinement uses the measurement's own uncertainties.
  ModalUncertaintyFloor search_floors{0.05, 0.2, 0.1};
  /// Rounds of assignment moves per basin, each keeping the best exchange and polishing it (they
  /// stop earlier once no exchange improves the modal objective).
  int assignment_rounds = 4;
  int assignment_screen_iterations = 6;  ///< Levenberg-Marquardt iterations that screen one exchange
  /// A parameter is poorly identifiable when its 95 % interval spans more than this factor.
  double identifiable_factor = 2.0;
  /// Fit the mean tilt of the hammer blows of each measured excitation (blow_<b>_<c>, within
  /// +-blow_bound rad) together with the machine, after the search: the H1 average of a few
  /// hand-held blows keeps their mean tilt, and left out it shows as a misfit the machine's
  /// parameters would bend to explain.
  bool blow_directions = true;
  double blow_bound = 0.1;
};

struct ParameterEstimate {
  std::string name, unit;
  double value = 0;                 ///< [SI]
  double ci95_lo = 0, ci95_hi = 0;  ///< 95 % interval (log-normal for log-scaled parameters)
  double std_x = 0;                 ///< standard deviation in the fit's variable (log p or p)
  bool log_scale = true;
  bool identifiable = true;
  bool at_bound = false;  ///< the estimate sits on a bound: the interval is not meaningful
  double start = 0;       ///< the model's start value
};

/// One row of the measured-versus-fitted modal table.
struct ModeComparison {
  int measured = -1;  ///< index into FitData::modes, or -1 for a model mode no measured mode matches
  int model_pole = -1;
  double f_measured = 0, f_fitted = 0, zeta_measured = 0, zeta_fitted = 0;
  double mac = 0;        ///< of the residue patterns at the measured channels
  char direction = 'x';  ///< where the fitted mode moves P most
};

struct ChannelMisfit {
  std::string name;
  double relative_rms = 0;   ///< sqrt(sum g^2 |H_fit - H_meas|^2 / sum g^2 |H_meas|^2) on the band
  double chi2_per_line = 0;  ///< mean of |standardised residual|^2 over lines (2 per line)
};

/// Why the fit stopped, in the manner of Ceres' TerminationType. The first four leave an
/// estimate (FitResult::ok()), the last three none.
enum class FitTermination {
  kConverged,           ///< the refinement met its tolerance
  kIterationLimit,      ///< the refinement used its iterations before meeting its tolerance
  kSolverFailure,       ///< the refinement stopped on a numerical failure; the estimate is where it stopped
  kEvaluated,           ///< no optimisation: the result at given values (EvaluateAt)
  kNoPhysicalStart,     ///< no start gave a physical model (every evaluation failed)
  kNotPhysical,         ///< the model is not physical at the final values
  kObjectiveNotFinite,  ///< the objective is NaN or infinite at the final values
};

/// "CONVERGENCE", "NO_CONVERGENCE", ... (Ceres' words where it has one), for the reports.
const char* ToString(FitTermination termination);

/// The fit's result, in the manner of Ceres' Solver::Summary: why it stopped, what it found, and
/// BriefReport() / FullReport() in plain text (the tool's own report is report/fit_report.hpp's).
struct FitResult {
  FitTermination termination = FitTermination::kNotPhysical;
  /// An estimate exists (Ceres' IsSolutionUsable); false: no start gave a physical model, or
  /// the model is not physical or its objective not finite at the final values.
  bool ok() const {
    return termination == FitTermination::kConverged || termination == FitTermination::kIterationLimit ||
           termination == FitTermination::kSolverFailure || termination == FitTermination::kEvaluated;
  }
  bool converged() const { return termination == FitTermination::kConverged; }  ///< met its tolerance
  /// One line: termination, objective, misfit, starts at the best optimum.
  std::string BriefReport() const;
  /// A few lines: the termination, the objective's parts, the free parameters and residuals, the
  /// multistart, the stages' times and the warnings.
  std::string FullReport() const;

  std::vector<std::string> warnings;  ///< at bounds, unpaired modes, no convergence, ...
  std::vector<std::string> free_names;
  Eigen::VectorXd x;       ///< fit variables at the optimum
  Eigen::VectorXd values;  ///< all parameter values (ListParameters order)
  double objective = 0;    ///< sum r^2 at the optimum
  double modal_objective = 0, receptance_objective = 0;
  int num_residuals = 0;                      ///< of the receptance (likelihood) part
  std::vector<ParameterEstimate> parameters;  ///< the free ones
  Eigen::MatrixXd covariance_x;               ///< of x
  Eigen::MatrixXd correlation;
  std::vector<std::string> identifiability;  ///< plain sentences on what the data cannot determine
  Eigen::VectorXd singular_values;           ///< of the scaled Jacobian, largest first
  /// Correlation of the noise between lines k = 1, 2, ... apart (estimated from the residuals,
  /// pooled over channels; empty: none beyond its own noise); it widens the intervals.
  std::vector<std::complex<double>> noise_line_correlation;
  std::vector<ModeComparison> modes;
  std::vector<ChannelMisfit> channels;
  double misfit_total = 0;        ///< relative RMS over all channels
  double start_misfit_total = 0;  ///< the same at the model's start values
  int starts_total = 0, starts_reached_best = 0;
  /// Per start: the modal objective where it ended (after simplex, LM and assignment moves),
  /// and whether that is the best optimum.
  std::vector<double> start_costs;
  std::vector<Eigen::VectorXd> start_values;  ///< all parameter values where each start ended (input model order)
  std::vector<bool> start_reached_best;
  /// Another distinct optimum: its objective relative to the best (1.02 = 2 % worse), values.
  std::optional<std::pair<double, Eigen::VectorXd>> alternative;  ///< values in the input model's order
  double seconds = 0;
  std::vector<std::pair<std::string, double>> stage_seconds;  ///< multistart, refinement, intervals
  ChainModel fitted_model;                                    ///< the input model with the fitted values
  FittedCovariance fitted_covariance;  ///< of fitted_model's free parameters in SI (its model file's)
};

/// Fits `model` to `data` (whose `modes` hold the estimator's measured modes): the multistart
/// search and refinement of the machine's parameters, then, with options.blow_directions, the
/// refinement of everything together with the blows' tilts. Never throws for numerical trouble:
/// it is in termination and warnings.
FitResult Identify(const ChainModel& model, const FitData& data, const FitOptions& options, Progress* progress);

/// The fit's result at given parameter values (no optimisation; termination kEvaluated, or why
/// there is no estimate there): modal table, misfit, and the covariance of x if
/// `with_covariance`. Used for the start values and by compare/diagnose.
FitResult EvaluateAt(const IdentificationProblem& problem, const Eigen::VectorXd& x, bool with_covariance,
                     const FitOptions& options);

/// `model` with the blow tilts of every excitation the data measure free (within +-bound rad;
/// only towards directions some DOF moves P along, the others do nothing). Tilts the model
/// already frees are kept.
ChainModel WithFreeBlowDirections(const ChainModel& model, const FitData& data, double bound);

/// The correlation between the standardised receptance residuals `r` (ReceptanceResiduals'
/// order) of lines k = 1, 2, ... apart, pooled over the channels, for as long as it stands out of
/// its estimation noise.
std::vector<std::complex<double>> LineCorrelation(const FitData& data, const Eigen::VectorXd& r);

/// Relative RMS misfit of model receptances (lines x channels) against the data.
std::vector<ChannelMisfit> ChannelMisfits(const FitData& data, const Eigen::MatrixXcd& model, double* total);

}  // namespace identify
