#include "identify/simulate/force_history.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

#include "identify/model/parameters.hpp"

namespace identify {
namespace {

// A sample's time may differ from t_0 + k dt by this share of dt (the rounding of times written
// with a few digits), no more: the response is computed on a uniform grid.
constexpr double kSamplingTolerance = 1e-6;

std::string_view TrimView(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> SplitCommas(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  for (size_t i = 0; i <= line.size(); ++i)
    if (i == line.size() || line[i] == ',') {
      out.push_back(TrimView(line.substr(start, i - start)));
      start = i + 1;
    }
  return out;
}

std::optional<double> ToNumber(std::string_view s) {
  double v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || s.empty() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// The columns the header row names: time_s first, then one or more of F_x, F_y, F_z.
struct ForceColumns {
  std::vector<int> component;      // file column -> force component (-1: time)
  std::vector<std::string> names;  // of the force columns, in file order
};

// The header row 'time_s,F_x,F_y,F_z'; nullopt after an error.
std::optional<ForceColumns> ReadHeaderRow(const std::vector<std::string_view>& fields, std::string_view line,
                                          int line_no, const std::string& file, Diagnostics* d) {
  if (fields[0] != "time_s") {
    d->Error(file, line_no, "",
             "expected the header row 'time_s,F_x,F_y,F_z' (time_s first, then one or more "
             "of F_x, F_y, F_z), found \"" +
                 std::string(line.substr(0, 80)) + "\"");
    return std::nullopt;
  }
  ForceColumns columns;
  columns.component.push_back(-1);
  for (size_t c = 1; c < fields.size(); ++c) {
    const int comp = fields[c] == "F_x" ? 0 : fields[c] == "F_y" ? 1 : fields[c] == "F_z" ? 2 : -2;
    if (comp < 0) {
      d->Error(file, line_no, std::string(fields[c]), "unknown column; expected F_x, F_y or F_z");
      return std::nullopt;
    }
    for (int prev : columns.component)
      if (prev == comp) {
        d->Error(file, line_no, std::string(fields[c]), "column appears twice");
        return std::nullopt;
      }
    columns.component.push_back(comp);
    columns.names.emplace_back(fields[c]);
  }
  if (columns.component.size() < 2) {
    d->Error(file, line_no, "", "expected at least one force column (F_x, F_y, F_z) after time_s");
    return std::nullopt;
  }
  return columns;
}

// What a sample row does to the reading: a bad field is reported and the row left out; a time
// that breaks the uniform sampling ends the reading.
enum class SampleRow { kRead, kLeftOut, kStop };

// One sample row: its time and force appended to `times` and `rows`.
SampleRow ReadSampleRow(const std::vector<std::string_view>& fields, const ForceColumns& columns, int line_no,
                        const std::string& file, Diagnostics* d, std::vector<double>* times,
                        std::vector<Eigen::Vector3d>* rows) {
  if (fields.size() != columns.component.size()) {
    d->Error(file, line_no, "",
             fmt::format("expected {} fields as in the header row, found {}", columns.component.size(), fields.size()));
    return SampleRow::kLeftOut;
  }
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  double t = 0;
  bool ok = true;
  for (size_t c = 0; c < fields.size(); ++c) {
    const auto v = ToNumber(fields[c]);
    const std::string col = c == 0 ? "time_s" : columns.names[c - 1];
    if (!v) {
      d->Error(file, line_no, col, "value \"" + std::string(fields[c]) + "\" is not a number");
      ok = false;
      continue;
    }
    if (c == 0)
      t = *v;
    else
      f[columns.component[c]] = *v;
  }
  if (!ok) return SampleRow::kLeftOut;
  if (times->size() == 1 && !(t > (*times)[0])) {
    d->Error(file, line_no, "time_s", fmt::format("value {} is not after the first sample's {}", t, (*times)[0]));
    return SampleRow::kStop;
  }
  if (times->size() >= 2) {
    const double dt = (*times)[1] - (*times)[0];
    const double expected = (*times)[0] + static_cast<double>(times->size()) * dt;
    if (std::abs(t - expected) > kSamplingTolerance * dt) {
      d->Error(
          file, line_no, "time_s",
          fmt::format("value {} breaks the uniform sampling: expected {} (t_0 + k dt, dt = {} s)", t, expected, dt));
      return SampleRow::kStop;
    }
  }
  times->push_back(t);
  rows->push_back(f);
  return SampleRow::kRead;
}

}  // namespace

std::optional<ForceHistory> ParseForceHistory(std::string_view text, const std::string& file, Diagnostics* d) {
  const int errors_before = d->num_errors();
  std::optional<ForceColumns> columns;
  std::vector<double> times;
  std::vector<Eigen::Vector3d> rows;
  int line_no = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    const size_t end = std::min(text.find('\n', pos), text.size());
    const std::string_view line = TrimView(text.substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    if (line.empty() || line.front() == '#') continue;
    const auto fields = SplitCommas(line);
    if (!columns) {
      columns = ReadHeaderRow(fields, line, line_no, file, d);
      if (!columns) return std::nullopt;
    } else if (ReadSampleRow(fields, *columns, line_no, file, d, &times, &rows) == SampleRow::kStop) {
      return std::nullopt;
    }
  }
  if (d->num_errors() > errors_before) return std::nullopt;
  if (!columns) {
    d->Error(file, 0, "", "no header row 'time_s,F_x,F_y,F_z' found");
    return std::nullopt;
  }
  if (times.size() < 2) {
    d->Error(file, 0, "", "expected at least two samples");
    return std::nullopt;
  }
  ForceHistory h;
  h.t0 = times[0];
  h.dt = times[1] - times[0];
  h.force.resize(static_cast<Eigen::Index>(rows.size()), 3);
  for (size_t k = 0; k < rows.size(); ++k) h.force.row(static_cast<Eigen::Index>(k)) = rows[k].transpose();
  return h;
}

std::string FormatResponseHistory(const ChainModel& model, const StateSpaceModel& ss, const ForceHistory& force,
                                  const Eigen::MatrixXd& y) {
  std::string s = "# format: response-history/1\n";
  s += "# model: " + model.name + "\n# model_file: " + model.source_file + "\n";
  for (const auto& p : ListParameters(model))
    s += fmt::format("# parameter: {} = {:.10g} {}\n", p.name, p.spec.start, p.unit);
  const NamedPoint& P = model.point(model.measurement_point);
  s += fmt::format("# point: {} ({:.6g}, {:.6g}, {:.6g}) m\n", P.name, P.position.x(), P.position.y(), P.position.z());
  s += "# frame: machine frame of the model; the model's own motion (no sensor rotation, no window)\n";
  s += fmt::format(
      "# method: exact first-order-hold discretisation of the state-space model ({} states{}), force "
      "linear between samples, at rest at the first sample; dt = {:.10g} s\n",
      ss.num_states(), ss.exact() ? "" : ", hysteretic joints as Maxwell ladders", force.dt);
  s += "# units: time_s s, u_* m, v_* m/s, a_* m/s^2\n";
  s += "time_s";
  for (const auto& n : ss.output_names) s += "," + n;
  s += "\n";
  for (Eigen::Index k = 0; k < y.rows(); ++k) {
    s += fmt::format("{:.10g}", force.t0 + static_cast<double>(k) * force.dt);
    for (Eigen::Index c = 0; c < y.cols(); ++c) s += fmt::format(",{:.9e}", y(k, c));
    s += "\n";
  }
  return s;
}

}  // namespace identify
