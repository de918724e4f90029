#include "identify/report/modal_report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "identify/estimation/modal_estimate_io.hpp"
#include "identify/report/html_report.hpp"
#include "report/report_parts.hpp"

namespace identify {
namespace {

using report::NumberOrNull;

/// The summary's worst weighted correlation is "ok" from this value on (1: the same shape).
constexpr double kGoodCorrelation = 0.95;
/// The summary's worst weighted error is "ok" up to this relative error.
constexpr double kGoodError = 0.2;

PoleStability StabilityClass(char label) {
  return label == 's'                   ? PoleStability::kStable
         : label == 'd'                 ? PoleStability::kDamping
         : label == 'f' || label == 'v' ? PoleStability::kFrequency
                                        : PoleStability::kNew;
}

}  // namespace

nlohmann::json EstimateStabilisationSection(const ModalEstimate& estimate, int band, const std::string& id,
                                            const std::string& title, bool with_cmif) {
  std::vector<StabilisationPoint> poles;
  for (const auto& p : estimate.stabilisation)
    if (p.band == band) poles.push_back({p.order, p.f_hz, p.zeta, StabilityClass(p.Label())});
  std::vector<SelectedPole> selected;
  const double lo =
      band < static_cast<int>(estimate.sub_bands.size()) ? estimate.sub_bands[static_cast<size_t>(band)].first : 0.0;
  const double hi = band < static_cast<int>(estimate.sub_bands.size())
                        ? estimate.sub_bands[static_cast<size_t>(band)].second
                        : INFINITY;
  for (size_t i = 0; i < estimate.modes.size(); ++i)
    if (band == 0 || (estimate.modes[i].f_hz >= lo && estimate.modes[i].f_hz <= hi))
      selected.push_back(
          {estimate.modes[i].f_hz, estimate.modes[i].zeta, fmt::format("{}", i + 1)});  // "mode 1" labels overlap
  std::vector<Eigen::VectorXd> cmif;
  if (with_cmif)
    for (Eigen::Index q = 0; q < estimate.cmif.singular_values.cols(); ++q)
      cmif.push_back(estimate.cmif.singular_values.col(q));
  return StabilisationSection(id, title, poles, selected, with_cmif ? estimate.cmif.freq_hz : Eigen::VectorXd(), cmif);
}

namespace {

// How many modes, how well the modal model reproduces the FRFs.
nlohmann::json SummarySectionOf(const ModalEstimate& e) {
  double worst_corr = INFINITY, worst_err = 0.0;
  std::string worst_corr_channel, worst_err_channel;
  for (const auto& c : e.channels) {
    if (c.weighted_correlation < worst_corr) worst_corr = c.weighted_correlation, worst_corr_channel = c.name;
    if (c.weighted_relative_error > worst_err) worst_err = c.weighted_relative_error, worst_err_channel = c.name;
  }
  std::vector<SummaryItem> items;
  items.push_back(
      {"status", ToString(e.status), "", e.ok() ? ReportStatus::kOk : ReportStatus::kError, e.ok() ? "" : e.message});
  items.push_back({"modes", static_cast<int>(e.modes.size()), "",
                   e.modes.empty() ? ReportStatus::kWarning : ReportStatus::kOk,
                   fmt::format("{:.4g}-{:.4g} Hz", e.band_lo_hz, e.band_hi_hz)});
  items.push_back({"references", e.num_references, "", ReportStatus::kNone, "columns of the FRF matrix"});
  if (!e.channels.empty() && e.ok()) {
    items.push_back({"worst weighted correlation", worst_corr, "",
                     worst_corr >= kGoodCorrelation ? ReportStatus::kOk : ReportStatus::kWarning,
                     "channel " + worst_corr_channel + " (1 = same shape)"});
    items.push_back({"worst weighted error", 100 * worst_err, "%",
                     worst_err <= kGoodError ? ReportStatus::kOk : ReportStatus::kWarning,
                     "channel " + worst_err_channel});
  }
  return SummarySection("summary", "Summary", items);
}

// The stabilisation diagram of the band with the CMIF; the sub-bands' diagrams beneath.
void AddStabilisationSections(const ModalEstimate& e, nlohmann::json* doc) {
  nlohmann::json s = EstimateStabilisationSection(e, 0, "stabilisation", "Stabilisation diagram (pLSCF) and CMIF");
  s["nav_title"] = "Stabilisation";
  s["description"] =
      "Poles of every pLSCF model order on the band; the selected modes (refined) are marked. The complex mode "
      "indicator function (singular values of the FRF matrix at each line, right axis) is drawn over it: its peaks "
      "mark modes.";
  (*doc)["sections"].push_back(s);
  for (size_t b = 1; b < e.sub_bands.size(); ++b) {
    nlohmann::json sb =
        EstimateStabilisationSection(e, static_cast<int>(b), fmt::format("stabilisation-{}", b),
                                     fmt::format("Stabilisation diagram of the sub-band {:.4g}-{:.4g} Hz",
                                                 e.sub_bands[b].first, e.sub_bands[b].second),
                                     false);
    sb["nav_title"] = fmt::format("Sub-band {}", b);
    sb["description"] = "A narrower band resolves the modes far below the band's upper edge better.";
    (*doc)["sections"].push_back(sb);
  }
}

// The modal table, and each mode's spread over the stable orders and support.
void AddModalTableSections(const ModalEstimate& e, nlohmann::json* doc) {
  std::vector<ModeComparisonRow> rows;
  for (size_t i = 0; i < e.modes.size(); ++i) {
    ModeComparisonRow row;
    row.label = fmt::format("mode {}", i + 1);
    row.f_measured_hz = e.modes[i].f_hz;
    row.zeta_measured = e.modes[i].zeta;
    rows.push_back(row);
  }
  nlohmann::json s = ModalComparisonSection("modes", "Modal table", rows, "estimated (pLSCF + LSFD)", "model");
  s["nav_title"] = "Modes";
  (*doc)["sections"].push_back(s);

  std::vector<std::vector<nlohmann::json>> detail;
  for (size_t i = 0; i < e.modes.size(); ++i) {
    const EstimatedMode& m = e.modes[i];
    std::vector<nlohmann::json> row = {fmt::format("mode {}", i + 1),
                                       m.f_hz,
                                       NumberOrNull(m.f_hz_std),
                                       100 * m.zeta,
                                       NumberOrNull(100 * m.zeta_std),
                                       m.num_stable_orders,
                                       m.first_stable_order,
                                       NumberOrNull(100 * m.significance),
                                       NumberOrNull(m.residue_rank_ratio)};
    detail.push_back(row);
  }
  nlohmann::json t = TableSection("mode-detail", "Modes: spread over the stable orders and support",
                                  {"mode", "f [Hz]", "f spread [Hz]", "zeta [%]", "zeta spread [%]", "stable orders",
                                   "first stable order", "significance [%]", "residue rank ratio"},
                                  detail);
  t["nav_title"] = "Mode detail";
  t["description"] =
      "Spread: standard deviation over the orders the mode is stable in. Significance: the largest rise of a "
      "channel's weighted misfit without the mode. Residue rank ratio: sigma2/sigma1 of its residue matrix "
      "(0 with one reference; a physical mode's is near 0).";
  (*doc)["sections"].push_back(t);
}

// FRFs: measured against the LSFD modal model, per channel, coherence beneath.
nlohmann::json FrfSection(const FrfData& data, const ModalEstimate& e) {
  const FrfData receptance = ToReceptance(data);
  const Eigen::VectorXd omega = 2.0 * std::numbers::pi * e.matrix.freq_hz;
  std::vector<FrfOverlayChannel> channels;
  for (size_t c = 0; c < e.channel_names.size(); ++c) {
    const int idx = receptance.FindChannel(e.channel_names[c]);
    if (idx < 0) continue;
    const FrfChannel& ch = receptance.channels[static_cast<size_t>(idx)];
    FrfOverlayChannel o;
    o.name = ch.name;
    if (c < e.channels.size())
      o.description = fmt::format("weighted correlation {:.4f}, weighted error {:.1f} %",
                                  e.channels[c].weighted_correlation, 100 * e.channels[c].weighted_relative_error);
    o.curves.push_back({"measured", CurveRole::kMeasured, ch.values, {}});
    o.curves.push_back(
        {"LSFD modal model", CurveRole::kFitted, e.Synthesise(static_cast<int>(c), omega), e.matrix.freq_hz});
    o.coherence = ch.coherence;
    channels.push_back(o);
  }
  nlohmann::json s = FrfOverlaySection("frf", "Receptance: measured against the LSFD modal model", receptance.freq_hz,
                                       channels, "m/N", {e.band_lo_hz, e.band_hi_hz});
  s["nav_title"] = "FRFs";
  s["description"] =
      "The modal model (selected poles, LSFD residues, lower and upper residual terms) on the lines of the band; "
      "outside the band (shaded) the measurement alone.";
  return s;
}

// Fit quality per channel.
nlohmann::json ChannelsSection(const ModalEstimate& e) {
  std::vector<std::vector<nlohmann::json>> rows;
  for (const auto& c : e.channels)
    rows.push_back({c.name, NumberOrNull(c.correlation), NumberOrNull(100 * c.relative_error),
                    NumberOrNull(c.weighted_correlation), NumberOrNull(100 * c.weighted_relative_error),
                    NumberOrNull(c.upper_residual), NumberOrNull(c.lower_residual)});
  nlohmann::json t = TableSection("channels", "Fit of the modal model per channel",
                                  {"channel", "correlation", "error [%]", "weighted correlation", "weighted error [%]",
                                   "upper residual [m/N]", "lower residual [m/N rad^2/s^2]"},
                                  rows);
  t["nav_title"] = "Fit quality";
  t["description"] =
      "Correlation 1: the same shape; error: ||H_model - H_measured|| / ||H_measured|| on the band (plain: lines of "
      "coherence below 0.5 left out; weighted: each line weighted by its coherence).";
  return t;
}

}  // namespace

nlohmann::json ModalReportDocument(const ModalRun& run) {
  const ModalEstimate& e = *run.estimate;
  const FrfData& data = *run.data;
  nlohmann::json doc = NewReportDocument("Modes of " + run.frf_path, run.command,
                                         {{"measurement", run.frf_path},
                                          {"quantity", ToString(data.quantity)},
                                          {"band", fmt::format("{:.4g}-{:.4g} Hz", e.band_lo_hz, e.band_hi_hz)}});
  doc["subtitle"] = fmt::format("{} channel{}, {} lines in the band; pLSCF stabilisation, LSFD residues",
                                data.num_channels(), data.num_channels() == 1 ? "" : "s", e.num_lines);
  doc["sections"].push_back(SummarySectionOf(e));
  if (!e.ok())
    doc["sections"].push_back(
        TextSection("findings", "Findings", {ToString(e.status) + std::string(": ") + e.message}));
  if (!e.stabilisation.empty()) AddStabilisationSections(e, &doc);
  if (!e.modes.empty()) AddModalTableSections(e, &doc);
  if (e.ok() && !e.channels.empty()) doc["sections"].push_back(FrfSection(data, e));
  if (!e.channels.empty()) doc["sections"].push_back(ChannelsSection(e));
  doc["sections"].push_back(TextSection("output", "Text output", {}, FormatModalEstimate(e)));
  return doc;
}

}  // namespace identify
