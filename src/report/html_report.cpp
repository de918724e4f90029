#include "identify/report/html_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <set>
#include <stdexcept>

#include "identify/common/atomic_file.hpp"
#include "identify/modal/mode_shape_geometry.hpp"
#include "report/web_assets.hpp"

#ifndef IDENTIFY_WEB_DIR
#define IDENTIFY_WEB_DIR "src/report/web"
#endif
#ifndef IDENTIFY_VERSION
#define IDENTIFY_VERSION "unknown"
#endif

namespace identify {
namespace {

using nlohmann::json;

const char* const kDocumentFile = "report document";

// ---------------------------------------------------------------------------------------------
// Validation: every finding names its JSON path.

class Checker {
 public:
  explicit Checker(Diagnostics* diagnostics) : diagnostics_(diagnostics) {}

  void Error(const std::string& path, const std::string& message) {
    diagnostics_->Error(kDocumentFile, 0, path, message);
    ok_ = false;
  }
  bool ok() const { return ok_; }

  /// The member `key` of object `o`, or nullptr (with an error when required).
  const json* Member(const json& o, const std::string& path, const std::string& key, bool required) {
    auto it = o.find(key);
    if (it == o.end() || (it->is_null() && required)) {
      if (required) Error(Join(path, key), "missing");
      return nullptr;
    }
    return &*it;
  }
  bool String(const json& o, const std::string& path, const std::string& key, bool required) {
    return Scalar(o, path, key, required, &json::is_string, "a string");
  }
  bool Number(const json& o, const std::string& path, const std::string& key, bool required) {
    return Scalar(o, path, key, required, &json::is_number, "a number");
  }
  /// An array (of `length` entries unless length < 0); returns it or nullptr.
  const json* Array(const json& o, const std::string& path, const std::string& key, bool required, long length = -1) {
    const json* v = Member(o, path, key, required);
    if (!v) return nullptr;
    if (!v->is_array()) {
      Error(Join(path, key), "expected an array, got " + std::string(v->type_name()));
      return nullptr;
    }
    if (length >= 0 && static_cast<long>(v->size()) != length) {
      Error(Join(path, key), fmt::format("has {} entries, expected {}", v->size(), length));
      return nullptr;
    }
    return v;
  }
  /// An array of numbers or nulls.
  const json* Numbers(const json& o, const std::string& path, const std::string& key, bool required, long length = -1) {
    return ArrayOf(
        o, path, key, required, length, [](const json& v) { return v.is_number() || v.is_null(); },
        "expected a number or null");
  }
  const json* Strings(const json& o, const std::string& path, const std::string& key, bool required, long length = -1) {
    return ArrayOf(
        o, path, key, required, length, [](const json& v) { return v.is_string(); }, "expected a string");
  }
  /// Each entry of an array of objects, with its path.
  template <typename F>
  void Objects(const json* array, const std::string& path, F&& check) {
    if (!array) return;
    for (size_t i = 0; i < array->size(); ++i) {
      const std::string p = fmt::format("{}[{}]", path, i);
      if (!(*array)[i].is_object()) {
        Error(p, "expected an object");
        continue;
      }
      check((*array)[i], p);
    }
  }
  /// A required array of objects that is not empty (else "has no <what>"), each entry checked.
  template <typename F>
  void NonEmptyObjects(const json& o, const std::string& path, const std::string& key, const char* what, F&& check) {
    const json* array = Array(o, path, key, true);
    if (array && array->empty()) Error(Join(path, key), std::string("has no ") + what);
    Objects(array, Join(path, key), check);
  }
  bool OneOf(const json& o, const std::string& path, const std::string& key, const std::set<std::string>& allowed) {
    const json* v = Member(o, path, key, false);
    if (!v) return true;
    if (!v->is_string() || !allowed.count(v->get<std::string>())) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
      Error(Join(path, key), "expected one of " + list);
      return false;
    }
    return true;
  }

  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  /// The member `key`, absent (fine unless required) or of the type `is` checks.
  bool Scalar(const json& o, const std::string& path, const std::string& key, bool required, bool (json::*is)() const,
              const char* expected) {
    const json* v = Member(o, path, key, required);
    if (!v) return !required;
    if (!(v->*is)()) {
      Error(Join(path, key), std::string("expected ") + expected + ", got " + std::string(v->type_name()));
      return false;
    }
    return true;
  }
  /// An array (see Array) whose every entry passes `ok`; the first that does not is an error.
  template <typename Ok>
  const json* ArrayOf(const json& o, const std::string& path, const std::string& key, bool required, long length, Ok ok,
                      const char* message) {
    const json* v = Array(o, path, key, required, length);
    if (!v) return nullptr;
    for (size_t i = 0; i < v->size(); ++i) {
      if (!ok((*v)[i])) {
        Error(fmt::format("{}[{}]", Join(path, key), i), message);
        return nullptr;
      }
    }
    return v;
  }

  Diagnostics* diagnostics_;
  bool ok_ = true;
};

void CheckSummary(Checker& c, const json& s, const std::string& path) {
  c.Objects(c.Array(s, path, "items", true), path + ".items", [&](const json& item, const std::string& p) {
    c.String(item, p, "label", true);
    const json* v = c.Member(item, p, "value", true);
    if (v && !v->is_number() && !v->is_string()) c.Error(p + ".value", "expected a number or a string");
    c.OneOf(item, p, "status", {"", "ok", "warning", "error"});
  });
}

void CheckText(Checker& c, const json& s, const std::string& path) {
  c.Strings(s, path, "paragraphs", false);
  c.String(s, path, "preformatted", false);
}

void CheckTable(Checker& c, const json& s, const std::string& path) {
  const json* columns = c.Array(s, path, "columns", true);
  if (!columns) return;
  for (size_t j = 0; j < columns->size(); ++j) {
    const json& col = (*columns)[j];
    const std::string p = fmt::format("{}.columns[{}]", path, j);
    if (col.is_object()) {
      c.String(col, p, "label", true);
    } else if (!col.is_string()) {
      c.Error(p, "expected a label or {\"label\": ...}");
    }
  }
  const json* rows = c.Array(s, path, "rows", true);
  if (!rows) return;
  for (size_t i = 0; i < rows->size(); ++i) {
    const std::string p = fmt::format("{}.rows[{}]", path, i);
    const json& row = (*rows)[i];
    if (!row.is_array() || row.size() != columns->size()) {
      c.Error(p, fmt::format("expected an array of {} cells (one per column)", columns->size()));
      continue;
    }
    for (size_t j = 0; j < row.size(); ++j) {
      if (row[j].is_object() || row[j].is_array())
        c.Error(fmt::format("{}[{}]", p, j), "a cell is a number, string, boolean or null");
    }
  }
  c.Array(s, path, "row_status", false, static_cast<long>(rows->size()));
}

void CheckFrfOverlay(Checker& c, const json& s, const std::string& path) {
  const json* freq = c.Numbers(s, path, "freq_hz", true);
  if (!freq) return;
  if (freq->empty()) c.Error(path + ".freq_hz", "has no line");
  const long lines = static_cast<long>(freq->size());
  c.String(s, path, "unit", false);
  c.OneOf(s, path, "x_scale", {"linear", "log"});
  c.Numbers(s, path, "band_hz", false, 2);
  c.NonEmptyObjects(s, path, "channels", "channel", [&](const json& ch, const std::string& p) {
    c.String(ch, p, "name", true);
    c.Numbers(ch, p, "coherence", false, lines);
    c.NonEmptyObjects(ch, p, "curves", "curve", [&](const json& curve, const std::string& q) {
      c.String(curve, q, "label", true);
      c.OneOf(curve, q, "role", {"", "measured", "initial", "fitted", "before", "after"});
      long n = lines;
      if (curve.contains("freq_hz")) {
        const json* own = c.Numbers(curve, q, "freq_hz", true);
        n = own ? static_cast<long>(own->size()) : -1;
      }
      if (curve.contains("re") || curve.contains("im")) {
        c.Numbers(curve, q, "re", true, n);
        c.Numbers(curve, q, "im", true, n);
      } else if (curve.contains("mag")) {
        c.Numbers(curve, q, "mag", true, n);
        c.Numbers(curve, q, "phase_deg", false, n);
      } else {
        c.Error(q, "expected re and im, or mag and phase_deg");
      }
    });
  });
}

void CheckStabilisation(Checker& c, const json& s, const std::string& path) {
  const json* poles = c.Member(s, path, "poles", true);
  if (poles) {
    const std::string p = path + ".poles";
    if (!poles->is_object()) {
      c.Error(p, "expected an object of columns");
    } else if (const json* f = c.Numbers(*poles, p, "f_hz", true)) {
      const long n = static_cast<long>(f->size());
      c.Numbers(*poles, p, "order", true, n);
      c.Numbers(*poles, p, "zeta", true, n);
      if (const json* cls = c.Strings(*poles, p, "class", true, n)) {
        for (size_t i = 0; i < cls->size(); ++i) {
          const std::string k = (*cls)[i].get<std::string>();
          if (k != "stable" && k != "frequency" && k != "damping" && k != "new") {
            c.Error(fmt::format("{}.class[{}]", p, i), "expected \"stable\", \"frequency\", \"damping\" or \"new\"");
            break;
          }
        }
      }
    }
  }
  c.Objects(c.Array(s, path, "selected", false), path + ".selected", [&](const json& sel, const std::string& p) {
    c.Number(sel, p, "f_hz", true);
    c.Number(sel, p, "zeta", true);
  });
  if (const json* cmif = c.Member(s, path, "cmif", false)) {
    const std::string p = path + ".cmif";
    if (!cmif->is_object()) {
      c.Error(p, "expected an object");
    } else if (const json* f = c.Numbers(*cmif, p, "freq_hz", true)) {
      c.Objects(c.Array(*cmif, p, "curves", true), p + ".curves", [&](const json& curve, const std::string& q) {
        c.Numbers(curve, q, "values", true, static_cast<long>(f->size()));
      });
    }
  }
}

void CheckParameters(Checker& c, const json& s, const std::string& path) {
  c.Objects(c.Array(s, path, "parameters", true), path + ".parameters", [&](const json& p, const std::string& q) {
    c.String(p, q, "name", true);
    c.Number(p, q, "value", true);
    c.String(p, q, "unit", false);
    for (const char* key : {"lo", "hi", "start", "lower", "upper"}) c.Number(p, q, key, false);
  });
}

void CheckHeatmap(Checker& c, const json& s, const std::string& path) {
  const json* rows = c.Strings(s, path, "rows", true);
  const json* cols = c.Strings(s, path, "columns", true);
  c.OneOf(s, path, "scale", {"diverging", "sequential"});
  if (!rows || !cols) return;
  const json* values = c.Array(s, path, "values", true, static_cast<long>(rows->size()));
  if (!values) return;
  for (size_t i = 0; i < values->size(); ++i) {
    const json& row = (*values)[i];
    const std::string p = fmt::format("{}.values[{}]", path, i);
    if (!row.is_array() || row.size() != cols->size()) {
      c.Error(p, fmt::format("expected {} numbers (one per column)", cols->size()));
      continue;
    }
    for (const auto& v : row) {
      if (!v.is_number() && !v.is_null()) {
        c.Error(p, "expected numbers or null");
        break;
      }
    }
  }
}

void CheckBars(Checker& c, const json& s, const std::string& path) {
  const json* labels = c.Strings(s, path, "labels", true);
  c.OneOf(s, path, "orientation", {"vertical", "horizontal"});
  if (!labels) return;
  const long n = static_cast<long>(labels->size());
  c.NonEmptyObjects(s, path, "series", "series", [&](const json& ser, const std::string& p) {
    c.String(ser, p, "name", true);
    c.Numbers(ser, p, "values", true, n);
    c.Numbers(ser, p, "errors", false, n);
  });
  if (const json* h = c.Member(s, path, "highlight", false)) {
    if (!h->is_number_integer() || h->get<long>() < 0 || h->get<long>() >= n)
      c.Error(path + ".highlight", "expected the index of a label");
  }
}

void CheckLobes(Checker& c, const json& s, const std::string& path) {
  const json* rpm = c.Numbers(s, path, "rpm", true);
  if (!rpm) return;
  const long n = static_cast<long>(rpm->size());
  c.NonEmptyObjects(s, path, "curves", "curves", [&](const json& curve, const std::string& p) {
    c.String(curve, p, "label", true);
    c.OneOf(curve, p, "role", {"model", "measured", ""});
    c.Numbers(curve, p, "depth_mm", true, n);
    for (const char* key : {"lo_mm", "hi_mm", "chatter_hz"}) c.Numbers(curve, p, key, false, n);
  });
  c.Objects(c.Array(s, path, "pockets", false), path + ".pockets", [&](const json& pocket, const std::string& p) {
    c.Number(pocket, p, "rpm", true);
    c.Number(pocket, p, "depth_mm", true);
    c.String(pocket, p, "label", false);
  });
  c.Objects(c.Array(s, path, "ranges", false), path + ".ranges", [&](const json& range, const std::string& p) {
    c.Number(range, p, "lo_rpm", true);
    c.Number(range, p, "hi_rpm", true);
    c.String(range, p, "label", false);
  });
  c.String(s, path, "depth_title", false);
}

void CheckModalComparison(Checker& c, const json& s, const std::string& path) {
  c.Objects(c.Array(s, path, "modes", true), path + ".modes", [&](const json& m, const std::string& p) {
    c.String(m, p, "label", true);
    for (const char* side : {"measured", "model"}) {
      const json* v = c.Member(m, p, side, false);
      if (!v) continue;
      if (!v->is_object()) {
        c.Error(Checker::Join(p, side), "expected {\"f_hz\": ..., \"zeta\": ...}");
        continue;
      }
      c.Number(*v, Checker::Join(p, side), "f_hz", true);
      c.Number(*v, Checker::Join(p, side), "zeta", true);
    }
  });
}

bool IsVector3(const json& v) {
  return v.is_array() && v.size() == 3 && v[0].is_number() && v[1].is_number() && v[2].is_number();
}

void CheckModeShapes(Checker& c, const json& s, const std::string& path) {
  const json* geometry = c.Member(s, path, "geometry", true);
  c.Number(s, path, "scale", true);
  if (!geometry) return;
  const std::string g = path + ".geometry";
  if (!geometry->is_object()) {
    c.Error(g, "expected an object");
    return;
  }
  const json* points = c.Array(*geometry, g, "points", true);
  if (!points) return;
  if (points->empty()) c.Error(g + ".points", "has no point");
  const long n = static_cast<long>(points->size());
  c.Objects(points, g + ".points", [&](const json& p, const std::string& q) {
    c.String(p, q, "name", true);
    const json* xyz = c.Member(p, q, "xyz", true);
    if (xyz && !IsVector3(*xyz)) c.Error(q + ".xyz", "expected [x, y, z]");
  });
  c.Objects(c.Array(*geometry, g, "lines", true), g + ".lines", [&](const json& l, const std::string& q) {
    for (const char* end : {"from", "to"}) {
      const json* v = c.Member(l, q, end, true);
      if (v && (!v->is_number_integer() || v->get<long>() < 0 || v->get<long>() >= n)) {
        c.Error(Checker::Join(q, end), fmt::format("expected the index of a point (0 .. {})", n - 1));
      }
    }
  });
  c.Objects(c.Array(s, path, "modes", true), path + ".modes", [&](const json& m, const std::string& q) {
    c.String(m, q, "label", true);
    c.Number(m, q, "f_hz", true);
    c.Number(m, q, "zeta", true);
    for (const char* part : {"re", "im"}) {
      const json* a = c.Array(m, q, part, true, n);
      if (!a) continue;
      for (size_t i = 0; i < a->size(); ++i) {
        if (!IsVector3((*a)[i])) {
          c.Error(fmt::format("{}.{}[{}]", q, part, i), "expected [x, y, z]");
          break;
        }
      }
    }
  });
}

// ---------------------------------------------------------------------------------------------
// Rendering.

std::string EscapeHtml(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char ch : s) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += ch;
    }
  }
  return out;
}

std::string StringOr(const json& o, const char* key, const std::string& fallback = "") {
  auto it = o.find(key);
  return it != o.end() && it->is_string() ? it->get<std::string>() : fallback;
}

/// The static part of the header (shown even without scripts): subtitle, command, inputs.
std::string HeaderHtml(const json& document) {
  std::string html;
  const std::string subtitle = StringOr(document, "subtitle");
  if (!subtitle.empty()) html += "    <p class=\"subtitle\">" + EscapeHtml(subtitle) + "</p>\n";
  const std::string command = StringOr(document, "command");
  if (!command.empty()) html += "    <div class=\"command\">$ " + EscapeHtml(command) + "</div>\n";
  std::vector<std::pair<std::string, std::string>> meta;
  if (auto it = document.find("meta"); it != document.end() && it->is_array()) {
    for (const auto& m : *it) {
      if (m.is_object()) meta.emplace_back(StringOr(m, "label"), StringOr(m, "value"));
    }
  }
  const std::string created = StringOr(document, "created");
  if (!created.empty()) meta.emplace_back("created", created);
  if (!meta.empty()) {
    html += "    <dl class=\"meta\">\n";
    for (const auto& [label, value] : meta) {
      html += "      <div><dt>" + EscapeHtml(label) + "</dt><dd>" + EscapeHtml(value) + "</dd></div>\n";
    }
    html += "    </dl>\n";
  }
  return html;
}

/// The document as the text of a <script type="application/json"> element: '<' can only occur
/// inside JSON strings, where \u003c means the same, so "</script>" cannot end the element.
std::string DocumentJson(const json& document) {
  const std::string text = document.dump(-1, ' ', false, json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size() + 64);
  for (char ch : text) {
    if (ch == '<') {
      out += "\\u003c";
    } else {
      out += ch;
    }
  }
  return out;
}

/// Replaces each @@NAME@@ of the template by values.at(NAME), in one pass (so that a value,
/// e.g. a library holding "@@", is never scanned again).
std::string FillTemplate(std::string_view page, const std::vector<std::pair<std::string, std::string_view>>& values) {
  std::string out;
  size_t total = page.size();
  for (const auto& v : values) total += v.second.size();
  out.reserve(total);
  size_t pos = 0;
  while (true) {
    const size_t start = page.find("@@", pos);
    if (start == std::string_view::npos) break;
    const size_t end = page.find("@@", start + 2);
    assert(end != std::string_view::npos && "unbalanced @@ marker in report.html");
    const std::string_view name = page.substr(start + 2, end - start - 2);
    out.append(page.substr(pos, start - pos));
    auto it = std::find_if(values.begin(), values.end(), [&](const auto& v) { return v.first == name; });
    assert(it != values.end() && "unknown marker in report.html");
    if (it != values.end()) out.append(it->second);
    pos = end + 2;
  }
  out.append(page.substr(pos));
  return out;
}

// ---------------------------------------------------------------------------------------------
// Builders.

/// 6 significant digits are plenty for a plot and keep the page small; non-finite: null.
json Round(double x) {
  if (!std::isfinite(x)) return nullptr;
  if (x == 0.0) return 0.0;
  return std::stod(fmt::format("{:.6g}", x));
}

json Rounded(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(Round(v[i]));
  return a;
}

json Rounded(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(Round(x));
  return a;
}

/// The document's name of an enumerator: names[value], the names in the enumerators' order.
template <typename Enum, size_t N>
const char* NameOf(Enum value, const char* const (&names)[N]) {
  const auto i = static_cast<size_t>(value);
  return i < N ? names[i] : "";
}

json Section(const std::string& type, const std::string& id, const std::string& title) {
  json s = {{"type", type}, {"title", title}};
  if (!id.empty()) s["id"] = id;
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

bool HtmlReportAvailable() {
  return report::FindWebAsset("dist/plotly.min.js").has_value() &&
         report::FindWebAsset("dist/three.min.js").has_value();
}

std::string HtmlReportUnavailableMessage() {
  if (HtmlReportAvailable()) return "";
  return std::string(
             "the HTML report is not available: this identify was built without its plotting libraries "
             "(plotly.js, three.js). Install them with `cd src/report/web && npm ci` (in ") +
         IDENTIFY_WEB_DIR + "), then rebuild (`cmake --build --preset release`)";
}

json HtmlReportLibraryVersions() {
  const auto text = report::FindWebAsset("dist/versions.json");
  if (!text) return json::object();
  json v = json::parse(*text, nullptr, false);
  return v.is_object() ? v : json::object();
}

bool ValidateReportDocument(const json& document, Diagnostics* diagnostics) {
  Checker c(diagnostics);
  if (!document.is_object()) {
    c.Error("", "a report document is a JSON object");
    return false;
  }
  if (c.String(document, "", "format", true) && document["format"] != kReportFormat) {
    c.Error("format", std::string("expected \"") + kReportFormat + "\"");
  }
  c.String(document, "", "title", true);
  for (const char* key : {"subtitle", "command", "version", "created"}) c.String(document, "", key, false);
  c.Objects(c.Array(document, "", "meta", false), "meta", [&](const json& m, const std::string& p) {
    c.String(m, p, "label", true);
    c.String(m, p, "value", true);
  });
  const json* sections = c.Array(document, "", "sections", true);
  std::set<std::string> ids;
  c.Objects(sections, "sections", [&](const json& s, const std::string& p) {
    if (!c.String(s, p, "type", true) || !c.String(s, p, "title", true) || !c.String(s, p, "id", false)) return;
    if (s.contains("id")) {
      const std::string id = s["id"].get<std::string>();
      if (!ids.insert(id).second) c.Error(p + ".id", "\"" + id + "\" is the id of an earlier section");
    }
    c.String(s, p, "description", false);
    const std::string type = s["type"].get<std::string>();
    if (type == "summary")
      CheckSummary(c, s, p);
    else if (type == "text")
      CheckText(c, s, p);
    else if (type == "table")
      CheckTable(c, s, p);
    else if (type == "frf_overlay")
      CheckFrfOverlay(c, s, p);
    else if (type == "stabilisation")
      CheckStabilisation(c, s, p);
    else if (type == "parameters")
      CheckParameters(c, s, p);
    else if (type == "heatmap")
      CheckHeatmap(c, s, p);
    else if (type == "bars")
      CheckBars(c, s, p);
    else if (type == "lobes")
      CheckLobes(c, s, p);
    else if (type == "modal_comparison")
      CheckModalComparison(c, s, p);
    else if (type == "mode_shapes")
      CheckModeShapes(c, s, p);
    else
      c.Error(p + ".type", "unknown section type \"" + type +
                               "\" (expected summary, text, table, frf_overlay, "
                               "stabilisation, parameters, heatmap, bars, lobes, modal_comparison or mode_shapes)");
  });
  return c.ok();
}

std::string RenderHtmlReport(const json& document) {
  Diagnostics findings;
  if (!ValidateReportDocument(document, &findings)) {
    throw std::invalid_argument("invalid report document:\n" + findings.ToString());
  }
  if (!HtmlReportAvailable()) throw InputError("", 0, "--report", HtmlReportUnavailableMessage());
  const auto page = report::FindWebAsset("report.html");
  const auto css = report::FindWebAsset("report.css");
  const auto glue = report::FindWebAsset("report.js");
  assert(page && css && glue);  // always embedded (embed_web_assets.cmake requires them)
  const json versions = HtmlReportLibraryVersions();
  const std::string title = EscapeHtml(StringOr(document, "title"));
  const std::string version = EscapeHtml(StringOr(document, "version", IDENTIFY_VERSION));
  const std::string plotly_version = EscapeHtml(StringOr(versions, "plotly", "?"));
  const std::string three_version = EscapeHtml(StringOr(versions, "three", "?"));
  const std::string header = HeaderHtml(document);
  const std::string data = DocumentJson(document);
  return FillTemplate(*page, {{"TITLE", title},
                              {"VERSION", version},
                              {"PLOTLY_VERSION", plotly_version},
                              {"THREE_VERSION", three_version},
                              {"HEADER", header},
                              {"REPORT_CSS", *css},
                              {"REPORT_JS", *glue},
                              {"PLOTLY_JS", *report::FindWebAsset("dist/plotly.min.js")},
                              {"THREE_JS", *report::FindWebAsset("dist/three.min.js")},
                              {"DOCUMENT_JSON", data}});
}

void WriteHtmlReport(const std::string& path, const json& document) {
  WriteFileAtomically(path, RenderHtmlReport(document));
}

// ---------------------------------------------------------------------------------------------
// Builders.

const char* ToString(ReportStatus status) { return NameOf(status, {"", "ok", "warning", "error"}); }

const char* ToString(CurveRole role) { return NameOf(role, {"", "measured", "initial", "fitted", "before", "after"}); }

const char* ToString(PoleStability stability) { return NameOf(stability, {"stable", "frequency", "damping", "new"}); }

const char* ToString(HeatmapScale scale) { return NameOf(scale, {"diverging", "sequential"}); }

json NewReportDocument(const std::string& title, const std::string& command,
                       const std::vector<std::pair<std::string, std::string>>& meta) {
  json doc = {{"format", kReportFormat}, {"title", title}, {"version", IDENTIFY_VERSION}, {"sections", json::array()}};
  if (!command.empty()) doc["command"] = command;
  json m = json::array();
  for (const auto& [label, value] : meta) m.push_back({{"label", label}, {"value", value}});
  if (!m.empty()) doc["meta"] = m;
  return doc;
}

json TextSection(const std::string& id, const std::string& title, const std::vector<std::string>& paragraphs,
                 const std::string& preformatted) {
  json s = Section("text", id, title);
  s["paragraphs"] = paragraphs;
  if (!preformatted.empty()) s["preformatted"] = preformatted;
  return s;
}

json SummarySection(const std::string& id, const std::string& title, const std::vector<SummaryItem>& items) {
  json s = Section("summary", id, title);
  s["items"] = json::array();
  for (const auto& item : items) {
    json j = {{"label", item.label}, {"value", item.value.is_number() ? Round(item.value.get<double>()) : item.value}};
    if (!item.unit.empty()) j["unit"] = item.unit;
    if (item.status != ReportStatus::kNone) j["status"] = ToString(item.status);
    if (!item.note.empty()) j["note"] = item.note;
    s["items"].push_back(j);
  }
  return s;
}

json TableSection(const std::string& id, const std::string& title, const std::vector<std::string>& columns,
                  const std::vector<std::vector<json>>& rows, int digits) {
  json s = Section("table", id, title);
  s["columns"] = columns;
  s["digits"] = digits;
  s["rows"] = json::array();
  for (const auto& row : rows) {
    json r = json::array();
    for (const auto& cell : row) r.push_back(cell.is_number_float() ? Round(cell.get<double>()) : cell);
    s["rows"].push_back(r);
  }
  return s;
}

json FrfOverlaySection(const std::string& id, const std::string& title, const Eigen::VectorXd& freq_hz,
                       const std::vector<FrfOverlayChannel>& channels, const std::string& unit,
                       std::pair<double, double> band_hz) {
  json s = Section("frf_overlay", id, title);
  s["unit"] = unit;
  s["freq_hz"] = Rounded(freq_hz);
  if (band_hz.second > band_hz.first) s["band_hz"] = {Round(band_hz.first), Round(band_hz.second)};
  s["channels"] = json::array();
  for (const auto& ch : channels) {
    json c = {{"name", ch.name}, {"curves", json::array()}};
    if (!ch.description.empty()) c["description"] = ch.description;
    if (ch.coherence.size() > 0) c["coherence"] = Rounded(ch.coherence);
    for (const auto& curve : ch.curves) {
      json k = {{"label", curve.label}, {"role", ToString(curve.role)}};
      if (curve.freq_hz.size() > 0) k["freq_hz"] = Rounded(curve.freq_hz);
      k["re"] = Rounded(Eigen::VectorXd(curve.values.real()));
      k["im"] = Rounded(Eigen::VectorXd(curve.values.imag()));
      c["curves"].push_back(k);
    }
    s["channels"].push_back(c);
  }
  return s;
}

json StabilisationSection(const std::string& id, const std::string& title, const std::vector<StabilisationPoint>& poles,
                          const std::vector<SelectedPole>& selected, const Eigen::VectorXd& cmif_freq_hz,
                          const std::vector<Eigen::VectorXd>& cmif_curves) {
  json s = Section("stabilisation", id, title);
  json order = json::array(), f = json::array(), zeta = json::array(), cls = json::array();
  for (const auto& p : poles) {
    order.push_back(p.order);
    f.push_back(Round(p.f_hz));
    zeta.push_back(Round(p.zeta));
    cls.push_back(ToString(p.stability));
  }
  s["poles"] = {{"order", order}, {"f_hz", f}, {"zeta", zeta}, {"class", cls}};
  s["selected"] = json::array();
  for (size_t i = 0; i < selected.size(); ++i) {
    s["selected"].push_back({{"f_hz", Round(selected[i].f_hz)},
                             {"zeta", Round(selected[i].zeta)},
                             {"label", selected[i].label.empty() ? std::to_string(i + 1) : selected[i].label}});
  }
  if (!cmif_curves.empty()) {
    json curves = json::array();
    for (size_t k = 0; k < cmif_curves.size(); ++k) {
      curves.push_back({{"label", fmt::format("CMIF {}", k + 1)}, {"values", Rounded(cmif_curves[k])}});
    }
    s["cmif"] = {{"freq_hz", Rounded(cmif_freq_hz)}, {"curves", curves}};
  }
  return s;
}

json ParametersSection(const std::string& id, const std::string& title, const std::vector<ParameterRow>& parameters,
                       const std::string& interval_label) {
  json s = Section("parameters", id, title);
  s["interval_label"] = interval_label;
  s["parameters"] = json::array();
  for (const auto& p : parameters) {
    json j = {{"name", p.name},
              {"value", Round(p.value)},
              {"unit", p.unit},
              {"identifiable", p.identifiable},
              {"fixed", p.fixed}};
    if (p.lo) j["lo"] = Round(*p.lo);
    if (p.hi) j["hi"] = Round(*p.hi);
    if (p.start) j["start"] = Round(*p.start);
    if (p.lower) j["lower"] = Round(*p.lower);
    if (p.upper) j["upper"] = Round(*p.upper);
    if (!p.note.empty()) j["note"] = p.note;
    s["parameters"].push_back(j);
  }
  return s;
}

json HeatmapSection(const std::string& id, const std::string& title, const std::vector<std::string>& rows,
                    const std::vector<std::string>& columns, const Eigen::MatrixXd& values, HeatmapScale scale,
                    bool annotate) {
  assert(values.rows() == static_cast<Eigen::Index>(rows.size()));
  assert(values.cols() == static_cast<Eigen::Index>(columns.size()));
  json s = Section("heatmap", id, title);
  s["rows"] = rows;
  s["columns"] = columns;
  s["scale"] = ToString(scale);
  s["annotate"] = annotate;
  s["values"] = json::array();
  for (Eigen::Index i = 0; i < values.rows(); ++i)
    s["values"].push_back(Rounded(Eigen::VectorXd(values.row(i).transpose())));
  if (scale == HeatmapScale::kDiverging) {
    double m = 0.0;
    for (Eigen::Index i = 0; i < values.size(); ++i) {
      if (std::isfinite(values.data()[i])) m = std::max(m, std::abs(values.data()[i]));
    }
    if (m <= 1.0) {  // a correlation matrix: the full scale -1 .. 1
      s["zmin"] = -1.0;
      s["zmax"] = 1.0;
    }
  }
  return s;
}

json BarsSection(const std::string& id, const std::string& title, const std::vector<std::string>& labels,
                 const std::vector<BarSeries>& series, const std::string& value_title, int highlight, bool horizontal) {
  json s = Section("bars", id, title);
  s["labels"] = labels;
  s["value_title"] = value_title;
  s["orientation"] = horizontal ? "horizontal" : "vertical";
  if (highlight >= 0) s["highlight"] = highlight;
  s["series"] = json::array();
  for (const auto& ser : series) {
    assert(ser.values.size() == labels.size());
    json j = {{"name", ser.name}, {"values", Rounded(ser.values)}};
    if (!ser.errors.empty()) j["errors"] = Rounded(ser.errors);
    s["series"].push_back(j);
  }
  return s;
}

json ModalComparisonSection(const std::string& id, const std::string& title,
                            const std::vector<ModeComparisonRow>& modes, const std::string& measured_label,
                            const std::string& model_label) {
  json s = Section("modal_comparison", id, title);
  s["measured_label"] = measured_label;
  s["model_label"] = model_label;
  s["modes"] = json::array();
  for (const auto& m : modes) {
    json j = {{"label", m.label}};
    if (m.f_measured_hz && m.zeta_measured)
      j["measured"] = {{"f_hz", Round(*m.f_measured_hz)}, {"zeta", Round(*m.zeta_measured)}};
    if (m.f_model_hz && m.zeta_model) j["model"] = {{"f_hz", Round(*m.f_model_hz)}, {"zeta", Round(*m.zeta_model)}};
    if (m.mac) j["mac"] = Round(*m.mac);
    if (!m.direction.empty()) j["direction"] = m.direction;
    s["modes"].push_back(j);
  }
  return s;
}

std::vector<ModeComparisonRow> ModelModeRows(const ModalSolution& solution) {
  std::vector<ModeComparisonRow> rows;
  const auto table = ModalTable(solution);
  for (size_t i = 0; i < table.size(); ++i) {
    ModeComparisonRow r;
    r.label = std::to_string(i + 1);
    r.f_model_hz = table[i].f_hz;
    r.zeta_model = table[i].zeta;
    r.direction = table[i].overdamped ? "overdamped" : std::string(1, table[i].dominant_direction);
    rows.push_back(r);
  }
  return rows;
}

namespace {

json Vector3Json(const Eigen::Vector3d& v) { return {Round(v.x()), Round(v.y()), Round(v.z())}; }

// A point of the drawing, named with the joints that pivot at it: "J (zeta, gamma)" for a named
// point, "beta, gamma" for a pivot of two joints.
json ChainPointJson(const ChainPoint& p) {
  std::string name = p.name;
  if (!p.joints.empty()) {
    std::string list;
    for (const auto& j : p.joints) list += (list.empty() ? "" : ", ") + j;
    name += p.kind == ChainPointKind::kPoint ? " (" + list + ")" : ", " + list;
  }
  json j = {{"name", name}, {"xyz", Vector3Json(p.xyz)}, {"kind", ToString(p.kind)}, {"label", p.label}};
  if (p.body >= 0) j["body"] = p.body;
  if (p.measurement) j["measurement"] = true;
  if (p.grounded) j["grounded"] = true;
  return j;
}

json GeometryJson(const ChainModel& model, const ChainGeometry& geometry) {
  json points = json::array();
  for (const auto& p : geometry.points) points.push_back(ChainPointJson(p));
  json lines = json::array();
  for (const auto& l : geometry.segments) lines.push_back({{"from", l.from}, {"to", l.to}, {"body", l.body}});
  json bodies = json::array();
  for (const auto& b : model.bodies) bodies.push_back(b.name);
  return {{"points", points}, {"lines", lines}, {"bodies", bodies}, {"up", Vector3Json(geometry.up)}};
}

// The mode's entry: "Mode <number>" (counted among the modes shown), its deflections, and where
// it moves P.
json ModeShapeJson(const ModeDeflection& shape, int number) {
  const ModeSummary& row = shape.mode;
  json re = json::array(), im = json::array();
  for (const auto& w : shape.displacement) {
    re.push_back(Vector3Json(w.real()));
    im.push_back(Vector3Json(w.imag()));
  }
  std::string note;
  if (row.overdamped) {
    note = "overdamped (real pole)";
  } else {
    const int a = row.dominant_direction - 'x';
    note = fmt::format("moves P mostly along {} ({:.0f} %)", row.dominant_direction,
                       100.0 * row.direction_share[std::clamp(a, 0, 2)]);
  }
  return {{"label", fmt::format("Mode {}", number)},
          {"f_hz", Round(row.f_hz)},
          {"zeta", Round(row.zeta)},
          {"note", note},
          {"re", re},
          {"im", im}};
}

}  // namespace

json ModeShapeSection(const ChainModel& model, const ModalSolution& solution, const ModeShapeOptions& options,
                      const std::string& id, const std::string& title) {
  const ChainGeometry geometry = KinematicChainGeometry(model);
  json s = Section("mode_shapes", id, title);
  s["geometry"] = GeometryJson(model, geometry);
  s["scale"] = Round(options.display_fraction * geometry.size);
  s["description"] =
      "The kinematic chain as lines from the ground through each body (COG to joints and named points), "
      "one mode at a time. Colours: the bodies.";
  json modes = json::array();
  for (const ModeDeflection& shape :
       ModeDeflections(solution, geometry, options.max_modes, options.include_overdamped)) {
    modes.push_back(ModeShapeJson(shape, static_cast<int>(modes.size()) + 1));
  }
  s["modes"] = modes;
  return s;
}

}  // namespace identify
