#include "identify/measurement/frf_csv.hpp"

#include <fmt/format.h>

#include <array>
#include <cassert>
#include <cctype>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "common/text_numbers.hpp"
#include "identify/common/atomic_file.hpp"

namespace identify {

const char* const kPointLayoutHeaderRow =
    "freq_hz,Hxx_re,Hxx_im,Hyx_re,Hyx_im,Hzx_re,Hzx_im,Hxy_re,Hxy_im,Hyy_re,Hyy_im,Hzy_re,Hzy_im,"
    "coh_xx,coh_yx,coh_zx,coh_xy,coh_yy,coh_zy";

namespace {

using measurement_detail::NumberStatus;
using measurement_detail::ParseDouble;
using measurement_detail::ParseInt;
using measurement_detail::Quoted;
using measurement_detail::ShortestText;
using measurement_detail::Trim;

constexpr int kMaxErrors = 25;  // then stop: one bad file should not flood the terminal

const std::array<const char*, 6> kPointChannels = {"Hxx", "Hyx", "Hzx", "Hxy", "Hyy", "Hzy"};
const std::array<const char*, 10> kPointRequiredKeys = {
    "format",   "machine", "point", "quantity", "units", "excitation_directions", "response_directions",
    "averages", "window",  "source"};
const std::array<const char*, 4> kGeneralRequiredKeys = {"format", "quantity", "units", "source"};

bool IsChannelName(std::string_view name) {
  if (name.empty()) return false;
  for (char c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  return true;
}

bool IsDirection(char c) { return c == 'x' || c == 'y' || c == 'z'; }

// Hyx: response y, excitation x (FORMATS.md: first letter response, second excitation).
void SetDirectionsFromName(FrfChannel* ch) {
  if (ch->name.size() == 3 && ch->name[0] == 'H' && IsDirection(ch->name[1]) && IsDirection(ch->name[2])) {
    ch->response = ch->name[1];
    ch->excitation = ch->name[2];
  }
}

struct Column {
  enum Kind { kFrequency, kReal, kImag, kCoherence } kind = kFrequency;
  int channel = -1;
  std::string name;  // the column's header text, for messages
};

struct Line {
  std::string_view text;
  int number = 0;  // 1-based
};

std::vector<Line> SplitLines(std::string_view text, bool* ends_with_newline) {
  std::vector<Line> lines;
  size_t start = 0;
  int number = 1;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view l = text.substr(start, end - start);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    lines.push_back({l, number++});
    start = end + 1;
  }
  *ends_with_newline = text.empty() || text.back() == '\n';
  return lines;
}

class CsvParser {
 public:
  CsvParser(std::string_view text, std::string file, Diagnostics* diagnostics)
      : text_(text), file_(std::move(file)), diagnostics_(diagnostics) {}

  std::optional<FrfData> Parse();

 private:
  bool Error(int line, const std::string& field, const std::string& message) {
    if (errors_ < kMaxErrors) diagnostics_->Error(file_, line, field, message);
    if (++errors_ == kMaxErrors) diagnostics_->Note(file_, line, "", "too many errors; reading stopped");
    return errors_ < kMaxErrors;
  }
  // Error() that returns false, for `ok = Fail(...)`.
  bool Fail(int line, const std::string& field, const std::string& message) {
    Error(line, field, message);
    return false;
  }
  size_t ReadHeaderKeys(const std::vector<Line>& lines);
  bool ParseColumnRow(const Line& row);
  bool AddCoherenceColumn(const Line& row, const std::string& name);
  bool AddChannelColumns(const Line& row, const std::vector<std::string>& names, bool in_coherence,
                         std::set<std::string>* seen_channels, size_t* i);
  void CheckHeader(int row_line);
  void DescribeChannels();
  void ReadDataRows(const std::vector<Line>& lines, size_t first, int row_line, bool ends_with_newline);
  bool ParseDataRow(const Line& line, bool cut);
  bool CheckLineCount(int last_line, int row_line);
  std::optional<FrfData> TakeData(int row_line);

  std::string_view text_;
  std::string file_;
  Diagnostics* diagnostics_;
  int errors_ = 0;
  FrfData data_;
  std::vector<Column> columns_;
  // Values as read, per channel (re/im interleaved into complex later) and per line.
  std::vector<double> freq_;
  std::vector<std::vector<std::complex<double>>> values_;
  std::vector<std::vector<double>> coherence_;
  std::vector<bool> has_coherence_;
  double last_freq_ = -1.0;
  int last_freq_line_ = 0;
  int zero_lines_skipped_ = 0;
  std::map<std::string, int> key_lines_;  // line of each header key's first appearance
};

// The names of the column row, split at commas and trimmed.
std::vector<std::string> SplitColumnNames(std::string_view text) {
  std::vector<std::string> names;
  size_t start = 0;
  while (true) {
    const size_t comma = text.find(',', start);
    names.emplace_back(
        Trim(text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return names;
}

// The column row: freq_hz, then the <name>_re,<name>_im pairs, then the coh_<name> columns.
bool CsvParser::ParseColumnRow(const Line& row) {
  const std::string_view text = Trim(row.text);
  data_.point_layout = text == kPointLayoutHeaderRow;
  const std::vector<std::string> names = SplitColumnNames(text);
  if (names.front() != "freq_hz") {
    Error(row.number, names.front(),
          fmt::format("the column header row must start with 'freq_hz', found {}", Quoted(names.front())));
    return false;
  }
  columns_.push_back({Column::kFrequency, -1, "freq_hz"});
  std::set<std::string> seen_channels;
  bool in_coherence = false;
  bool ok = true;
  for (size_t i = 1; i < names.size(); ++i) {
    if (names[i].rfind("coh_", 0) == 0) {
      in_coherence = true;
      ok = AddCoherenceColumn(row, names[i]) && ok;
    } else {
      ok = AddChannelColumns(row, names, in_coherence, &seen_channels, &i) && ok;
    }
  }
  if (ok && data_.channels.empty())
    ok = Fail(row.number, "", "the column header row names no channel (expected freq_hz,<name>_re,<name>_im,...)");
  values_.resize(data_.channels.size());
  coherence_.resize(data_.channels.size());
  return ok;
}

// coh_<name>: the coherence of a channel named before it (point layout: coh_ab of Hab).
bool CsvParser::AddCoherenceColumn(const Line& row, const std::string& n) {
  std::string channel = n.substr(4);
  if (data_.point_layout) channel = "H" + channel;
  const int c = data_.FindChannel(channel);
  if (c < 0) {
    return Fail(row.number, n,
                fmt::format("coherence column {} names no channel of this file (expected coh_<name> for a channel with "
                            "<name>_re,<name>_im columns)",
                            Quoted(n)));
  }
  if (has_coherence_[static_cast<size_t>(c)])
    return Fail(row.number, n, fmt::format("coherence column {} appears twice", Quoted(n)));
  has_coherence_[static_cast<size_t>(c)] = true;
  columns_.push_back({Column::kCoherence, c, n});
  return true;
}

// names[*i] = <name>_re and names[*i + 1] = <name>_im: a new channel. *i is left on the last
// column the pair takes. False after a finding (a misplaced or misnamed pair may still be read).
bool CsvParser::AddChannelColumns(const Line& row, const std::vector<std::string>& names, bool in_coherence,
                                  std::set<std::string>* seen_channels, size_t* i) {
  const std::string& n = names[*i];
  if (!(n.size() > 3 && n.compare(n.size() - 3, 3, "_re") == 0)) {
    return Fail(row.number, n,
                fmt::format("column {} is not <name>_re, <name>_im or coh_<name> (each channel is a pair "
                            "<name>_re,<name>_im)",
                            Quoted(n)));
  }
  bool ok = true;
  const std::string channel = n.substr(0, n.size() - 3);
  if (in_coherence)
    ok = Fail(row.number, n,
              fmt::format("column {}: every <name>_re,<name>_im pair must come before the coh_ columns", Quoted(n)));
  if (!IsChannelName(channel))
    ok = Fail(row.number, n, fmt::format("channel name {} must be letters, digits and underscores", Quoted(channel)));
  if (*i + 1 >= names.size() || names[*i + 1] != channel + "_im")
    return Fail(row.number, n, fmt::format("column {} must be followed by {}", Quoted(n), Quoted(channel + "_im")));
  ++*i;
  if (!seen_channels->insert(channel).second)
    return Fail(row.number, n, fmt::format("channel {} appears twice", Quoted(channel)));
  FrfChannel ch;
  ch.name = channel;
  SetDirectionsFromName(&ch);
  data_.channels.push_back(std::move(ch));
  has_coherence_.push_back(false);
  const int c = data_.num_channels() - 1;
  columns_.push_back({Column::kReal, c, n});
  columns_.push_back({Column::kImag, c, names[*i]});
  return ok;
}

void CsvParser::CheckHeader(int row_line) {
  auto has = [&](const char* key) {
    for (const auto& [k, v] : data_.header)
      if (k == key) return true;
    return false;
  };
  const auto required = data_.point_layout
                            ? std::vector<const char*>(kPointRequiredKeys.begin(), kPointRequiredKeys.end())
                            : std::vector<const char*>(kGeneralRequiredKeys.begin(), kGeneralRequiredKeys.end());
  const char* layout = data_.point_layout ? "the point layout" : "the general layout";
  for (const char* key : required)
    if (!has(key))
      Error(row_line, key, fmt::format("missing required header key '# {}: ...' ({} of frf-csv/1)", key, layout));

  auto line_of = [&](const std::string& key) {
    const auto it = key_lines_.find(key);
    return it == key_lines_.end() ? row_line : it->second;
  };

  if (has("format") && data_.HeaderValue("format") != "frf-csv/1")
    Error(line_of("format"), "format",
          fmt::format("format {} is not supported (expected frf-csv/1)", Quoted(data_.HeaderValue("format"))));
  if (has("quantity")) {
    const std::string q = data_.HeaderValue("quantity");
    const auto quantity = QuantityFromString(q);
    if (!quantity) {
      Error(line_of("quantity"), "quantity",
            fmt::format("quantity {} is not receptance, mobility or accelerance", Quoted(q)));
    } else if (data_.point_layout && *quantity != FrfQuantity::kReceptance) {
      Error(line_of("quantity"), "quantity",
            fmt::format("quantity {}: the point layout holds receptance (m/N)", Quoted(q)));
    } else {
      data_.quantity = *quantity;
    }
  }
  if (has("units")) {
    data_.units = data_.HeaderValue("units");
    const std::string q = data_.HeaderValue("quantity");
    const auto quantity = QuantityFromString(q);
    if (data_.point_layout && data_.units != "m/N") {
      Error(line_of("units"), "units",
            fmt::format("units {}: the point layout holds receptance in m/N", Quoted(data_.units)));
    } else if (quantity && !UnitsMatchQuantity(*quantity, data_.units)) {
      Error(line_of("units"), "units",
            fmt::format("units {} are not those of {} (expected {})", Quoted(data_.units), q, SiUnits(*quantity)));
    }
  }
  if (data_.point_layout) {
    if (has("excitation_directions") && data_.HeaderValue("excitation_directions") != "x y")
      Error(line_of("excitation_directions"), "excitation_directions",
            fmt::format("excitation_directions {}: the point layout's columns are forces along x y",
                        Quoted(data_.HeaderValue("excitation_directions"))));
    if (has("response_directions") && data_.HeaderValue("response_directions") != "x y z")
      Error(line_of("response_directions"), "response_directions",
            fmt::format("response_directions {}: the point layout's columns are responses along x y z",
                        Quoted(data_.HeaderValue("response_directions"))));
    long long averages = 0;
    if (has("averages") && (!ParseInt(data_.HeaderValue("averages"), &averages) || averages < 1))
      Error(line_of("averages"), "averages",
            fmt::format("averages {} is not a positive integer", Quoted(data_.HeaderValue("averages"))));
  }
}

bool CsvParser::ParseDataRow(const Line& line, bool cut) {
  const std::string_view text = line.text;
  // Split on commas; count first so that a wrong column count is one message, not many.
  size_t count = 1;
  for (char c : text) count += c == ',';
  if (count != columns_.size()) {
    return Error(line.number, "",
                 fmt::format("expected {} comma-separated fields (as in the column header row), found {}{}",
                             columns_.size(), count, cut ? " (the file ends inside this line: truncated file?)" : ""));
  }
  std::vector<double> row(columns_.size());
  bool ok = true;
  size_t start = 0;
  for (size_t i = 0; i < columns_.size(); ++i) {
    size_t comma = text.find(',', start);
    if (comma == std::string_view::npos) comma = text.size();
    const std::string_view field = Trim(text.substr(start, comma - start));
    start = comma + 1;
    const std::string& name = columns_[i].name;
    if (field.empty()) {
      ok = Fail(line.number, name, "empty field (expected a number)");
      continue;
    }
    switch (ParseDouble(field, &row[i])) {
      case NumberStatus::kOk: break;
      case NumberStatus::kNotANumber:
        ok = Fail(line.number, name, fmt::format("{} is not a number", Quoted(field)));
        continue;
      case NumberStatus::kNotFinite:
        ok = Fail(line.number, name,
                  fmt::format("{} is not a finite number (NaN and Inf are not allowed)", Quoted(field)));
        continue;
    }
    if (columns_[i].kind == Column::kCoherence && (row[i] < 0.0 || row[i] > 1.0 + 1e-9)) {
      ok = Fail(line.number, name, fmt::format("coherence {} is outside 0 to 1", Quoted(field)));
    }
  }
  if (!ok) return errors_ < kMaxErrors;
  const double f = row[0];
  if (f == 0.0 && !data_.point_layout && freq_.empty() && zero_lines_skipped_ == 0) {
    diagnostics_->Note(file_, line.number, "freq_hz", "the 0 Hz line carries no dynamic information and is skipped");
    ++zero_lines_skipped_;
    last_freq_ = 0.0;
    last_freq_line_ = line.number;
    return true;
  }
  if (f <= 0.0) {
    return Error(line.number, "freq_hz",
                 fmt::format("frequency {} Hz must be greater than 0{}", ShortestText(f),
                             data_.point_layout ? " (the point layout stores no 0 Hz line)" : ""));
  }
  if (last_freq_line_ > 0 && f <= last_freq_) {
    return Error(line.number, "freq_hz",
                 fmt::format("frequency {} Hz {} the previous line's ({} Hz, line {}): frequencies must be strictly "
                             "increasing",
                             ShortestText(f), f == last_freq_ ? "duplicates" : "is below", ShortestText(last_freq_),
                             last_freq_line_));
  }
  last_freq_ = f;
  last_freq_line_ = line.number;
  freq_.push_back(f);
  for (size_t i = 1; i < columns_.size(); ++i) {
    const auto c = static_cast<size_t>(columns_[i].channel);
    switch (columns_[i].kind) {
      case Column::kReal: values_[c].emplace_back(row[i], 0.0); break;
      case Column::kImag: values_[c].back().imag(row[i]); break;
      case Column::kCoherence: coherence_[c].push_back(row[i]); break;
      case Column::kFrequency: break;
    }
  }
  return true;
}

// The '# key: value' lines before the column row (blank lines and free comments skipped); the
// index of the first other line.
size_t CsvParser::ReadHeaderKeys(const std::vector<Line>& lines) {
  size_t i = 0;
  std::set<std::string> keys;
  for (; i < lines.size(); ++i) {
    const std::string_view l = lines[i].text;
    if (Trim(l).empty()) continue;
    if (l.front() != '#') break;
    std::string_view body = l.substr(1);
    if (!body.empty() && body.front() == ' ') body.remove_prefix(1);
    const size_t colon = body.find(": ");
    std::string key, value;
    if (colon != std::string_view::npos) {
      key = std::string(body.substr(0, colon));
      value = std::string(Trim(body.substr(colon + 2)));
    } else if (!body.empty() && body.back() == ':' && body.find(' ') == std::string_view::npos) {
      key = std::string(body.substr(0, body.size() - 1));
    } else {
      continue;  // a free comment: not a key (FORMATS.md: unknown content is ignored)
    }
    if (key.empty() || key.find(' ') != std::string::npos) continue;
    if (!keys.insert(key).second) {
      diagnostics_->Warning(file_, lines[i].number, key, "header key repeated; the first value is used");
    } else {
      key_lines_[key] = lines[i].number;
    }
    data_.header.emplace_back(key, value);
    data_.header_lines.push_back(lines[i].number);
  }
  return i;
}

// Channel descriptions; the point layout is one point, so the DOFs are that point's x, y, z.
void CsvParser::DescribeChannels() {
  for (auto& ch : data_.channels) {
    ch.description = data_.HeaderValue("channel_" + ch.name);
    if (data_.point_layout && ch.response != 0) {
      const std::string point = data_.HeaderValue("point").substr(0, data_.HeaderValue("point").find(' '));
      ch.response_dof = point + ":" + ch.response;
      ch.excitation_dof = point + ":" + ch.excitation;
    }
  }
}

// The data rows from lines[first] on. Trailing blank lines are harmless; a blank line inside the
// data is not.
void CsvParser::ReadDataRows(const std::vector<Line>& lines, size_t first, int row_line, bool ends_with_newline) {
  size_t end = lines.size();
  while (end > first && Trim(lines[end - 1].text).empty()) --end;
  int rows = 0;
  for (size_t i = first; i < end && errors_ < kMaxErrors; ++i) {
    const Line& l = lines[i];
    ++rows;
    if (Trim(l.text).empty()) {
      Error(l.number, "", "empty line inside the data (expected a data row)");
      continue;
    }
    if (l.text.front() == '#') {
      Error(l.number, "", "comment line after the column header row (comments may appear only before it)");
      continue;
    }
    if (!ParseDataRow(l, !ends_with_newline && i + 1 == lines.size())) break;
  }
  if (rows == 0) Error(row_line + 1, "", "no data rows after the column header row: truncated file?");
  if (errors_ == 0 && !ends_with_newline && end == lines.size()) {
    // A last row without its line end is often the sign of a cut file; the row itself parsed.
    diagnostics_->Warning(file_, lines.back().number, "", "the last line has no line end: truncated file?");
  }
}

// The rows read against the header's `lines` key, if any; at least one line other than 0 Hz.
bool CsvParser::CheckLineCount(int last_line, int row_line) {
  long long header_lines = 0;
  const std::string lines_key = data_.HeaderValue("lines");
  if (!lines_key.empty() && ParseInt(lines_key, &header_lines) &&
      header_lines != static_cast<long long>(freq_.size())) {
    return Fail(last_line, "lines",
                fmt::format("the header says {} lines but the file holds {} data rows{}: truncated file?", header_lines,
                            freq_.size(), zero_lines_skipped_ ? " after the 0 Hz line" : ""));
  }
  if (freq_.empty()) return Fail(row_line + 1, "", "no frequency line other than 0 Hz");
  return true;
}

// The values read, per channel, into the result; a channel that is zero on every line is an error.
std::optional<FrfData> CsvParser::TakeData(int row_line) {
  data_.freq_hz = Eigen::Map<const Eigen::VectorXd>(freq_.data(), static_cast<Eigen::Index>(freq_.size()));
  for (size_t c = 0; c < data_.channels.size(); ++c) {
    auto& ch = data_.channels[c];
    ch.values = Eigen::Map<const Eigen::VectorXcd>(values_[c].data(), static_cast<Eigen::Index>(values_[c].size()));
    if (has_coherence_[c])
      ch.coherence =
          Eigen::Map<const Eigen::VectorXd>(coherence_[c].data(), static_cast<Eigen::Index>(coherence_[c].size()));
    if (ch.values.cwiseAbs().maxCoeff() == 0.0) {
      Error(row_line, ch.name + "_re",
            fmt::format("channel '{}' is zero on every line (a dead or unconnected channel?)", ch.name));
    }
  }
  if (errors_ > 0) return std::nullopt;
  return std::move(data_);
}

std::optional<FrfData> CsvParser::Parse() {
  data_.file = file_;
  bool ends_with_newline = true;
  const std::vector<Line> lines = SplitLines(text_, &ends_with_newline);
  size_t i = ReadHeaderKeys(lines);
  if (i >= lines.size()) {
    Error(lines.empty() ? 1 : lines.back().number + 1, "",
          "no column header row (expected freq_hz,<name>_re,<name>_im,... after the '# key: value' lines): empty or "
          "truncated file");
    return std::nullopt;
  }
  const Line& row = lines[i++];
  const bool columns_ok = ParseColumnRow(row);
  CheckHeader(row.number);
  if (!columns_ok) return std::nullopt;
  DescribeChannels();
  ReadDataRows(lines, i, row.number, ends_with_newline);
  if (errors_ > 0) return std::nullopt;
  if (!CheckLineCount(lines.back().number, row.number)) return std::nullopt;
  return TakeData(row.number);
}

bool IsPointChannelSet(const FrfData& data) {
  if (data.num_channels() != 6) return false;
  for (int c = 0; c < 6; ++c) {
    if (data.channels[static_cast<size_t>(c)].name != kPointChannels[static_cast<size_t>(c)]) return false;
    if (data.channels[static_cast<size_t>(c)].coherence.size() != data.num_lines()) return false;
  }
  for (const char* key : kPointRequiredKeys)
    if (data.HeaderValue(key, "\x01") == "\x01") return false;
  return true;
}

}  // namespace

std::optional<FrfData> ParseFrfCsv(std::string_view text, const std::string& file, Diagnostics* diagnostics) {
  CsvParser parser(text, file, diagnostics);
  return parser.Parse();
}

std::optional<FrfData> ReadFrfCsv(const std::filesystem::path& path, Diagnostics* diagnostics) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    diagnostics->Error(path.string(), 0, "", "cannot open the file for reading");
    return std::nullopt;
  }
  std::ostringstream s;
  s << in.rdbuf();
  return ParseFrfCsv(s.str(), path.string(), diagnostics);
}

std::string FormatFrfCsv(const FrfData& data) {
  const bool point = data.point_layout && IsPointChannelSet(data);
  std::string out = "# format: frf-csv/1\n";
  bool has_source = false;
  std::set<std::string> described;
  auto put = [&](const std::string& key, const std::string& value) {
    out += "# ";
    out += key;
    out += ": ";
    out += value;
    out += '\n';
  };
  bool wrote_quantity = false, wrote_units = false;
  for (const auto& [key, value] : data.header) {
    if (key == "format") continue;
    if (key == "quantity") {
      if (!wrote_quantity) put(key, ToString(data.quantity));
      wrote_quantity = true;
      continue;
    }
    if (key == "units") {
      if (!wrote_units) put(key, data.units.empty() ? SiUnits(data.quantity) : data.units);
      wrote_units = true;
      continue;
    }
    if (key.rfind("channel_", 0) == 0) {
      const int c = data.FindChannel(key.substr(8));
      if (c >= 0) {
        if (described.insert(key).second && !data.channels[static_cast<size_t>(c)].description.empty())
          put(key, data.channels[static_cast<size_t>(c)].description);
        continue;
      }
    }
    has_source = has_source || key == "source";
    put(key, value);
  }
  if (!wrote_quantity) put("quantity", ToString(data.quantity));
  if (!wrote_units) put("units", data.units.empty() ? SiUnits(data.quantity) : data.units);
  if (!has_source) put("source", "unknown");
  for (const auto& ch : data.channels)
    if (!ch.description.empty() && !described.count("channel_" + ch.name)) put("channel_" + ch.name, ch.description);

  std::vector<const FrfChannel*> coh;
  if (point) {
    out += kPointLayoutHeaderRow;
    for (const auto& ch : data.channels) coh.push_back(&ch);
  } else {
    out += "freq_hz";
    for (const auto& ch : data.channels) out += "," + ch.name + "_re," + ch.name + "_im";
    for (const auto& ch : data.channels) {
      if (ch.coherence.size() == data.num_lines() && data.num_lines() > 0) {
        out += ",coh_" + ch.name;
        coh.push_back(&ch);
      }
    }
  }
  out += '\n';
  out.reserve(out.size() + static_cast<size_t>(data.num_lines()) * (data.channels.size() * 2 + coh.size() + 1) * 14);
  for (int l = 0; l < data.num_lines(); ++l) {
    out += ShortestText(data.freq_hz[l]);
    for (const auto& ch : data.channels) {
      assert(ch.values.size() == data.num_lines());
      out += ',';
      out += ShortestText(ch.values[l].real());
      out += ',';
      out += ShortestText(ch.values[l].imag());
    }
    for (const FrfChannel* ch : coh) {
      out += ',';
      out += ShortestText(ch->coherence[l]);
    }
    out += '\n';
  }
  return out;
}

void WriteFrfCsv(const std::filesystem::path& path, const FrfData& data) {
  WriteFileAtomically(path, FormatFrfCsv(data));
}

}  // namespace identify
