#include "fit/local_solvers.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <nlopt.hpp>
#include <vector>

#include "fit/cost_functions.hpp"

namespace identify::internal {
namespace {

struct SimplexContext {
  const IdentificationProblem* problem;
  FitWorkspace* ws;
  bool with_receptance;
};

double SimplexObjective(unsigned n, const double* x, double* grad, void* data) {
  auto* ctx = static_cast<SimplexContext*>(data);
  const double v = ctx->problem->Objective(Eigen::Map<const Eigen::VectorXd>(x, n), ctx->with_receptance, ctx->ws);
  // The simplex needs a finite value: an unphysical point is worse than any physical one.
  return std::isfinite(v) ? v : 1e300;
}

}  // namespace

LocalResult Simplex(const IdentificationProblem& problem, const Eigen::VectorXd& x0, int max_evaluations,
                    bool with_receptance, FitWorkspace* ws) {
  const int n = problem.num_free();
  LocalResult out;
  std::vector<double> x(x0.data(), x0.data() + n);
  const Eigen::VectorXd lo = problem.LowerX(), hi = problem.UpperX();
  for (int i = 0; i < n; ++i) x[static_cast<size_t>(i)] = std::clamp(x[static_cast<size_t>(i)], lo[i], hi[i]);
  nlopt::opt opt(nlopt::LN_NELDERMEAD, static_cast<unsigned>(n));
  opt.set_lower_bounds(std::vector<double>(lo.data(), lo.data() + n));
  opt.set_upper_bounds(std::vector<double>(hi.data(), hi.data() + n));
  SimplexContext ctx{&problem, ws, with_receptance};
  opt.set_min_objective(&SimplexObjective, &ctx);
  opt.set_maxeval(max_evaluations);
  opt.set_xtol_abs(1e-4);  // in log p: 0.01 %; Ceres refines further
  // Initial simplex: 0.3 in log p (35 %), or 10 % of the range for linear parameters.
  std::vector<double> step(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i)
    step[static_cast<size_t>(i)] =
        problem.parameters()[static_cast<size_t>(problem.free()[static_cast<size_t>(i)])].log_scale
            ? 0.3
            : 0.1 * (hi[i] - lo[i]);
  opt.set_initial_step(step);
  double f = std::numeric_limits<double>::infinity();
  try {
    const nlopt::result r = opt.optimize(x, f);
    // Any other stop is a limit (the evaluation budget; no time or value limit is set).
    out.termination = r == nlopt::XTOL_REACHED || r == nlopt::FTOL_REACHED || r == nlopt::SUCCESS
                          ? FitTermination::kConverged
                          : FitTermination::kIterationLimit;
    out.message = r == nlopt::MAXEVAL_REACHED ? "simplex stopped at its evaluation budget" : "";
  } catch (const nlopt::roundoff_limited&) {
    // A usable result: the simplex cannot improve further in floating point.
    out.termination = FitTermination::kConverged;
    out.message = "simplex roundoff-limited (usable)";
  } catch (const std::exception& e) {
    out.termination = FitTermination::kSolverFailure;
    out.message = std::string("simplex failed: ") + e.what();
  }
  out.x = Eigen::Map<Eigen::VectorXd>(x.data(), n);
  out.cost = problem.Objective(out.x, with_receptance, ws);
  out.iterations = opt.get_numevals();
  return out;
}

LocalResult LevenbergMarquardt(const IdentificationProblem& problem, const Eigen::VectorXd& x0, bool with_receptance,
                               int max_iterations) {
  const int n = problem.num_free();
  LocalResult out;
  out.x = x0.cwiseMax(problem.LowerX()).cwiseMin(problem.UpperX());
  FitWorkspace ws = problem.MakeWorkspace();
  if (!problem.Evaluate(out.x, &ws)) {
    out.cost = std::numeric_limits<double>::infinity();
    out.message = "start is not a physical model: " + ws.failure;
    return out;
  }
  if (n == 0 || (problem.num_modal_residuals() == 0 && !with_receptance)) {
    // Nothing to move or nothing to fit to (no measured modes and the receptance left out):
    // Ceres would have no parameter block to bound.
    out.cost = problem.Objective(out.x, with_receptance, &ws);
    out.termination = FitTermination::kConverged;
    out.message = n == 0 ? "no free parameter" : "no residual to fit: no measured modes, receptance term off";
    return out;
  }
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem cp(po);
  double* x = out.x.data();
  const auto evaluation = std::make_shared<SharedEvaluation>(&problem);
  if (problem.num_modal_residuals() > 0) cp.AddResidualBlock(new ModalCost(&problem, evaluation), nullptr, x);
  if (with_receptance) cp.AddResidualBlock(new ReceptanceCost(&problem, evaluation), nullptr, x);
  for (int i = 0; i < n; ++i) {
    cp.SetParameterLowerBound(x, i, problem.LowerX()[i]);
    cp.SetParameterUpperBound(x, i, problem.UpperX()[i]);
  }
  ceres::Solver::Options so;
  // Few parameters, many residuals: the normal equations are 10 x 10, far cheaper than a QR of
  // the 10^4 x 10 Jacobian, and well enough conditioned in log p.
  so.linear_solver_type = with_receptance ? ceres::DENSE_NORMAL_CHOLESKY : ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = 1e-10;
  so.parameter_tolerance = 1e-10;
  so.gradient_tolerance = 1e-12;
  // With bounds, Ceres follows each step with a projected line search; its default (cubic)
  // interpolation evaluates the gradient, a whole Jacobian, at every trial point. Bisection
  // needs the cost alone: the same Armijo test of the same steps at a fraction of the cost.
  so.line_search_interpolation_type = ceres::BISECTION;
  so.logging_type = ceres::SILENT;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &cp, &summary);
  out.iterations = static_cast<int>(summary.iterations.size());
  out.termination = summary.termination_type == ceres::CONVERGENCE      ? FitTermination::kConverged
                    : summary.termination_type == ceres::NO_CONVERGENCE ? FitTermination::kIterationLimit
                                                                        : FitTermination::kSolverFailure;
  if (summary.termination_type == ceres::FAILURE) out.message = summary.message;
  if (summary.termination_type == ceres::NO_CONVERGENCE)
    out.message = "Levenberg-Marquardt used its budget of " + std::to_string(max_iterations) + " iterations";
  out.cost = problem.Objective(out.x, with_receptance, &ws);
  return out;
}

namespace {

// A move must lower the modal objective by more than this fraction: less is rounding in the
// Levenberg-Marquardt's end point, and would keep the rounds going for nothing.
constexpr double kMinImprovement = 1e-6;

// For each DOF: the positions in x of its k and of its b (or eta), -1 if fixed.
struct DofColumns {
  std::vector<int> k, b;
};

DofColumns DofColumnsOf(const IdentificationProblem& problem) {
  const int ndof = problem.model().num_dofs();
  DofColumns cols{std::vector<int>(static_cast<size_t>(ndof), -1), std::vector<int>(static_cast<size_t>(ndof), -1)};
  const auto& free = problem.free();
  for (size_t q = 0; q < free.size(); ++q) {
    const ParameterInfo& p = problem.parameters()[static_cast<size_t>(free[q])];
    if (p.kind == ParameterKind::kStiffness) cols.k[static_cast<size_t>(p.target)] = static_cast<int>(q);
    if (p.kind == ParameterKind::kDamping) cols.b[static_cast<size_t>(p.target)] = static_cast<int>(q);
  }
  return cols;
}

// (a) Exchange the natural frequencies k/M_ii of two DOFs: k_i' = M_ii w_j^2, k_j' = M_jj w_i^2;
// dampings follow, b ~ sqrt(k M) ~ M w, keeping each ratio zeta.
void AddFrequencyExchanges(const DofColumns& cols, const Eigen::VectorXd& Mii, const Eigen::VectorXd& x,
                           std::vector<Eigen::VectorXd>* candidates) {
  const int ndof = static_cast<int>(cols.k.size());
  for (int i = 0; i < ndof; ++i) {
    for (int j = i + 1; j < ndof; ++j) {
      const int ki = cols.k[static_cast<size_t>(i)], kj = cols.k[static_cast<size_t>(j)];
      if (ki < 0 || kj < 0) continue;
      Eigen::VectorXd y = x;
      const double shift = std::log(Mii[i] / Mii[j]);
      y[ki] = x[kj] + shift;
      y[kj] = x[ki] - shift;
      const int bi = cols.b[static_cast<size_t>(i)], bj = cols.b[static_cast<size_t>(j)];
      if (bi >= 0 && bj >= 0) {
        y[bi] = x[bj] + shift;
        y[bj] = x[bi] - shift;
      }
      candidates->push_back(y);
    }
  }
}

// (b) Exchange the measured modes two model modes are paired with: scale the stiffness of the
// DOF that holds most of each mode's strain energy by (w_target / w_now)^2. Unlike (a) this
// follows the model's own (coupled) modes.
void AddModeExchanges(const IdentificationProblem& problem, const DofColumns& cols, const Eigen::VectorXd& x,
                      std::vector<Eigen::VectorXd>* candidates) {
  FitWorkspace w = problem.MakeWorkspace();
  if (!problem.Evaluate(x, &w)) return;
  const ModePairing pairing = problem.PairModes(w);
  const int m = static_cast<int>(pairing.model_pole.size());
  const int ndof = static_cast<int>(cols.k.size());
  auto dominant = [&](int pole) {
    int arg = -1;
    double top = -1;
    for (int q = 0; q < ndof; ++q) {
      const double e = w.mbk.K(q, q) * std::norm(w.solution.U(q, pole));
      if (e > top && cols.k[static_cast<size_t>(q)] >= 0) top = e, arg = q;
    }
    return arg;
  };
  for (int a = 0; a < m; ++a) {
    for (int b = a + 1; b < m; ++b) {
      const int pa = pairing.model_pole[static_cast<size_t>(a)], pb = pairing.model_pole[static_cast<size_t>(b)];
      if (pa < 0 || pb < 0) continue;
      const int da = dominant(pa), db = dominant(pb);
      if (da < 0 || db < 0 || da == db) continue;
      const double fa = problem.data().modes[static_cast<size_t>(a)].f_hz,
                   fb = problem.data().modes[static_cast<size_t>(b)].f_hz;
      const double wa = NaturalFrequencyHz(w.solution.s[pa]), wb = NaturalFrequencyHz(w.solution.s[pb]);
      Eigen::VectorXd y = x;
      // Mode pa moves to fb, mode pb to fa.
      y[cols.k[static_cast<size_t>(da)]] += 2.0 * std::log(fb / wa);
      y[cols.k[static_cast<size_t>(db)]] += 2.0 * std::log(fa / wb);
      if (cols.b[static_cast<size_t>(da)] >= 0) y[cols.b[static_cast<size_t>(da)]] += std::log(fb / wa);
      if (cols.b[static_cast<size_t>(db)] >= 0) y[cols.b[static_cast<size_t>(db)]] += std::log(fa / wb);
      candidates->push_back(y);
    }
  }
}

// The best of `start` and the candidates after a few iterations each (which tell whether the
// exchanged assignment leads anywhere better).
LocalResult BestScreened(const IdentificationProblem& problem, std::vector<Eigen::VectorXd> candidates,
                         const LocalResult& start, int screen_iterations) {
  LocalResult best = start;
  for (Eigen::VectorXd& y : candidates) {
    y = y.cwiseMax(problem.LowerX()).cwiseMin(problem.UpperX());
    const LocalResult trial = LevenbergMarquardt(problem, y, false, screen_iterations);
    if (trial.cost < best.cost * (1.0 - kMinImprovement)) best = trial;
  }
  return best;
}

}  // namespace

LocalResult AssignmentMoves(const IdentificationProblem& problem, const LocalResult& start,
                            const AssignmentMoveOptions& options,
                            const std::function<bool(const Eigen::VectorXd&)>& known_optimum) {
  const DofColumns cols = DofColumnsOf(problem);
  const Eigen::VectorXd Mii = problem.MakeWorkspace().mbk.M.diagonal();
  LocalResult best = start;
  for (int round = 0; round < options.max_rounds; ++round) {
    if (known_optimum && known_optimum(best.x)) break;
    std::vector<Eigen::VectorXd> candidates;
    AddFrequencyExchanges(cols, Mii, best.x, &candidates);
    AddModeExchanges(problem, cols, best.x, &candidates);
    const LocalResult round_best = BestScreened(problem, std::move(candidates), best, options.screen_iterations);
    if (!(round_best.cost < best.cost * (1.0 - kMinImprovement))) break;
    best = LevenbergMarquardt(problem, round_best.x, false, options.polish_iterations);
  }
  return best;
}

void RecordRefinement(const LocalResult& refinement, FitResult* result) {
  if (result->ok())
    result->termination = refinement.termination == FitTermination::kConverged ||
                                  refinement.termination == FitTermination::kIterationLimit
                              ? refinement.termination
                              : FitTermination::kSolverFailure;
  if (!refinement.converged())
    result->warnings.push_back("the refinement stopped before meeting its tolerance" +
                               (refinement.message.empty() ? std::string() : ": " + refinement.message));
}

}  // namespace identify::internal
