#include "identify/report/fit_report.hpp"

#include <fmt/format.h>
#include <chrono>
#include <cmath>
#include <ctime>
#include <numbers>

#include "identify/common/json_reader.hpp"
#include "identify/model/model_io.hpp"
#include "identify/report/html_report.hpp"
#include "identify/report/modal_report.hpp"
#include "report/report_parts.hpp"

namespace identify {
namespace {

using report::NumberOrNull;
using report::Percent;

/// The noise correlations printed: between lines 1 to this many apart.
constexpr size_t kNoiseLagsShown = 4;
/// Another optimum within this ratio of the best objective is called nearly as good.
constexpr double kNearlyAsGood = 1.05;
/// The summary's misfit is "ok" below this relative RMS.
constexpr double kGoodMisfit = 0.1;
/// The summary's starts are "ok" when at least this share of them reached the best optimum.
constexpr double kGoodStartShare = 0.95;

// Model receptances of the fit channels at every line of the measurement, for the start and
// the fitted values.
struct Curves {
  Eigen::MatrixXcd start, fitted;  // lines x channels
  bool start_ok = false, fitted_ok = false;
  ModalSolution fitted_solution;
};

Curves ModelCurves(const FitRun& run) {
  Curves c;
  const IdentificationProblem problem(*run.model, *run.data, {});
  const Eigen::VectorXd omega = 2.0 * std::numbers::pi * run.measured->freq_hz;
  FitWorkspace ws = problem.MakeWorkspace();
  if ((c.start_ok = problem.Evaluate(problem.StartX(), &ws))) c.start = problem.ModelReceptanceAt(ws, omega);
  if (run.result->ok() && (c.fitted_ok = problem.Evaluate(run.result->x, &ws))) {
    c.fitted = problem.ModelReceptanceAt(ws, omega);
    c.fitted_solution = ws.solution;
  }
  return c;
}

std::string Today() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d", std::gmtime(&t));
  return buf;
}

}  // namespace

namespace {

// The parameters with their intervals, how the noise is correlated, what the data cannot
// determine.
std::string ParametersText(const FitResult& r) {
  std::string o;
  o += "\nparameters (95 % interval from the covariance at the optimum, scaled by the residual variance):\n";
  o +=
      fmt::format("  {:<10} {:>12}  {:<27} {:<10} {:>10}  {}\n", "name", "value", "95 % interval", "unit", "start", "");
  for (const auto& p : r.parameters) {
    std::string flag;
    if (p.at_bound)
      flag = "AT BOUND";
    else if (!p.identifiable)
      flag = "poorly identifiable";
    o += fmt::format("  {:<10} {:>12.5g}  [{:<11.5g}, {:>11.5g}] {:<10} {:>10.3g}  {}\n", p.name, p.value, p.ci95_lo,
                     p.ci95_hi, p.unit, p.start, flag);
  }
  if (!r.noise_line_correlation.empty()) {
    std::string lags;
    for (size_t k = 0; k < r.noise_line_correlation.size() && k < kNoiseLagsShown; ++k)
      lags += fmt::format("{}{:.2f}", k ? ", " : "", std::abs(r.noise_line_correlation[k]));
    o += fmt::format(
        "  (the noise is correlated between neighbouring lines, |rho| = {}{} for 1, 2, ... lines apart: "
        "the intervals allow for it)\n",
        lags, r.noise_line_correlation.size() > kNoiseLagsShown ? ", ..." : "");
  }
  if (!r.identifiability.empty()) {
    o += "\nwhat the data cannot determine:\n";
    for (const auto& s : r.identifiability) o += "  - " + s + "\n";
  }
  return o;
}

// The measured modes against the fitted ones, paired.
std::string ModesText(const FitResult& r) {
  std::string o;
  o += "\nmodes, measured (rational-fraction fit of the FRFs) against fitted, paired by frequency and residue:\n";
  o += fmt::format("  {:>4} {:>10} {:>10} {:>8} {:>10} {:>10} {:>9} {:>6}  {}\n", "mode", "f meas", "f fit", "df",
                   "zeta meas", "zeta fit", "dzeta", "MAC", "moves P along");
  o += fmt::format("  {:>4} {:>10} {:>10} {:>8} {:>10} {:>10} {:>9} {:>6}\n", "", "[Hz]", "[Hz]", "[%]", "", "", "[%]",
                   "");
  int k = 1;
  for (const auto& m : r.modes) {
    if (m.measured >= 0 && m.model_pole >= 0) {
      o += fmt::format("  {:>4} {:>10.3f} {:>10.3f} {:>+8.3f} {:>10.4f} {:>10.4f} {:>+9.2f} {:>6.3f}  {}\n", k++,
                       m.f_measured, m.f_fitted, 100 * (m.f_fitted / m.f_measured - 1), m.zeta_measured, m.zeta_fitted,
                       100 * (m.zeta_fitted / m.zeta_measured - 1), m.mac, std::string(1, m.direction));
    } else if (m.measured >= 0) {
      o += fmt::format("  {:>4} {:>10.3f} {:>10} {:>8} {:>10.4f} {:>10} {:>9} {:>6}  (no model mode)\n", k++,
                       m.f_measured, "-", "", m.zeta_measured, "-", "", "");
    } else {
      o += fmt::format("  {:>4} {:>10} {:>10.3f} {:>8} {:>10} {:>10.4f} {:>9} {:>6}  {} (model only)\n", "-", "-",
                       m.f_fitted, "", "-", m.zeta_fitted, "", "", std::string(1, m.direction));
    }
  }
  return o;
}

// The misfit per channel of the fitted model against that of the start model.
std::string MisfitText(const FitRun& run) {
  const FitResult& r = *run.result;
  const FitData& d = *run.data;
  std::string o;
  o += fmt::format(
      "\nmisfit per channel on the band (relative RMS, lines weighted by coherence; chi2 per line is\n"
      "the mean squared residual over its noise, 1 = at the noise):\n");
  o += fmt::format("  {:<8} {:>10} {:>12} {:>10}\n", "channel", "fitted", "start model", "chi2/line");
  std::vector<ChannelMisfit> start;
  double start_total = 0;
  {
    const IdentificationProblem problem(*run.model, d, {});
    FitWorkspace ws = problem.MakeWorkspace();
    if (problem.Evaluate(problem.StartX(), &ws)) start = ChannelMisfits(d, problem.ModelReceptance(ws), &start_total);
  }
  for (size_t c = 0; c < r.channels.size(); ++c)
    o += fmt::format("  {:<8} {:>10} {:>12} {:>10.3g}\n", r.channels[c].name, Percent(r.channels[c].relative_rms),
                     c < start.size() ? Percent(start[c].relative_rms) : "-", r.channels[c].chi2_per_line);
  o += fmt::format("  {:<8} {:>10} {:>12}\n", "total", Percent(r.misfit_total), Percent(start_total));
  return o;
}

// How many starts reached the best optimum, another optimum if one came close, the warnings and
// the time.
std::string StartsText(const FitRun& run) {
  const FitResult& r = *run.result;
  std::string o;
  o += fmt::format("\nstarts: {} of {} reached the best optimum (objective within 1 %)\n", r.starts_reached_best,
                   r.starts_total);
  if (r.alternative) {
    o += fmt::format("another optimum, {:.1f} % worse in objective:", 100 * (r.alternative->first - 1));
    const auto params = ListParameters(*run.model);
    for (size_t q = 0; q < params.size(); ++q)
      if (!params[q].spec.fixed)
        o += fmt::format(" {}={:.3g}", params[q].name, r.alternative->second[static_cast<Eigen::Index>(q)]);
    o += r.alternative->first < kNearlyAsGood ? "\n  it is nearly as good: the data barely decide between the two\n"
                                              : "\n";
  }
  for (const auto& w : r.warnings) o += "warning: " + w + "\n";
  o += fmt::format("time: {:.2f} s (", r.seconds);
  for (size_t i = 0; i < r.stage_seconds.size(); ++i)
    o += fmt::format("{}{} {:.2f} s", i ? ", " : "", r.stage_seconds[i].first, r.stage_seconds[i].second);
  o += ")\n";
  return o;
}

}  // namespace

std::string FitResultText(const FitRun& run) {
  const FitResult& r = *run.result;
  const FitData& d = *run.data;
  std::string o;
  o += fmt::format("identify: {} ({}) fitted to {}\n", run.model->name, run.model_path, run.frf_path);
  std::string names;
  for (const auto& ch : d.channels) names += " " + ch.name;
  o += fmt::format("data: {} channels ({}), {} lines {:.4g}-{:.4g} Hz, {} averages; {} measured modes\n",
                   d.num_channels(), names.substr(1), d.num_lines(), d.band_lo_hz, d.band_hi_hz, d.averages,
                   d.modes.size());
  for (const auto& n : d.notes) o += "  note: " + n + "\n";
  if (!r.ok()) {
    o += "\nno estimate: the fit found no usable optimum (the warnings say why)\n";
    for (const auto& w : r.warnings) o += "warning: " + w + "\n";
    return o;
  }
  return o + ParametersText(r) + ModesText(r) + MisfitText(run) + StartsText(run);
}

nlohmann::json FitResultJson(const FitRun& run) {
  const FitResult& r = *run.result;
  nlohmann::json j;
  j["model"] = run.model_path;
  j["measurement"] = run.frf_path;
  j["ok"] = r.ok();
  j["converged"] = r.converged();
  j["parameters"] = nlohmann::json::array();
  for (const auto& p : r.parameters)
    j["parameters"].push_back({{"name", p.name},
                               {"value", p.value},
                               {"ci95", {NumberOrNull(p.ci95_lo), NumberOrNull(p.ci95_hi)}},
                               {"identifiable", p.identifiable},
                               {"at_bound", p.at_bound},
                               {"unit", p.unit},
                               {"start", p.start}});
  j["identifiability"] = r.identifiability;
  {
    nlohmann::json rho = nlohmann::json::array();
    for (const auto& v : r.noise_line_correlation) rho.push_back({{"re", v.real()}, {"im", v.imag()}});
    j["noise_line_correlation"] = rho;
  }
  j["modes"] = nlohmann::json::array();
  for (const auto& m : r.modes) {
    nlohmann::json jm;
    jm["f_hz_measured"] = m.measured >= 0 ? nlohmann::json(m.f_measured) : nlohmann::json(nullptr);
    jm["zeta_measured"] = m.measured >= 0 ? nlohmann::json(m.zeta_measured) : nlohmann::json(nullptr);
    jm["f_hz_fitted"] = m.model_pole >= 0 ? nlohmann::json(m.f_fitted) : nlohmann::json(nullptr);
    jm["zeta_fitted"] = m.model_pole >= 0 ? nlohmann::json(m.zeta_fitted) : nlohmann::json(nullptr);
    jm["mac"] = m.measured >= 0 && m.model_pole >= 0 ? nlohmann::json(m.mac) : nlohmann::json(nullptr);
    jm["direction"] = m.model_pole >= 0 ? std::string(1, m.direction) : std::string();
    jm["paired"] = m.measured >= 0 && m.model_pole >= 0;
    j["modes"].push_back(jm);
  }
  nlohmann::json ch = nlohmann::json::object(), chi2 = nlohmann::json::object();
  for (const auto& c : r.channels) ch[c.name] = c.relative_rms, chi2[c.name] = c.chi2_per_line;
  j["misfit"] = {{"total", r.misfit_total},
                 {"start_total", r.start_misfit_total},
                 {"channels", ch},
                 {"chi2_per_line", chi2},
                 {"definition", "relative RMS of H_fit - H_meas over the band, lines weighted by coherence"}};
  j["objective"] = {{"total", r.objective},
                    {"modal", r.modal_objective},
                    {"receptance", r.receptance_objective},
                    {"receptance_residuals", r.num_residuals}};
  j["starts"] = {{"total", r.starts_total}, {"reached_best", r.starts_reached_best}};
  if (r.alternative) {
    nlohmann::json alt = nlohmann::json::object();
    const auto params = ListParameters(*run.model);
    for (size_t q = 0; q < params.size(); ++q)
      if (!params[q].spec.fixed) alt[params[q].name] = r.alternative->second[static_cast<Eigen::Index>(q)];
    j["alternative"] = {{"objective_ratio", r.alternative->first}, {"parameters", alt}};
  }
  nlohmann::json corr = nlohmann::json::array();
  for (Eigen::Index a = 0; a < r.correlation.rows(); ++a) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index b = 0; b < r.correlation.cols(); ++b) row.push_back(NumberOrNull(r.correlation(a, b)));
    corr.push_back(row);
  }
  j["correlation"] = {{"names", r.free_names}, {"matrix", corr}};
  j["warnings"] = r.warnings;
  j["band_hz"] = {run.data->band_lo_hz, run.data->band_hi_hz};
  j["seconds"] = r.seconds;
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& [k, v] : r.stage_seconds) stages[k] = v;
  j["stage_seconds"] = stages;
  return j;
}

nlohmann::json FittedModelJson(const FitRun& run) {
  const FitResult& r = *run.result;
  nlohmann::json j = ChainModelToJson(r.fitted_model, {run.data->settings, r.fitted_covariance});
  nlohmann::json params = nlohmann::json::array();
  for (const auto& p : r.parameters)
    params.push_back({{"name", p.name},
                      {"value", p.value},
                      {"ci95", {NumberOrNull(p.ci95_lo), NumberOrNull(p.ci95_hi)}},
                      {"identifiable", p.identifiable}});
  j["fitted"]["measurement"] = run.frf_path;
  j["fitted"]["tool"] = std::string("identify ") + IDENTIFY_VERSION;
  j["fitted"]["date"] = Today();
  j["fitted"]["objective"] = r.objective;
  j["fitted"]["parameters"] = params;
  return j;
}

std::string FitFrfCsv(const FitRun& run) {
  const Curves c = ModelCurves(run);
  const FrfData& m = *run.measured;
  const FitData& d = *run.data;
  std::string o;
  o += "# format: identify-fit-frf/1\n";
  o += "# model: " + run.model_path + "\n# measurement: " + run.frf_path + "\n";
  o += "# quantity: receptance\n# units: m/N\n";
  o += "# columns: per channel <name>_meas_re/im (measured), <name>_start_re/im (model at its start values), "
       "<name>_fit_re/im (fitted model), coh_<name>\n";
  o += fmt::format("# band_hz: {} {}\n", d.band_lo_hz, d.band_hi_hz);
  o += "freq_hz";
  for (const auto& ch : d.channels)
    o += fmt::format(",{0}_meas_re,{0}_meas_im,{0}_start_re,{0}_start_im,{0}_fit_re,{0}_fit_im,coh_{0}", ch.name);
  o += "\n";
  for (int l = 0; l < m.num_lines(); ++l) {
    o += fmt::format("{}", m.freq_hz[l]);
    for (int k = 0; k < d.num_channels(); ++k) {
      const int idx = m.FindChannel(d.channels[static_cast<size_t>(k)].name);
      const auto meas = m.channels[static_cast<size_t>(idx)].values[l];
      const auto st = c.start_ok ? c.start(l, k) : std::complex<double>(NAN, NAN);
      const auto ft = c.fitted_ok ? c.fitted(l, k) : std::complex<double>(NAN, NAN);
      const double coh = m.channels[static_cast<size_t>(idx)].coherence.size()
                             ? m.channels[static_cast<size_t>(idx)].coherence[l]
                             : 1.0;
      o += fmt::format(",{:.7e},{:.7e},{:.7e},{:.7e},{:.7e},{:.7e},{:.5f}", meas.real(), meas.imag(), st.real(),
                       st.imag(), ft.real(), ft.imag(), coh);
    }
    o += "\n";
  }
  return o;
}

namespace {

// Key figures (misfit, starts at the best optimum, poorly identifiable parameters, time) and the
// fit's findings.
void AddSummarySections(const FitResult& r, nlohmann::json* doc) {
  std::vector<SummaryItem> items;
  items.push_back({"misfit (relative RMS)", 100 * r.misfit_total, "%",
                   r.misfit_total < kGoodMisfit ? ReportStatus::kOk : ReportStatus::kWarning,
                   fmt::format("start model: {:.1f} %", 100 * r.start_misfit_total)});
  const bool most_starts = r.starts_reached_best >= kGoodStartShare * r.starts_total;
  items.push_back({"starts at the best optimum", fmt::format("{} / {}", r.starts_reached_best, r.starts_total), "",
                   most_starts ? ReportStatus::kOk : ReportStatus::kWarning, ""});
  int poor = 0;
  for (const auto& p : r.parameters) poor += !p.identifiable;
  items.push_back({"poorly identifiable parameters", poor, "", poor ? ReportStatus::kWarning : ReportStatus::kOk, ""});
  items.push_back({"time", r.seconds, "s", ReportStatus::kNone, ""});
  (*doc)["sections"].push_back(SummarySection("summary", "Summary", items));
  std::vector<std::string> notes = r.warnings;
  for (const auto& s : r.identifiability) notes.push_back(s);
  if (!notes.empty()) (*doc)["sections"].push_back(TextSection("findings", "Findings", notes));
}

// FRF overlays on every line of the measurement: measured, start and fitted model.
nlohmann::json FrfSection(const FitRun& run, const Curves& c) {
  const FitData& d = *run.data;
  std::vector<FrfOverlayChannel> channels;
  for (int k = 0; k < d.num_channels(); ++k) {
    const int idx = run.measured->FindChannel(d.channels[static_cast<size_t>(k)].name);
    FrfOverlayChannel ch;
    ch.name = d.channels[static_cast<size_t>(k)].name;
    const FrfChannel& measured = run.measured->channels[static_cast<size_t>(idx)];
    ch.curves.push_back({"measured", CurveRole::kMeasured, measured.values, {}});
    if (c.start_ok) ch.curves.push_back({"start model", CurveRole::kInitial, c.start.col(k), {}});
    if (c.fitted_ok) ch.curves.push_back({"fitted model", CurveRole::kFitted, c.fitted.col(k), {}});
    ch.coherence = measured.coherence;
    channels.push_back(ch);
  }
  return FrfOverlaySection("frf", "Receptance at P: measured, start and fitted model", run.measured->freq_hz, channels,
                           "m/N", {d.band_lo_hz, d.band_hi_hz});
}

// The parameters with their intervals, start values and bounds.
nlohmann::json ParametersSectionOf(const FitRun& run) {
  const FitResult& r = *run.result;
  const auto params = ListParameters(*run.model);
  std::vector<ParameterRow> rows;
  for (const auto& p : r.parameters) {
    ParameterRow row;
    row.name = p.name;
    row.value = p.value;
    row.unit = p.unit;
    if (std::isfinite(p.ci95_lo)) row.lo = p.ci95_lo;
    if (std::isfinite(p.ci95_hi)) row.hi = p.ci95_hi;
    row.start = p.start;
    for (const auto& info : params)
      if (info.name == p.name) row.lower = info.spec.lower, row.upper = info.spec.upper;
    row.identifiable = p.identifiable;
    row.note = p.at_bound ? "at a bound" : (!p.identifiable ? "poorly identifiable" : "");
    rows.push_back(row);
  }
  return ParametersSection("parameters", "Joint parameters with 95 % intervals", rows);
}

// The measured modes against the fitted ones; "model only" for a fitted mode without a partner.
nlohmann::json ModesSection(const FitResult& r) {
  std::vector<ModeComparisonRow> modes;
  int k = 1;
  for (const auto& m : r.modes) {
    ModeComparisonRow row;
    row.label = m.measured >= 0 ? fmt::format("mode {}", k++) : "model only";
    if (m.measured >= 0) row.f_measured_hz = m.f_measured, row.zeta_measured = m.zeta_measured;
    if (m.model_pole >= 0)
      row.f_model_hz = m.f_fitted, row.zeta_model = m.zeta_fitted, row.direction = std::string(1, m.direction);
    if (m.measured >= 0 && m.model_pole >= 0) row.mac = m.mac;
    modes.push_back(row);
  }
  return ModalComparisonSection("modes", "Modes: measured against fitted", modes, "measured", "fitted");
}

}  // namespace

nlohmann::json FitReportDocument(const FitRun& run) {
  const FitResult& r = *run.result;
  const FitData& d = *run.data;
  nlohmann::json doc = NewReportDocument("Identification of " + run.model->name, run.command,
                                         {{"model", run.model_path},
                                          {"measurement", run.frf_path},
                                          {"band", fmt::format("{:.4g}-{:.4g} Hz", d.band_lo_hz, d.band_hi_hz)}});
  AddSummarySections(r, &doc);
  const Curves c = ModelCurves(run);
  doc["sections"].push_back(FrfSection(run, c));
  // Stabilisation diagram and CMIF of the measurement.
  if (run.estimate)
    doc["sections"].push_back(
        EstimateStabilisationSection(*run.estimate, 0, "stabilisation", "Stabilisation diagram (pLSCF) and CMIF"));
  doc["sections"].push_back(ParametersSectionOf(run));
  if (r.correlation.size())
    doc["sections"].push_back(
        HeatmapSection("correlation", "Correlation of the estimates", r.free_names, r.free_names, r.correlation));
  doc["sections"].push_back(ModesSection(r));
  if (c.fitted_ok)
    doc["sections"].push_back(ModeShapeSection(r.fitted_model, c.fitted_solution, {}, "mode-shapes",
                                               "Mode shapes of the fitted kinematic chain"));
  report::SetNavTitles(&doc, {{"frf", "FRFs"},
                              {"stabilisation", "Stabilisation"},
                              {"parameters", "Parameters"},
                              {"correlation", "Correlation"},
                              {"modes", "Modes"},
                              {"mode-shapes", "Mode shapes"}});
  return doc;
}

}  // namespace identify
