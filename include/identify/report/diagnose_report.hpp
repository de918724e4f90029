// What a diagnosis hands to its user: the printed tables, the --json document, the HTML report.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "identify/diagnose/diagnose.hpp"
#include "identify/measurement/frf_data.hpp"

namespace identify {

struct DiagnoseRun {
  std::string model_path, frf_path, command;
  const ChainModel* model = nullptr;
  const FrfData* measured = nullptr;  ///< receptance
  const FitData* data = nullptr;
  const ModalEstimate* estimate = nullptr;
  const Diagnosis* diagnosis = nullptr;
};

/// The verdict in plain words: which effect explains the gap and by how much, or why none does.
std::string VerdictSentence(const Diagnosis& d);

std::string DiagnosisText(const DiagnoseRun& run);
/// {"verdict", "sentence", "effects": [...best first], "gap": {...}, "modes": [...], ...}
nlohmann::json DiagnosisJson(const DiagnoseRun& run);
nlohmann::json DiagnoseReportDocument(const DiagnoseRun& run);

}  // namespace identify
