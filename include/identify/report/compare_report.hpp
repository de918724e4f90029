// What `identify compare` hands to its user: the printed ranking table and step (ii) table, the
// --json document and the HTML report.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "identify/compare/compare.hpp"
#include "identify/fit/fit_data.hpp"

namespace identify {

/// Everything one comparison produced (pointers non-null, owned by the caller).
struct CompareRun {
  std::vector<std::string> model_paths;  ///< parallel to comparison->models
  std::string frf_path, command;
  const FitData* data = nullptr;
  const Comparison* comparison = nullptr;
  CompareOptions options;
  bool patterns_only = false;  ///< step (ii) alone: no fits in `comparison`
};

/// The ranking table (rank, parameters, misfit, held-out misfit, AIC/BIC, worst interval,
/// identifiability, starts, verdict), misfit per channel, held-out misfit per cut, the
/// statistics used, the recommendation; then step (ii). With patterns_only, step (ii) alone.
std::string CompareResultText(const CompareRun& run);

/// Step (ii): per mode the measured direction at P and each chain's residual, G's rank.
std::string TipPatternsText(const CompareRun& run);

/// {"ranking": [{"model": path, "parameters": n, "aic", "bic", "heldout_misfit", "identifiable",
///   ...}, ...], "recommendation": "...", "statistics": {...}, "splits": [...], "tip_patterns": {...}}
nlohmann::json CompareResultJson(const CompareRun& run);

/// The HTML report's document (report/html_report.hpp): summary, recommendation, ranking table,
/// bars of in-sample and held-out misfit, per chain (best first) the measured receptance on the
/// fitted band overlaid with the chain's fit, misfit per channel and per cut, parameters, step (ii).
nlohmann::json CompareReportDocument(const CompareRun& run);

}  // namespace identify
