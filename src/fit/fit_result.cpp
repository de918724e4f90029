// FitResult's own plain-text summaries, in the manner of Ceres' Solver::Summary::BriefReport
// and FullReport: for logs and tests; the tool's report is report/fit_report.hpp's.
#include <fmt/format.h>
#include <cmath>

#include "identify/fit/fit.hpp"

namespace identify {
namespace {

std::string Percent(double x) { return std::isfinite(x) ? fmt::format("{:.2f} %", 100.0 * x) : "-"; }

// One row of the full report: the label left, the value right of a fixed column.
std::string Row(const std::string& label, const std::string& value) { return fmt::format("{:<30}{}\n", label, value); }

}  // namespace

const char* ToString(FitTermination termination) {
  switch (termination) {
    case FitTermination::kConverged: return "CONVERGENCE";
    case FitTermination::kIterationLimit: return "NO_CONVERGENCE";
    case FitTermination::kSolverFailure: return "FAILURE";
    case FitTermination::kEvaluated: return "EVALUATED";
    case FitTermination::kNoPhysicalStart: return "NO_PHYSICAL_START";
    case FitTermination::kNotPhysical: return "NOT_PHYSICAL";
    case FitTermination::kObjectiveNotFinite: return "OBJECTIVE_NOT_FINITE";
  }
  return "UNKNOWN";
}

std::string FitResult::BriefReport() const {
  if (!ok()) return fmt::format("identify fit: no estimate, Termination: {}", ToString(termination));
  return fmt::format("identify fit: Objective: {:e}, Misfit: {}, Starts at best: {}/{}, Termination: {}", objective,
                     Percent(misfit_total), starts_reached_best, starts_total, ToString(termination));
}

std::string FitResult::FullReport() const {
  std::string o = "identify fit report\n\n";
  o += Row("Free parameters", fmt::format("{}", free_names.size()));
  if (ok()) {
    o += Row("Receptance residuals", fmt::format("{}", num_residuals));
    o += Row("Objective",
             fmt::format("{:e} (modal {:e}, receptance {:e})", objective, modal_objective, receptance_objective));
    o += Row("Misfit", fmt::format("{} (start values {})", Percent(misfit_total), Percent(start_misfit_total)));
    int identifiable = 0;
    for (const ParameterEstimate& p : parameters) identifiable += p.identifiable;
    o += Row("Identifiable parameters", fmt::format("{} of {}", identifiable, parameters.size()));
  }
  o += Row("Starts at the best optimum", fmt::format("{} of {}", starts_reached_best, starts_total));
  if (alternative) o += Row("Another optimum", fmt::format("{:.3g} % worse", 100.0 * (alternative->first - 1.0)));
  std::string stages;
  for (const auto& [name, s] : stage_seconds)
    stages += fmt::format("{}{} {:.2f} s", stages.empty() ? "" : ", ", name, s);
  o += Row("Time", fmt::format("{:.2f} s", seconds) + (stages.empty() ? "" : " (" + stages + ")"));
  o += Row("Termination", ToString(termination));
  for (const std::string& w : warnings) o += "Warning: " + w + "\n";
  return o;
}

}  // namespace identify
