#include "identify/report/fit_report.hpp"

#include <chrono>
#include <cmath>
#include <ctime>
#include <map>
#include <fmt/format.h>
#include <numbers>

#include "identify/common/json_reader.hpp"
#include "identify/model/model_io.hpp"
#include "identify/report/html_report.hpp"
#include "identify/report/modal_report.hpp"

namespace identify {
namespace {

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

std::string Percent(double x) { return std::isfinite(x) ? fmt::format("{:.2f} %", 100.0 * x) : "-"; }

std::string Today() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d", std::gmtime(&t));
  return buf;
}

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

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

  o += "\nparameters (95 % interval from the covariance at the optimum, scaled by the residual variance):\n";
  o += fmt::format("  {:<10} {:>12}  {:<27} {:<10} {:>10}  {}\n", "name", "value", "95 % interval", "unit", "start", "");
  for (const auto& p : r.parameters) {
    std::string flag;
    if (p.at_bound) flag = "AT BOUND";
    else if (!p.identifiable) flag = "poorly identifiable";
    o += fmt::format("  {:<10} {:>12.5g}  [{:<11.5g}, {:>11.5g}] {:<10} {:>10.3g}  {}\n", p.name, p.value, p.ci95_lo,
                     p.ci95_hi, p.unit, p.start, flag);
  }
  if (!r.noise_line_correlation.empty()) {
    std::string lags;
    for (size_t k = 0; k < r.noise_line_correlation.size() && k < 4; ++k)
      lags += fmt::format("{}{:.2f}", k ? ", " : "", std::abs(r.noise_line_correlation[k]));
    o += fmt::format("  (the noise is correlated between neighbouring lines, |rho| = {}{} for 1, 2, ... lines apart: "
                     "the intervals allow for it)\n",
                     lags, r.noise_line_correlation.size() > 4 ? ", ..." : "");
  }
  if (!r.identifiability.empty()) {
    o += "\nwhat the data cannot determine:\n";
    for (const auto& s : r.identifiability) o += "  - " + s + "\n";
  }

  o += "\nmodes, measured (rational-fraction fit of the FRFs) against fitted, paired by frequency and residue:\n";
  o += fmt::format("  {:>4} {:>10} {:>10} {:>8} {:>10} {:>10} {:>9} {:>6}  {}\n", "mode", "f meas", "f fit", "df",
                   "zeta meas", "zeta fit", "dzeta", "MAC", "moves P along");
  o += fmt::format("  {:>4} {:>10} {:>10} {:>8} {:>10} {:>10} {:>9} {:>6}\n", "", "[Hz]", "[Hz]", "[%]", "", "", "[%]", "");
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

  o += fmt::format("\nmisfit per channel on the band (relative RMS, lines weighted by coherence; chi2 per line is\n"
                   "the mean squared residual over its noise, 1 = at the noise):\n");
  o += fmt::format("  {:<8} {:>10} {:>12} {:>10}\n", "channel", "fitted", "start model", "chi2/line");
  Curves start_curves;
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

  o += fmt::format("\nstarts: {} of {} reached the best optimum (objective within 1 %)\n", r.starts_reached_best,
                   r.starts_total);
  if (r.alternative) {
    o += fmt::format("another optimum, {:.1f} % worse in objective:", 100 * (r.alternative->first - 1));
    const auto params = ListParameters(*run.model);
    for (size_t q = 0; q < params.size(); ++q)
      if (!params[q].spec.fixed) o += fmt::format(" {}={:.3g}", params[q].name, r.alternative->second[static_cast<Eigen::Index>(q)]);
    o += r.alternative->first < 1.05 ? "\n  it is nearly as good: the data barely decide between the two\n" : "\n";
  }
  for (const auto& w : r.warnings) o += "warning: " + w + "\n";
  o += fmt::format("time: {:.2f} s (", r.seconds);
  for (size_t i = 0; i < r.stage_seconds.size(); ++i)
    o += fmt::format("{}{} {:.2f} s", i ? ", " : "", r.stage_seconds[i].first, r.stage_seconds[i].second);
  o += ")\n";
  return o;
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
  j["misfit"] = {{"total", r.misfit_total}, {"start_total", r.start_misfit_total}, {"channels", ch},
                 {"chi2_per_line", chi2}, {"definition", "relative RMS of H_fit - H_meas over the band, lines weighted by coherence"}};
  j["objective"] = {{"total", r.objective}, {"modal", r.modal_objective}, {"receptance", r.receptance_objective},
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
    params.push_back({{"name", p.name}, {"value", p.value}, {"ci95", {NumberOrNull(p.ci95_lo), NumberOrNull(p.ci95_hi)}},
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
      const double coh = m.channels[static_cast<size_t>(idx)].coherence.size() ? m.channels[static_cast<size_t>(idx)].coherence[l] : 1.0;
      o += fmt::format(",{:.7e},{:.7e},{:.7e},{:.7e},{:.7e},{:.7e},{:.5f}", meas.real(), meas.imag(), st.real(), st.imag(),
                       ft.real(), ft.imag(), coh);
    }
    o += "\n";
  }
  return o;
}

nlohmann::json FitReportDocument(const FitRun& run) {
  const FitResult& r = *run.result;
  const FitData& d = *run.data;
  nlohmann::json doc = NewReportDocument("Identification of " + run.model->name, run.command,
                                         {{"model", run.model_path}, {"measurement", run.frf_path},
                                          {"band", fmt::format("{:.4g}-{:.4g} Hz", d.band_lo_hz, d.band_hi_hz)}});
  std::vector<SummaryItem> items;
  items.push_back({"misfit (relative RMS)", 100 * r.misfit_total, "%", r.misfit_total < 0.1 ? "ok" : "warning",
                   fmt::format("start model: {:.1f} %", 100 * r.start_misfit_total)});
  items.push_back({"starts at the best optimum", fmt::format("{} / {}", r.starts_reached_best, r.starts_total), "",
                   r.starts_reached_best >= 0.95 * r.starts_total ? "ok" : "warning", ""});
  int poor = 0;
  for (const auto& p : r.parameters) poor += !p.identifiable;
  items.push_back({"poorly identifiable parameters", poor, "", poor ? "warning" : "ok", ""});
  items.push_back({"time", r.seconds, "s", "", ""});
  doc["sections"].push_back(SummarySection("summary", "Summary", items));
  std::vector<std::string> notes = r.warnings;
  for (const auto& s : r.identifiability) notes.push_back(s);
  if (!notes.empty()) doc["sections"].push_back(TextSection("findings", "Findings", notes));

  // FRF overlays on every line of the measurement.
  const Curves c = ModelCurves(run);
  std::vector<FrfOverlayChannel> channels;
  for (int k = 0; k < d.num_channels(); ++k) {
    const int idx = run.measured->FindChannel(d.channels[static_cast<size_t>(k)].name);
    FrfOverlayChannel ch;
    ch.name = d.channels[static_cast<size_t>(k)].name;
    ch.curves.push_back({"measured", "measured", run.measured->channels[static_cast<size_t>(idx)].values, {}});
    if (c.start_ok) ch.curves.push_back({"start model", "initial", c.start.col(k), {}});
    if (c.fitted_ok) ch.curves.push_back({"fitted model", "fitted", c.fitted.col(k), {}});
    ch.coherence = run.measured->channels[static_cast<size_t>(idx)].coherence;
    channels.push_back(ch);
  }
  doc["sections"].push_back(FrfOverlaySection("frf", "Receptance at P: measured, start and fitted model",
                                              run.measured->freq_hz, channels, "m/N", {d.band_lo_hz, d.band_hi_hz}));

  // Stabilisation diagram and CMIF of the measurement.
  if (run.estimate)
    doc["sections"].push_back(
        EstimateStabilisationSection(*run.estimate, 0, "stabilisation", "Stabilisation diagram (pLSCF) and CMIF"));

  // Parameters with intervals, correlation.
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
  doc["sections"].push_back(ParametersSection("parameters", "Joint parameters with 95 % intervals", rows));
  if (r.correlation.size())
    doc["sections"].push_back(
        HeatmapSection("correlation", "Correlation of the estimates", r.free_names, r.free_names, r.correlation));

  std::vector<ModeComparisonRow> modes;
  int k = 1;
  for (const auto& m : r.modes) {
    ModeComparisonRow row;
    row.label = m.measured >= 0 ? fmt::format("mode {}", k++) : "model only";
    if (m.measured >= 0) row.f_measured_hz = m.f_measured, row.zeta_measured = m.zeta_measured;
    if (m.model_pole >= 0) row.f_model_hz = m.f_fitted, row.zeta_model = m.zeta_fitted, row.direction = std::string(1, m.direction);
    if (m.measured >= 0 && m.model_pole >= 0) row.mac = m.mac;
    modes.push_back(row);
  }
  doc["sections"].push_back(ModalComparisonSection("modes", "Modes: measured against fitted", modes, "measured", "fitted"));
  if (c.fitted_ok)
    doc["sections"].push_back(ModeShapeSection(r.fitted_model, c.fitted_solution, {}, "mode-shapes",
                                               "Mode shapes of the fitted kinematic chain"));
  // Short names for the navigation bar (the titles would wrap it onto two lines).
  const std::map<std::string, std::string> nav = {{"frf", "FRFs"},           {"stabilisation", "Stabilisation"},
                                                  {"parameters", "Parameters"}, {"correlation", "Correlation"},
                                                  {"modes", "Modes"},         {"mode-shapes", "Mode shapes"}};
  for (auto& section : doc["sections"])
    if (const auto it = nav.find(section.value("id", "")); it != nav.end()) section["nav_title"] = it->second;
  return doc;
}

}  // namespace identify
