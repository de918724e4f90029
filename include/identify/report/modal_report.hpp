// What `identify modal` hands to its user as an HTML report (report/html_report.hpp): the
// stabilisation diagram with the selected poles and the CMIF, the FRFs measured against the
// LSFD modal model per channel with the coherence beneath, the modal table and the fit quality
// per channel. The stabilisation section is shared with the fit report.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "identify/estimation/modal_estimation.hpp"
#include "identify/measurement/frf_data.hpp"

namespace identify {

/// Everything one `identify modal` run produced (pointers non-null, owned by the caller).
struct ModalRun {
  std::string frf_path, command;
  const FrfData* data = nullptr;  ///< the file as read (any quantity)
  const ModalEstimate* estimate = nullptr;
};

/// The stabilisation diagram of sub-band `band` of the estimate (0: the whole band) with the
/// selected modes, and (with_cmif) the estimate's CMIF.
nlohmann::json EstimateStabilisationSection(const ModalEstimate& estimate, int band, const std::string& id,
                                            const std::string& title, bool with_cmif = true);

/// The HTML report's document.
nlohmann::json ModalReportDocument(const ModalRun& run);

}  // namespace identify
