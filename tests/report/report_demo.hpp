// Report documents for the report's tests and demo: DROOP & REIN at its start values (real
// builders, the shipped measurement), and a gallery of every section type on synthetic data.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/modal/receptance.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"
#include "identify/report/html_report.hpp"

namespace identify::testing {

/// The frf-csv columns of the shipped measurement (enough for a demo; the real reader is
/// measurement/'s).
struct CsvFrf {
  Eigen::VectorXd freq_hz;
  std::map<std::string, std::vector<double>> columns;
};

inline CsvFrf ReadFrfCsv(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  CsvFrf out;
  std::string line;
  std::vector<std::string> names;
  std::vector<double> f;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (names.empty()) {
      names = cells;
      continue;
    }
    for (size_t j = 0; j < cells.size() && j < names.size(); ++j) out.columns[names[j]].push_back(std::stod(cells[j]));
  }
  const auto& fc = out.columns["freq_hz"];
  out.freq_hz = Eigen::Map<const Eigen::VectorXd>(fc.data(), static_cast<Eigen::Index>(fc.size()));
  return out;
}

/// DROOP & REIN at the model's start values: FRFs measured against the start model, the modal
/// table, the mode shapes and the parameters with their bounds.
inline nlohmann::json DroopReinDemoDocument() {
  const std::string model_path = "models/droop_rein.json";
  const std::string data_path = "measurements/droop_rein/frf.csv";
  const ChainModel model = LoadChainModelOrThrow(std::string(IDENTIFY_SOURCE_DIR) + "/" + model_path);
  const auto params = ListParameters(model);
  const Eigen::VectorXd values = StartValues(params);
  const Mbk mbk = AssembleMbk(model, params, values);
  const ModalSolution solution = ComputePoles(mbk);
  EXPECT_TRUE(solution.ok()) << solution.message;

  const CsvFrf data = ReadFrfCsv(std::string(IDENTIFY_SOURCE_DIR) + "/" + data_path);
  const ReceptanceMatrix H = ObservedReceptance(mbk, solution, AngularFrequencies(data.freq_hz));
  std::vector<FrfOverlayChannel> channels;
  for (const char* name : {"Hxx", "Hyx", "Hzx", "Hxy", "Hyy", "Hzy"}) {
    const std::string n = name;
    const auto& re = data.columns.at(n + "_re");
    const auto& im = data.columns.at(n + "_im");
    const auto& coh = data.columns.at("coh_" + n.substr(1));
    FrfOverlayChannel ch;
    ch.name = n;
    ch.description = std::string("displacement along ") + n[1] + " per force along " + n[2] + " at P";
    FrfCurve measured{"measured", CurveRole::kMeasured, Eigen::VectorXcd(data.freq_hz.size()), {}};
    for (size_t i = 0; i < re.size(); ++i) measured.values[static_cast<Eigen::Index>(i)] = {re[i], im[i]};
    FrfCurve start{"start model", CurveRole::kInitial, H.col(ReceptanceColumn(n[1] - 'x', n[2] - 'x')).matrix(), {}};
    ch.curves = {measured, start};
    ch.coherence = Eigen::Map<const Eigen::VectorXd>(coh.data(), static_cast<Eigen::Index>(coh.size()));
    channels.push_back(ch);
  }

  nlohmann::json doc =
      NewReportDocument(model.name + ": start model against the measurement",
                        "identify " + model_path + " " + data_path, {{"model", model_path}, {"data", data_path}});
  doc["subtitle"] = "Demo report of the report stage: the start values of the model, before any fit.";
  const auto table = ModalTable(solution);
  doc["sections"].push_back(SummarySection(
      "summary", "Summary",
      {{"bodies", model.num_bodies(), "", ReportStatus::kNone, ""},
       {"compliant joints", model.num_dofs(), "", ReportStatus::kNone, ""},
       {"parameters", static_cast<int>(params.size()), "", ReportStatus::kNone, "k and b per joint"},
       {"lowest mode", table.front().f_hz, "Hz", ReportStatus::kOk, "start model"},
       {"frequency lines", static_cast<int>(data.freq_hz.size()), "", ReportStatus::kNone, "0.625 - 500 Hz"}}));
  doc["sections"].push_back(
      FrfOverlaySection("frf", "FRFs at P: measured and start model", data.freq_hz, channels, "m/N"));
  doc["sections"].push_back(
      ModalComparisonSection("modes", "Modal table", ModelModeRows(solution), "measured", "start model"));
  doc["sections"].push_back(ModeShapeSection(model, solution));
  std::vector<ParameterRow> rows;
  for (const auto& p : params) {
    ParameterRow r;
    r.name = p.name;
    r.value = p.spec.start;
    r.unit = p.unit;
    r.start = p.spec.start;
    r.lower = p.spec.lower;
    r.upper = p.spec.upper;
    r.fixed = p.spec.fixed;
    r.note = "start value (no fit yet)";
    rows.push_back(r);
  }
  doc["sections"].push_back(ParametersSection("parameters", "Parameters: start values and bounds", rows));
  return doc;
}

/// Every section type, on synthetic data (a stand-in for the fit, compare and diagnose pages).
inline nlohmann::json GalleryDocument() {
  nlohmann::json doc = NewReportDocument("Gallery of the report's section types", "identify (synthetic data)",
                                         {{"model", "synthetic"}, {"data", "synthetic"}});
  doc["created"] = "2025-01-01 00:00";
  doc["sections"].push_back(TextSection(
      "notes", "Notes", {"Every number on this page is synthetic.", "Text is escaped: <script>alert(1)</script> & co."},
      "identify fit: converged after 42 evaluations\n  misfit 1.23e-2"));
  doc["sections"].push_back(TableSection("table", "A table", {"name", "value", "flag"},
                                         {{"a", 1.23456789, true}, {"b", 2.5e11, false}, {"c", nullptr, "text"}}));
  // Stabilisation: three physical poles that stabilise with the order, plus noise poles.
  std::vector<StabilisationPoint> poles;
  const double f0[] = {23.0, 61.0, 140.0};
  for (int order = 2; order <= 20; order += 2) {
    for (int k = 0; k < 3 && k < order / 2; ++k) {
      const double drift = 3.0 / order;
      poles.push_back({order, f0[k] * (1 + 0.01 * drift), 0.02 + 0.002 * drift,
                       order < 6    ? PoleStability::kNew
                       : order < 10 ? PoleStability::kFrequency
                       : order < 14 ? PoleStability::kDamping
                                    : PoleStability::kStable});
    }
    poles.push_back({order, 30.0 + 17.0 * order, 0.08, PoleStability::kNew});
  }
  Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(400, 1.0, 200.0);
  std::vector<Eigen::VectorXd> cmif(2, Eigen::VectorXd(f.size()));
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    double s1 = 0, s2 = 0;
    for (double fk : f0) {
      const double r = 1.0 / std::hypot(1 - std::pow(f[i] / fk, 2), 0.04 * f[i] / fk);
      s1 = std::max(s1, r);
      s2 += 0.1 * r;
    }
    cmif[0][i] = s1;
    cmif[1][i] = s2 / 3;
  }
  doc["sections"].push_back(StabilisationSection("stabilisation", "Stabilisation diagram", poles,
                                                 {{23.0, 0.02, "1"}, {61.0, 0.02, "2"}, {140.0, 0.02, "3"}}, f, cmif));
  std::vector<ParameterRow> params = {
      {"k_theta", 2.4e11, "N m/rad", 2.2e11, 2.6e11, 2.4e11, 2.4e9, 2.4e13, true, false, ""},
      {"k_beta", 1.1e10, "N m/rad", 0.9e10, 1.4e10, 1.2e10, 1.2e8, 1.2e12, true, false, ""},
      {"k_alpha", 3.0e8, "N m/rad", 1e7, 2.9e10, 2.9e8, 2.9e6, 2.9e10, false, false, "at its bound"},
      {"b_theta", 6.0e7, "N m s/rad", 5.0e7, 7.5e7, 6.1e7, 6.1e5, 6.1e9, true, false, ""},
      {"b_beta", 3.0e6, "N m s/rad", {}, {}, 3.0e6, {}, {}, true, true, "fixed"},
  };
  doc["sections"].push_back(ParametersSection("parameters", "Parameters", params));
  Eigen::MatrixXd corr(4, 4);
  corr << 1, 0.3, -0.8, 0.1, 0.3, 1, 0.2, NAN, -0.8, 0.2, 1, 0.5, 0.1, NAN, 0.5, 1;
  doc["sections"].push_back(HeatmapSection("correlation", "Correlation matrix",
                                           {"k_theta", "k_beta", "k_alpha", "b_theta"},
                                           {"k_theta", "k_beta", "k_alpha", "b_theta"}, corr));
  Eigen::MatrixXd gap(3, 5);
  gap << 0.1, 0.2, 0.9, 0.3, 0.1, 0.05, 0.1, 0.4, 0.2, 0.1, 0.0, 0.3, 0.7, 0.6, 0.2;
  doc["sections"].push_back(HeatmapSection("gap-map", "Gap map", {"Hxx", "Hyy", "Hzy"},
                                           {"0-100 Hz", "100-200 Hz", "200-300 Hz", "300-400 Hz", "400-500 Hz"}, gap,
                                           HeatmapScale::kSequential, true));
  doc["sections"].push_back(BarsSection(
      "ranking", "Ranking", {"model A", "model B", "model C"},
      {{"misfit", {0.012, 0.020, 0.031}, {}}, {"held-out misfit", {0.015, 0.029, 0.05}, {0.002, 0.003, 0.004}}},
      "misfit [-]", 0));
  doc["sections"].push_back(BarsSection(
      "effects", "Effects by gap removed", {"tool_mode", "foundation", "sensor_misalignment", "window_bias"},
      {{"gap removed", {0.62, 0.21, 0.08, 0.02}, {}}}, "share of the gap removed [-]", 0, true));
  std::vector<ModeComparisonRow> modes = {{"1", 23.1, 0.011, 23.4, 0.012, 0.98, "x"},
                                          {"2", 61.5, 0.018, 60.9, 0.02, 0.91, "y"},
                                          {"3", 140.2, 0.025, {}, {}, {}, ""}};
  doc["sections"].push_back(ModalComparisonSection("modal", "Modal table", modes, "measured", "fitted"));
  // A two-body chain drawn by hand: ground - A - B.
  nlohmann::json shapes = {{"type", "mode_shapes"}, {"id", "shapes"}, {"title", "Mode shapes"}, {"scale", 0.2}};
  shapes["geometry"] = {{"points",
                         {{{"name", "O"}, {"xyz", {0, 0, 0}}, {"kind", "pivot"}, {"label", true}, {"grounded", true}},
                          {{"name", "A"}, {"xyz", {0, 0, 1}}, {"kind", "cog"}, {"body", 0}},
                          {{"name", "B"},
                           {"xyz", {0.5, 0, 1.5}},
                           {"kind", "point"},
                           {"body", 1},
                           {"label", true},
                           {"measurement", true}}}},
                        {"lines", {{{"from", 0}, {"to", 1}, {"body", 0}}, {{"from", 1}, {"to", 2}, {"body", 1}}}},
                        {"bodies", {"A", "B"}}};
  shapes["modes"] = {{{"label", "Mode 1"},
                      {"f_hz", 23.4},
                      {"zeta", 0.012},
                      {"re", {{0, 0, 0}, {0.5, 0, 0}, {1, 0, 0}}},
                      {"im", {{0, 0, 0}, {0, 0, 0}, {0, 0.1, 0}}}},
                     {{"label", "Mode 2"},
                      {"f_hz", 61.0},
                      {"zeta", 0.02},
                      {"re", {{0, 0, 0}, {0, 0.5, 0}, {0, -1, 0}}},
                      {"im", {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}}}};
  doc["sections"].push_back(shapes);
  return doc;
}

}  // namespace identify::testing
