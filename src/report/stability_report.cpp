#include "identify/report/stability_report.hpp"

#include <fmt/format.h>

#include <cmath>

#include "identify/report/html_report.hpp"

namespace identify {
namespace {

using nlohmann::json;

json Mm(double m) { return std::isfinite(m) ? json(std::stod(fmt::format("{:.6g}", 1e3 * m))) : json(nullptr); }
json Num(double v) { return std::isfinite(v) ? json(std::stod(fmt::format("{:.6g}", v))) : json(nullptr); }
double At(const std::vector<double>& v, size_t i) { return i < v.size() ? v[i] : NAN; }

json BestSpeeds(const StabilityResult& r) {
  json a = json::array();
  for (int i : r.pockets)
    a.push_back({{"rpm", Num(r.boundary.rpm[static_cast<size_t>(i)])},
                 {"depth_mm", Mm(r.boundary.depth_m[static_cast<size_t>(i)])}});
  return a;
}

std::string MethodName(StabilityMethod m) {
  return m == StabilityMethod::kZeroOrder ? "zero-order solution" : "semi-discretization";
}

json Column(const std::vector<double>& v, double scale) {
  json a = json::array();
  for (double x : v) a.push_back(std::isfinite(x) ? Num(scale * x) : json(nullptr));
  return a;
}

json LobesSection(const StabilityRun& run) {
  const StabilityResult& r = *run.result;
  json s = {{"type", "lobes"}, {"id", "lobes"}, {"title", "Stability lobes"}, {"nav_title", "Lobes"}};
  s["description"] =
      "Critical axial depth of cut against spindle speed: below the curve the cut is stable. The band is the 95 % band "
      "from the fit's covariance (" +
      r.band_method +
      "). Triangles mark the stable pockets; shaded speed ranges are "
      "where the measured-FRF lobes leave the model's band. Beneath: the chatter frequency at the boundary.";
  s["rpm"] = Column(r.boundary.rpm, 1.0);
  json model = {{"label", "model (" + MethodName(r.method) + ")"},
                {"role", "model"},
                {"depth_mm", Column(r.boundary.depth_m, 1e3)},
                {"chatter_hz", Column(r.boundary.chatter_hz, 1.0)}};
  if (!r.depth_lo_m.empty()) model["lo_mm"] = Column(r.depth_lo_m, 1e3), model["hi_mm"] = Column(r.depth_hi_m, 1e3);
  s["curves"] = json::array({model});
  if (run.measured)
    s["curves"].push_back({{"label", "measured FRFs (zero-order solution)"},
                           {"role", "measured"},
                           {"depth_mm", Column(run.measured->boundary.depth_m, 1e3)},
                           {"chatter_hz", Column(run.measured->boundary.chatter_hz, 1.0)}});
  s["pockets"] = json::array();
  for (size_t k = 0; k < r.pockets.size(); ++k) {
    const size_t i = static_cast<size_t>(r.pockets[k]);
    s["pockets"].push_back({{"rpm", Num(r.boundary.rpm[i])},
                            {"depth_mm", Mm(r.boundary.depth_m[i])},
                            {"label", fmt::format("{}", k + 1)}});
  }
  s["ranges"] = json::array();
  for (const auto& g : run.disagreements) s["ranges"].push_back({{"lo_rpm", Num(g.lo_rpm)}, {"hi_rpm", Num(g.hi_rpm)}});
  return s;
}

}  // namespace

json LobesJson(const StabilityResult& r) {
  json a = json::array();
  for (size_t i = 0; i < r.boundary.rpm.size(); ++i)
    a.push_back({{"rpm", Num(r.boundary.rpm[i])},
                 {"depth_mm", Mm(r.boundary.depth_m[i])},
                 {"depth_lo_mm", Mm(At(r.depth_lo_m, i))},
                 {"depth_hi_mm", Mm(At(r.depth_hi_m, i))},
                 {"chatter_hz", Num(r.boundary.chatter_hz[i])},
                 {"lobe", r.boundary.lobe[i] >= 0 ? json(r.boundary.lobe[i]) : json(nullptr)}});
  return a;
}

json StabilityJson(const StabilityRun& run) {
  const StabilityResult& r = *run.result;
  const MillingConditions& cut = run.options->cut;
  json j = {
      {"model", run.model_path},
      {"method", ToString(r.method)},
      {"teeth", cut.teeth},
      {"kt", cut.kt},
      {"kr", cut.kr},
      {"entry_deg", cut.entry_deg},
      {"exit_deg", cut.exit_deg},
      {"lobes", LobesJson(r)},
      {"min_depth_mm", Mm(r.min_depth_m)},
      {"min_depth_chatter_hz", Num(r.min_depth_chatter_hz)},
      {"best_speeds", BestSpeeds(r)},
      {"band", {{"method", r.band_method}, {"parameters", r.band_parameters}, {"present", !r.depth_lo_m.empty()}}}};
  if (r.method == StabilityMethod::kSemiDiscretization) j["intervals"] = run.options->sd.intervals;
  if (run.measured) {
    j["measured"] = {{"frf", run.frf_path},
                     {"lobes", LobesJson(*run.measured)},
                     {"min_depth_mm", Mm(run.measured->min_depth_m)},
                     {"best_speeds", BestSpeeds(*run.measured)}};
    j["disagreements"] = json::array();
    for (const auto& g : run.disagreements)
      j["disagreements"].push_back({{"lo_rpm", Num(g.lo_rpm)},
                                    {"hi_rpm", Num(g.hi_rpm)},
                                    {"largest_difference_mm", Mm(g.largest_difference_m)}});
  }
  return j;
}

std::string StabilityCsv(const StabilityRun& run) {
  const StabilityResult& r = *run.result;
  std::string out =
      fmt::format("# identify stability, method {}, {} teeth, Kt {} N/m^2, Kr {}, entry {} deg, exit {} deg\n",
                  ToString(r.method), run.options->cut.teeth, run.options->cut.kt, run.options->cut.kr,
                  run.options->cut.entry_deg, run.options->cut.exit_deg);
  out += "rpm,depth_mm,depth_lo_mm,depth_hi_mm,chatter_hz,lobe";
  if (run.measured) out += ",measured_depth_mm,measured_chatter_hz";
  out += "\n";
  auto cell = [](const json& v) { return v.is_null() ? std::string() : v.dump(); };
  const json rows = LobesJson(r);
  const json measured = run.measured ? LobesJson(*run.measured) : json::array();
  for (size_t i = 0; i < rows.size(); ++i) {
    const json& row = rows[i];
    out += fmt::format("{},{},{},{},{},{}", cell(row["rpm"]), cell(row["depth_mm"]), cell(row["depth_lo_mm"]),
                       cell(row["depth_hi_mm"]), cell(row["chatter_hz"]), cell(row["lobe"]));
    if (run.measured) out += "," + cell(measured[i]["depth_mm"]) + "," + cell(measured[i]["chatter_hz"]);
    out += "\n";
  }
  return out;
}

json StabilityReportDocument(const StabilityRun& run) {
  const StabilityResult& r = *run.result;
  const MillingConditions& cut = run.options->cut;
  json doc =
      NewReportDocument("Stability lobes of " + run.model->name, run.command,
                        {{"model", run.model_path}, {"measurement", run.frf_path.empty() ? "none" : run.frf_path}});
  doc["subtitle"] = fmt::format("{} teeth, Kt {:.4g} N/m^2, Kr {:.3g}, immersion {:.4g}..{:.4g} deg from +y; {}",
                                cut.teeth, cut.kt, cut.kr, cut.entry_deg, cut.exit_deg, MethodName(r.method));
  std::vector<SummaryItem> items;
  items.push_back({"lowest critical depth", std::isfinite(r.min_depth_m) ? json(1e3 * r.min_depth_m) : json("none"),
                   "mm", ReportStatus::kNone, fmt::format("chatter at {:.4g} Hz", r.min_depth_chatter_hz)});
  if (!r.pockets.empty()) {
    const size_t i = static_cast<size_t>(r.pockets.front());
    items.push_back({"deepest stable pocket", 1e3 * r.boundary.depth_m[i], "mm", ReportStatus::kOk,
                     fmt::format("at {:.0f} rpm", r.boundary.rpm[i])});
  }
  items.push_back({"95 % band", r.depth_lo_m.empty() ? "none" : "present", "",
                   r.depth_lo_m.empty() ? ReportStatus::kWarning : ReportStatus::kOk, r.band_method});
  if (run.measured) {
    items.push_back({"measured: lowest critical depth",
                     std::isfinite(run.measured->min_depth_m) ? json(1e3 * run.measured->min_depth_m) : json("none"),
                     "mm", ReportStatus::kNone, run.frf_path});
    items.push_back({"speed ranges outside the band", static_cast<int>(run.disagreements.size()), "",
                     run.disagreements.empty() ? ReportStatus::kOk : ReportStatus::kWarning,
                     "measured lobes outside the model's 95 % band"});
  }
  doc["sections"].push_back(SummarySection("summary", "Summary", items));
  doc["sections"].push_back(LobesSection(run));

  std::vector<std::vector<json>> rows;
  for (size_t k = 0; k < r.pockets.size(); ++k) {
    const size_t i = static_cast<size_t>(r.pockets[k]);
    rows.push_back({static_cast<int>(k + 1), r.boundary.rpm[i], 1e3 * r.boundary.depth_m[i], Mm(At(r.depth_lo_m, i)),
                    Mm(At(r.depth_hi_m, i)), Num(r.boundary.chatter_hz[i]),
                    run.measured ? Mm(run.measured->boundary.depth_m[i]) : json(nullptr)});
  }
  json t = TableSection(
      "pockets", "Stable pockets",
      {"pocket", "speed [rpm]", "depth [mm]", "band lo [mm]", "band hi [mm]", "chatter [Hz]", "measured depth [mm]"},
      rows);
  t["description"] = "The local maxima of the boundary over the requested speeds, deepest first.";
  doc["sections"].push_back(t);
  doc["sections"].push_back(TextSection(
      "conventions", "Conventions",
      {"Feed along machine x, the cut in the x-y plane; the immersion angle is measured from +y, clockwise (slotting "
       "0..180 deg, down-milling half immersion 90..180, up-milling 0..90). Chip h = f_z sin(phi); F_t = Kt a h, "
       "F_r = Kr F_t. The tip receptance is the x, y block of the model's receptance at its point P.",
       "Zero-order solution: Altintas & Budak (1995), average directional coefficients. Semi-discretization: "
       "Insperger & Stepan (2004), first order, on the model's state space with its fitted damping."}));
  return doc;
}

}  // namespace identify
