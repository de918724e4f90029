// What a fit run hands to its user: the printed tables, the --json document, the fitted model
// file, the FRF overlay CSV and the HTML report.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "identify/estimation/modal_estimation.hpp"
#include "identify/fit/fit.hpp"
#include "identify/measurement/frf_data.hpp"
#include "identify/model/chain_model.hpp"

namespace identify {

/// Everything one fit produced (all pointers non-null, owned by the caller).
struct FitRun {
  std::string model_path, frf_path, command;
  const ChainModel* model = nullptr;  ///< as loaded (start values)
  const FrfData* measured = nullptr;  ///< the whole measurement, as receptance
  const FitData* data = nullptr;      ///< the fitted band and channels, measured modes
  const ModalEstimate* estimate = nullptr;
  const FitResult* result = nullptr;
  FitOptions options;
};

/// The tables a person reads: parameters with intervals and identifiability, measured vs fitted
/// modes, misfit per channel, starts that reached the best optimum, warnings.
std::string FitResultText(const FitRun& run);

/// {"parameters": [...], "modes": [...], "misfit": {...}, "starts": {...}, "seconds": ..., ...}
nlohmann::json FitResultJson(const FitRun& run);

/// The input model with the fitted values, and a "fitted" block: measurement, objective,
/// parameters with intervals, covariance (every command accepts the file as a model).
nlohmann::json FittedModelJson(const FitRun& run);

/// freq_hz, then per channel: measured, start-model and fitted-model receptance (re, im) and
/// the coherence, on every line of the measurement; '#' header lines say what is what.
std::string FitFrfCsv(const FitRun& run);

/// The HTML report's document (see report/html_report.hpp).
nlohmann::json FitReportDocument(const FitRun& run);

}  // namespace identify
