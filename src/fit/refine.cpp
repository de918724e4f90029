#include "identify/fit/refine.hpp"

#include <cassert>
#include <chrono>
#include <cmath>

#include "fit/local_solvers.hpp"
#include "identify/model/parameters.hpp"

namespace identify {

FitResult RefineFit(const ChainModel& model, const FitData& data, const Eigen::VectorXd& values,
                    const FitOptions& fit_options, const RefineOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const ObjectiveWeights weights = ObjectiveWeightsOf(data, fit_options.weights);
  // The blows' tilts are refined with the rest, as Identify does.
  const ChainModel refined =
      fit_options.blow_directions ? WithFreeBlowDirections(model, data, fit_options.blow_bound) : model;
  const IdentificationProblem problem(refined, data, weights);
  const std::vector<ParameterInfo> given = ListParameters(model);
  assert(values.size() == static_cast<Eigen::Index>(given.size()));
  const Eigen::VectorXd start = ValuesByName(given, values, problem.parameters());
  const internal::LocalResult r = internal::LevenbergMarquardt(
      problem, problem.XOf(start).cwiseMax(problem.LowerX()).cwiseMin(problem.UpperX()), true, options.max_iterations);
  FitResult result;
  if (std::isfinite(r.cost)) {
    result = EvaluateAt(problem, r.x, options.with_covariance, fit_options);
    internal::RecordRefinement(r, &result);
  } else {
    result.termination = r.termination == FitTermination::kNoPhysicalStart ? FitTermination::kNoPhysicalStart
                                                                           : FitTermination::kNotPhysical;
    result.free_names = problem.free_names();
    result.warnings.push_back(r.message.empty() ? std::string("the start is not a physical model") : r.message);
  }
  result.starts_total = 1;
  result.starts_reached_best = result.ok() ? 1 : 0;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result.stage_seconds = {{"refinement", result.seconds}};
  return result;
}

}  // namespace identify
