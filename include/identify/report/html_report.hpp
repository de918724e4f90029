// The HTML report: one self-contained page per run. A command describes what it
// wants shown as a *report document*, JSON of generic section types, and RenderHtmlReport()
// turns it into a page that inlines plotly.js (2D plots), three.js (the 3D mode shapes), a small
// glue script that only maps the document to their calls, the style sheet and the document
// itself (in a <script type="application/json" id="report-document"> element). The page needs
// no network and no other file: it opens offline in any current browser and prints.
//
// The libraries come from the npm registry at set-up time (`cd src/report/web && npm ci`, which
// also bundles three.js into web/dist/) and are embedded into the binary at build time
// (src/report/web_assets.cmake). A binary built without them still works; only the report is
// unavailable: HtmlReportAvailable() is false and RenderHtmlReport() throws an InputError that
// says how to install them.
//
// ## The report document (format "identify-report/1")
//
//     {
//       "format": "identify-report/1",
//       "title": "DROOP & REIN no486/1: fit",           // page title and <h1>
//       "subtitle": "5 joints, 10 parameters",           // optional
//       "command": "identify models/droop_rein.json measurements/droop_rein/frf.csv",  // optional
//       "meta": [{"label": "model", "value": "models/droop_rein.json"},              // optional
//                {"label": "data", "value": "measurements/droop_rein/frf.csv"}],
//       "version": "0.1.0",                              // optional: identify's version
//       "created": "2025-01-31 14:02",                   // optional: set by the caller
//       "sections": [ {...}, ... ]                       // in page order
//     }
//
// Every section has "type" (below), "title" and optionally "id" (the anchor of the navigation
// bar; unique, made from the index when absent), "nav_title" (a shorter name for the bar) and
// "description" (plain text under the title). All text is plain text (escaped by the page), all numbers SI or as the
// field says. Numbers may be null where a value is missing (drawn as a gap). Frequencies are in Hz.
//
// Section types, with the fields each requires (optional ones marked ?):
//
//   "summary"   key figures as tiles.
//       {"type": "summary", "title": "Result", "items": [
//          {"label": "misfit", "value": 0.0123, "unit": "-", "status": "ok"}, ...]}
//       value: number or string; unit?, note?, status? "ok" | "warning" | "error".
//
//   "text"      paragraphs and/or a preformatted block (e.g. the command's text output).
//       {"type": "text", "title": "Notes", "paragraphs": ["..."], "preformatted": "..."}
//
//   "table"     {"type": "table", "title": "Modes", "columns": ["mode", {"label": "f", "unit": "Hz",
//                "digits": 4}], "rows": [[1, 23.41], [2, null]], "digits"?: 4,
//                "row_status"?: ["ok", "warning", null]}
//       A column is a label or {label, unit?, digits?}; cells are numbers, strings, booleans
//       or null; numbers are shown with `digits` significant digits (column, else table, else 4).
//
//   "frf_overlay"  FRFs per channel: |H| (log axis) and phase over frequency, coherence beneath.
//       {"type": "frf_overlay", "title": "FRFs", "unit": "m/N", "x_scale"?: "linear" | "log",
//        "band_hz"?: [lo, hi],                       // fitted band, the rest is shaded
//        "freq_hz": [f0, f1, ...],
//        "channels": [{"name": "Hxx", "description"?: "...",
//                      "coherence"?: [c0, c1, ...],   // 0..1, same length as freq_hz
//                      "curves": [{"label": "measured", "role": "measured", "re": [...], "im": [...]},
//                                 {"label": "fitted model", "role": "fitted", "mag": [...], "phase_deg": [...],
//                                  "freq_hz"?: [...]}]}]}
//       A curve is re+im or mag+phase_deg, on the section's freq_hz unless it has its own.
//       role picks the style: "measured", "initial", "fitted", "before", "after" or "" (other).
//       One plot per channel, traces: |H| and phase of each curve, plus coherence.
//
//   "stabilisation"  stabilisation diagram with the selected poles, and the CMIF.
//       {"type": "stabilisation", "title": "...",
//        "poles": {"order": [...], "f_hz": [...], "zeta": [...],         // columns, one per pole
//                  "class": ["stable" | "frequency" | "damping" | "new", ...]},
//        "selected"?: [{"f_hz": 23.4, "zeta": 0.012, "label"?: "1"}],
//        "cmif"?: {"freq_hz": [...], "curves": [{"label": "sigma 1", "values": [...]}]},
//        "order_label"?: "model order"}
//       stable: f, zeta and shape stable; frequency: f only; damping: f and zeta; new: neither.
//       Traces: one per class present, one for the selected poles, one per CMIF curve.
//
//   "parameters"  values with intervals as error bars on log axes, one axis per unit, and a table.
//       {"type": "parameters", "title": "...", "interval_label"?: "95 % interval",
//        "parameters": [{"name": "k_theta", "value": 2.4e11, "unit": "N m/rad",
//                        "lo"?: 2.1e11, "hi"?: 2.7e11,            // interval, lo <= value <= hi
//                        "start"?: ..., "lower"?: ..., "upper"?: ...,  // start value and bounds
//                        "identifiable"?: true, "fixed"?: false, "note"?: "..."}]}
//       Per unit (in order of appearance) the traces: bounds (if any), start values (if any),
//       identifiable estimates (if any), not identifiable estimates (if any).
//
//   "heatmap"   a matrix: the correlation matrix, the diagnose gap map (channel x band).
//       {"type": "heatmap", "title": "...", "rows": ["k_theta", ...], "columns": [...],
//        "values": [[...], ...],                  // rows x columns, null for no value
//        "scale"?: "diverging" | "sequential",    // diverging: symmetric about 0 (correlation)
//        "zmin"?: -1, "zmax"?: 1, "annotate"?: true, "digits"?: 2,
//        "x_title"?: "", "y_title"?: "", "colorbar_title"?: ""}
//       One trace, rows x columns points.
//
//   "bars"      grouped bars: the compare ranking (misfit, held-out misfit), the diagnose
//               effects by gap removed.
//       {"type": "bars", "title": "...", "labels": ["model A", ...],
//        "series": [{"name": "misfit", "values": [...], "errors"?: [...]}],
//        "orientation"?: "vertical" | "horizontal", "value_title"?: "misfit [-]",
//        "log"?: false, "highlight"?: 0}          // index of the label to emphasise (the winner)
//       One trace per series, labels points each.
//
//   "lobes"     stability lobes: critical depth of cut over spindle speed, the chatter frequency beneath.
//       {"type": "lobes", "title": "...", "rpm": [n0, n1, ...],
//        "curves": [{"label": "model (zero-order)", "role"?: "model" | "measured" | "",
//                    "depth_mm": [...], "lo_mm"?: [...], "hi_mm"?: [...],   // band, same length as rpm
//                    "chatter_hz"?: [...]}],
//        "pockets"?: [{"rpm": 4200, "depth_mm": 3.1, "label"?: "1"}],      // stable pockets, marked
//        "ranges"?: [{"lo_rpm": 3000, "hi_rpm": 3400, "label"?: "..."}],   // speed ranges, shaded
//        "depth_title"?: "critical depth [mm]"}
//       Traces: per curve its band (two traces, filled between) if any, its depth, its chatter
//       frequency (lower plot) if any; one for the pockets if any. Ranges are shapes, not traces.
//
//   "modal_comparison"  the modal table, measured against model (either may be absent).
//       {"type": "modal_comparison", "title": "...", "measured_label"?: "measured",
//        "model_label"?: "fitted model",
//        "modes": [{"label": "1", "measured"?: {"f_hz": 23.1, "zeta": 0.011},
//                   "model"?: {"f_hz": 23.4, "zeta": 0.012}, "mac"?: 0.98, "direction"?: "x"}]}
//       A table (with the differences) and a plot zeta over f: one trace per side present.
//
//   "mode_shapes"  the kinematic chain as a 3D line drawing, animated one mode at a time.
//       {"type": "mode_shapes", "title": "...",
//        "geometry": {"points": [{"name": "P", "xyz": [2.12, 0.34, 2.7], "kind": "point",
//                                  "body"?: 3, "label"?: true, "measurement"?: true,
//                                  "grounded"?: false}],
//                     "lines": [{"from": 0, "to": 1, "body"?: 3}],   // indices into points
//                     "bodies"?: ["gantry", ...], "up"?: [0, 0, 1]},
//        "scale": 0.35,                           // drawn displacement [m] of a unit entry
//        "modes": [{"label": "mode 1", "f_hz": 23.4, "zeta": 0.012, "note"?: "x at P",
//                   "re": [[x, y, z], ...], "im": [[x, y, z], ...]}]}   // one per point
//       kind: "point" (named), "pivot" (a joint), "cog", "ground". A point is drawn at
//       xyz + scale * a * Re((re + i im) e^{i phi}), phi animated, a the page's amplitude.
//
// ## What the page reports about itself
// When it has drawn every section, the page sets <html data-report-state="done"> and writes
// into <script type="application/json" id="report-status"> (and window.__reportStatus):
//     {"state": "done", "errors": ["..."],         // script errors, one string each
//      "plots": [{"section": "frf", "id": "frf-0", "kind": "plotly" | "three",
//                 "traces": 7, "points": 5600}], "webgl": true}
// A three.js plot counts one trace per mode and one point per geometry point. The browser test
// (tests/report/browser_test.cpp) reads it back from headless Chromium.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "identify/common/diagnostics.hpp"
#include "identify/modal/poles.hpp"
#include "identify/model/chain_model.hpp"

namespace identify {

inline constexpr const char* kReportFormat = "identify-report/1";

// ---------------------------------------------------------------------------------------------
// Rendering

/// True if the plotting libraries were embedded when this binary was built.
bool HtmlReportAvailable();

/// Why the report is unavailable and how to install it (empty if available).
std::string HtmlReportUnavailableMessage();

/// Versions of the embedded libraries, {"plotly": "4.1.1", "three": "0.187.0"} (empty if absent).
nlohmann::json HtmlReportLibraryVersions();

/// Checks a document against the schema above: required fields, types, lengths that must agree
/// (a curve against freq_hz, a matrix against its labels, ...), unique section ids. Appends one
/// diagnostic per finding (field = JSON path, `sections[2].channels[0].curves[1].re`; file
/// "report document") and returns true if there is none.
bool ValidateReportDocument(const nlohmann::json& document, Diagnostics* diagnostics);

/// The whole page. Throws InputError (field "--report") when the libraries are not embedded,
/// std::invalid_argument naming the JSON path when the document breaks the schema (a bug of the
/// command that built it).
std::string RenderHtmlReport(const nlohmann::json& document);

/// RenderHtmlReport written atomically to `path` (WriteFileAtomically: the old file stays if the
/// write fails). Throws as RenderHtmlReport, and IoError naming the path if it cannot write.
void WriteHtmlReport(const std::string& path, const nlohmann::json& document);

// ---------------------------------------------------------------------------------------------
// Building a document. Each builder returns one section (JSON) to append to "sections"; values
// are rounded to 6 significant digits (display only), non-finite values become null.

/// An empty document with its header.
nlohmann::json NewReportDocument(const std::string& title, const std::string& command = "",
                                 const std::vector<std::pair<std::string, std::string>>& meta = {});

nlohmann::json TextSection(const std::string& id, const std::string& title, const std::vector<std::string>& paragraphs,
                           const std::string& preformatted = "");

/// How a key figure or a table row came out: its colour on the page.
enum class ReportStatus { kNone, kOk, kWarning, kError };
const char* ToString(ReportStatus status);  ///< "" | "ok" | "warning" | "error"

struct SummaryItem {
  std::string label;
  nlohmann::json value;  ///< number or string
  std::string unit;
  ReportStatus status = ReportStatus::kNone;
  std::string note;
};
nlohmann::json SummarySection(const std::string& id, const std::string& title, const std::vector<SummaryItem>& items);

/// columns: labels; rows: cells (numbers, strings, null).
nlohmann::json TableSection(const std::string& id, const std::string& title, const std::vector<std::string>& columns,
                            const std::vector<std::vector<nlohmann::json>>& rows, int digits = 4);

/// What a curve of an FRF overlay is: its style on the page.
enum class CurveRole { kOther, kMeasured, kInitial, kFitted, kBefore, kAfter };
const char* ToString(CurveRole role);  ///< "" | "measured" | "initial" | "fitted" | "before" | "after"

/// One curve of an FRF overlay: H at each line, in the section's unit.
struct FrfCurve {
  std::string label;  ///< legend text: "measured", "start model", "fitted model"
  CurveRole role = CurveRole::kOther;
  Eigen::VectorXcd values;  ///< H [unit of the section]
  Eigen::VectorXd freq_hz;  ///< its own frequency lines [Hz]; empty: the section's
};
struct FrfOverlayChannel {
  std::string name;         ///< "Hxx"
  std::string description;  ///< optional
  std::vector<FrfCurve> curves;
  Eigen::VectorXd coherence;  ///< 0..1 per line of the section; empty if none
};
/// FRF overlays from plain arrays. band_hz: the fitted band (lo, hi) or (0, 0) for none.
nlohmann::json FrfOverlaySection(const std::string& id, const std::string& title, const Eigen::VectorXd& freq_hz,
                                 const std::vector<FrfOverlayChannel>& channels, const std::string& unit = "m/N",
                                 std::pair<double, double> band_hz = {0.0, 0.0});

/// What a pole of a stabilisation diagram shares with the poles of the order below.
enum class PoleStability {
  kStable,     ///< f, zeta and shape
  kFrequency,  ///< f only
  kDamping,    ///< f and zeta
  kNew,        ///< neither
};
const char* ToString(PoleStability stability);  ///< "stable" | "frequency" | "damping" | "new"

/// One pole of a stabilisation diagram.
struct StabilisationPoint {
  int order = 0;
  double f_hz = 0.0;  ///< [Hz]
  double zeta = 0.0;  ///< [-]
  PoleStability stability = PoleStability::kNew;
};
struct SelectedPole {
  double f_hz = 0.0, zeta = 0.0;
  std::string label;
};
/// cmif_curves: singular values per line of cmif_freq_hz, largest first (may be empty).
nlohmann::json StabilisationSection(const std::string& id, const std::string& title,
                                    const std::vector<StabilisationPoint>& poles,
                                    const std::vector<SelectedPole>& selected, const Eigen::VectorXd& cmif_freq_hz,
                                    const std::vector<Eigen::VectorXd>& cmif_curves);

struct ParameterRow {
  std::string name;
  double value = 0.0;
  std::string unit;
  std::optional<double> lo, hi;               ///< interval (95 %)
  std::optional<double> start, lower, upper;  ///< start value and bounds of the fit
  bool identifiable = true;
  bool fixed = false;
  std::string note;
};
nlohmann::json ParametersSection(const std::string& id, const std::string& title,
                                 const std::vector<ParameterRow>& parameters,
                                 const std::string& interval_label = "95 % interval");

/// The colour scale of a heat map.
enum class HeatmapScale {
  kDiverging,   ///< symmetric about 0, e.g. correlations in [-1, 1]
  kSequential,  ///< from the smallest value to the largest
};
const char* ToString(HeatmapScale scale);  ///< "diverging" | "sequential"

/// A matrix as a heat map. NaN entries are drawn as no value. A diverging map of values within
/// [-1, 1] (a correlation matrix) spans the full scale -1 .. 1.
nlohmann::json HeatmapSection(const std::string& id, const std::string& title, const std::vector<std::string>& rows,
                              const std::vector<std::string>& columns, const Eigen::MatrixXd& values,
                              HeatmapScale scale = HeatmapScale::kDiverging, bool annotate = true);

struct BarSeries {
  std::string name;
  std::vector<double> values;  ///< one per label
  std::vector<double> errors;  ///< empty, or one per label
};
nlohmann::json BarsSection(const std::string& id, const std::string& title, const std::vector<std::string>& labels,
                           const std::vector<BarSeries>& series, const std::string& value_title, int highlight = -1,
                           bool horizontal = false);

struct ModeComparisonRow {
  std::string label;
  std::optional<double> f_measured_hz, zeta_measured;  ///< [Hz], [-]
  std::optional<double> f_model_hz, zeta_model;
  std::optional<double> mac;  ///< [-]
  std::string direction;      ///< dominant direction at P, "x" .. "z", or ""
};
nlohmann::json ModalComparisonSection(const std::string& id, const std::string& title,
                                      const std::vector<ModeComparisonRow>& modes,
                                      const std::string& measured_label = "measured",
                                      const std::string& model_label = "model");

/// The rows of a modal table of one model (model side only), from ModalTable(solution).
std::vector<ModeComparisonRow> ModelModeRows(const ModalSolution& solution);

struct ModeShapeOptions {
  int max_modes = 12;               ///< the lowest oscillatory modes shown
  bool include_overdamped = false;  ///< also real (overdamped) poles
  double display_fraction = 0.06;   ///< largest drawn displacement / size of the drawing
};

/// The mode shapes of the chain in 3D: the drawing and deflections of modal/mode_shape_geometry.hpp
/// (KinematicChainGeometry, ModeDeflections), a point named with the joints that pivot at it;
/// "scale" makes the largest drawn displacement display_fraction of the drawing's diagonal.
/// Modes in the order of ModalTable(solution). Precondition: the solution's poles were computed
/// for `model`.
nlohmann::json ModeShapeSection(const ChainModel& model, const ModalSolution& solution,
                                const ModeShapeOptions& options = {}, const std::string& id = "mode-shapes",
                                const std::string& title = "Mode shapes");

}  // namespace identify
