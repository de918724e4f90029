#include "identify/measurement/uff58.hpp"

#include <fmt/format.h>

#include <array>
#include <bit>
#include <cassert>
#include <cctype>
#include <cstring>
#include <map>
#include <set>

#include "common/text_numbers.hpp"
#include "identify/common/atomic_file.hpp"

namespace identify {
namespace {

using measurement_detail::NumberStatus;
using measurement_detail::ParseDouble;
using measurement_detail::ParseInt;
using measurement_detail::Quoted;
using measurement_detail::ShortestScientific;
using measurement_detail::ShortestText;
using measurement_detail::Trim;

constexpr int kHeaderRecords = 11;  // records 1..11 before the data (record 12)
// More points than any measurement has: a larger count is a misread record 7, not a size to allocate.
constexpr long long kMaxPoints = 100'000'000;

// ---------------------------------------------------------------------------------------------
// Text helpers

/// Bytes of a header record as UTF-8: kept if they already are valid UTF-8, else read as
/// ISO-8859-1 (what measurement systems write, e.g. 0xB2 for '²').
bool IsValidUtf8(std::string_view s) {
  for (size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const int extra = c < 0x80 ? 0 : (c >> 5) == 0x6 ? 1 : (c >> 4) == 0xE ? 2 : (c >> 3) == 0x1E ? 3 : -1;
    if (extra < 0 || i + static_cast<size_t>(extra) >= s.size() + (extra == 0 ? 1 : 0)) return false;
    for (int k = 1; k <= extra; ++k)
      if ((static_cast<unsigned char>(s[i + static_cast<size_t>(k)]) >> 6) != 0x2) return false;
    i += static_cast<size_t>(extra) + 1;
  }
  return true;
}

std::string ToUtf8(std::string_view s) {
  if (IsValidUtf8(s)) return std::string(s);
  std::string out;
  for (unsigned char c : s) {
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else {
      out += static_cast<char>(0xC0 | (c >> 6));
      out += static_cast<char>(0x80 | (c & 0x3F));
    }
  }
  return out;
}

/// UTF-8 text for a header record: Latin-1 where possible, '?' otherwise, at most `width` bytes.
std::string ToLatin1(std::string_view s, size_t width) {
  std::string out;
  for (size_t i = 0; i < s.size() && out.size() < width; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      out += (c == '\n' || c == '\r' || c == '\t') ? ' ' : static_cast<char>(c);
    } else if ((c >> 5) == 0x6 && i + 1 < s.size()) {
      const unsigned cp = ((c & 0x1Fu) << 6) | (static_cast<unsigned char>(s[i + 1]) & 0x3Fu);
      out += cp < 0x100 ? static_cast<char>(cp) : '?';
      ++i;
    } else {
      out += '?';
      while (i + 1 < s.size() && (static_cast<unsigned char>(s[i + 1]) >> 6) == 0x2) ++i;
    }
  }
  return out;
}

std::vector<std::string_view> Tokens(std::string_view s) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t' && s[j] != '\r') ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

std::string_view Columns(std::string_view line, size_t start, size_t width) {
  if (start >= line.size()) return {};
  return line.substr(start, width);
}

bool IntAt(std::string_view line, size_t start, size_t width, long long* v) {
  return ParseInt(Trim(Columns(line, start, width)), v);
}

// Lower case, no spaces, '²' (UTF-8 or ISO-8859-1) as ^2.
std::string NormalisedUnits(std::string_view s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c == ' ' || c == '\t') continue;
    if (c == 0xC2 && i + 1 < s.size() && static_cast<unsigned char>(s[i + 1]) == 0xB2) {
      out += "^2";
      ++i;
    } else if (c == 0xB2) {
      out += "^2";
    } else {
      out += static_cast<char>(std::tolower(c));
    }
  }
  return out;
}

const char* DirectionCode(int dir) {
  switch (dir) {
    case 1: return "+X";
    case 2: return "+Y";
    case 3: return "+Z";
    case 4: return "+RX";
    case 5: return "+RY";
    case 6: return "+RZ";
    case -1: return "-X";
    case -2: return "-Y";
    case -3: return "-Z";
    case -4: return "-RX";
    case -5: return "-RY";
    case -6: return "-RZ";
    default: return "S";  // scalar
  }
}

// A node number in a channel name: digits, "m" for minus (a name is letters, digits and
// underscores: node -1 as "H-1y_1x" would be a name frf-csv/1 cannot read back).
std::string NodeForName(long long node) {
  const std::string digits = std::to_string(node);
  return node < 0 ? "m" + digits.substr(1) : digits;
}

std::string DirectionForName(int dir) {
  static const std::array<const char*, 7> pos = {"s", "x", "y", "z", "rx", "ry", "rz"};
  if (dir >= 0 && dir <= 6) return pos[static_cast<size_t>(dir)];
  if (dir < 0 && dir >= -6) return std::string("n") + pos[static_cast<size_t>(-dir)];
  return "s";
}

char DirectionChar(int dir) { return dir == 1 ? 'x' : dir == 2 ? 'y' : dir == 3 ? 'z' : 0; }

// Letters, digits and underscores, as frf-csv/1 has them; not "coh" or "coh_...", whose columns
// <name>_re frf-csv/1 reads as coherence (a CSV file written with such a channel would not read
// back).
bool IsChannelName(std::string_view name) {
  if (name.empty() || name == "coh" || name.substr(0, 4) == "coh_") return false;
  for (char c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  return true;
}

// ---------------------------------------------------------------------------------------------
// Reading

struct Cursor {
  std::string_view text;
  size_t pos = 0;
  int line = 0;  // number of the line last returned by Next()
  bool AtEnd() const { return pos >= text.size(); }
  std::string_view Next() {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view l = text.substr(pos, end - pos);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    pos = end + 1;
    ++line;
    return l;
  }
};

struct Dof {
  std::string entity;
  long long node = 0;
  int dir = 0;
  bool operator<(const Dof& o) const { return std::tie(node, dir, entity) < std::tie(o.node, o.dir, o.entity); }
  // The same DOF as the channels label it (Label()): entity names are free text.
  bool SameDof(const Dof& o) const { return node == o.node && dir == o.dir; }
  std::string Label() const { return std::to_string(node) + ":" + DirectionCode(dir); }
};

struct AxisRecord {  // records 8..11
  long long type = 0;
  std::string label, units;
};

struct Dataset {
  int start_line = 0;  // the "-1" line
  bool binary = false;
  std::array<std::string, 5> id;
  long long function_type = 0;
  Dof response, reference;
  long long ordinate_type = 0, num_points = 0, spacing = 0;
  double x_min = 0.0, x_increment = 0.0;
  std::array<AxisRecord, 4> axes;  // abscissa, numerator, denominator, z
  int record7_line = 0, record9_line = 0, data_line = 0;
  std::vector<double> x;
  Eigen::VectorXcd values;
};

class UffParser {
 public:
  UffParser(std::string_view text, std::string file, Diagnostics* diagnostics)
      : cursor_{text}, file_(std::move(file)), diagnostics_(diagnostics) {}
  std::optional<FrfData> Parse();

 private:
  void Error(int line, const std::string& field, const std::string& message) {
    diagnostics_->Error(file_, line, field, message);
    ++errors_;
  }
  void ReadDatasets(std::vector<Dataset>* frfs, std::vector<Dataset>* coherences);
  bool ReadDataset(int start_line, std::string_view number_line, Dataset* ds);
  bool ReadHeader(Dataset* ds);
  bool ReadDofRecord(std::string_view s, int line, Dataset* ds);
  bool ReadDataFormRecord(std::string_view s, int line, Dataset* ds);
  bool ReadAxisRecord(std::string_view s, int line, int k, Dataset* ds);
  bool ReadAsciiData(Dataset* ds, size_t count);
  bool ReadBinaryData(Dataset* ds, size_t count, long long byte_order, long long n_bytes);
  void SkipDataset(int start_line, std::string_view number);
  std::optional<FrfQuantity> QuantityOf(const Dataset& ds);
  std::optional<FrfQuantity> CommonAxisAndQuantity(const std::vector<Dataset>& frfs);
  std::optional<size_t> CheckFrequencyAxis(const Dataset& first);
  void AddChannels(const std::vector<Dataset>& frfs, Eigen::Index lines, FrfData* data);
  void AttachCoherences(const std::vector<Dataset>& coherences, const std::vector<Dataset>& frfs, Eigen::Index lines,
                        FrfData* data);

  Cursor cursor_;
  std::string file_;
  Diagnostics* diagnostics_;
  int errors_ = 0;
};

void UffParser::SkipDataset(int start_line, std::string_view number) {
  while (!cursor_.AtEnd()) {
    if (Trim(cursor_.Next()) == "-1") {
      diagnostics_->Note(file_, start_line, "",
                         fmt::format("dataset {} skipped (only datasets 58 hold functions)", number));
      return;
    }
  }
  Error(start_line, "", fmt::format("dataset {} has no closing '    -1' line: truncated file?", number));
}

// The 11 header records (their lines), read as records 1-5 (the ID lines), 6, 7 and 8-11.
bool UffParser::ReadHeader(Dataset* ds) {
  std::array<std::string_view, kHeaderRecords> r;
  std::array<int, kHeaderRecords> line{};
  for (int i = 0; i < kHeaderRecords; ++i) {
    if (cursor_.AtEnd()) {
      Error(cursor_.line + 1, "",
            fmt::format("the file ends inside the header of the dataset 58 that starts at line {} (found {} of its 11 "
                        "header records): truncated file?",
                        ds->start_line, i));
      return false;
    }
    r[static_cast<size_t>(i)] = cursor_.Next();
    line[static_cast<size_t>(i)] = cursor_.line;
  }
  for (int i = 0; i < 5; ++i) {
    std::string_view s = r[static_cast<size_t>(i)];
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    ds->id[static_cast<size_t>(i)] = ToUtf8(s);
  }
  if (!ReadDofRecord(r[5], line[5], ds) || !ReadDataFormRecord(r[6], line[6], ds)) return false;
  for (int k = 0; k < 4; ++k)
    if (!ReadAxisRecord(r[static_cast<size_t>(7 + k)], line[static_cast<size_t>(7 + k)], k, ds)) return false;
  ds->record9_line = line[8];
  return true;
}

// Record 6: Format(2(I5,I10),2(1X,10A1,I10,I4)): function type, id, version, load case,
// response entity, node, direction, reference entity, node, direction.
bool UffParser::ReadDofRecord(std::string_view s, int line, Dataset* ds) {
  long long f[6];
  bool ok = IntAt(s, 0, 5, &ds->function_type) && IntAt(s, 41, 10, &f[0]) && IntAt(s, 51, 4, &f[1]) &&
            IntAt(s, 66, 10, &f[2]) && IntAt(s, 76, 4, &f[3]);
  if (ok) {
    ds->response = {std::string(Trim(Columns(s, 30, 11))), f[0], static_cast<int>(f[1])};
    ds->reference = {std::string(Trim(Columns(s, 55, 11))), f[2], static_cast<int>(f[3])};
    return true;
  }
  // Not in the standard columns: accept ten blank-separated fields.
  const auto t = Tokens(s);
  ok = t.size() == 10 && ParseInt(t[0], &ds->function_type) && ParseInt(t[5], &f[0]) && ParseInt(t[6], &f[1]) &&
       ParseInt(t[8], &f[2]) && ParseInt(t[9], &f[3]);
  if (ok) {
    ds->response = {std::string(t[4]), f[0], static_cast<int>(f[1])};
    ds->reference = {std::string(t[7]), f[2], static_cast<int>(f[3])};
    return true;
  }
  Error(line, "record 6",
        fmt::format("{} is not a DOF identification record (expected function type, id, version, load case, "
                    "response entity, node, direction, reference entity, node, direction)",
                    Quoted(Trim(s))));
  return false;
}

// Record 7: Format(3I10,3E13.5): ordinate data type, number of points, spacing, minimum,
// increment, z value. Read as blank-separated numbers (some writers use wider fields).
bool UffParser::ReadDataFormRecord(std::string_view s, int line, Dataset* ds) {
  ds->record7_line = line;
  const auto t = Tokens(s);
  static const std::array<const char*, 6> names = {"ordinate data type", "number of points",   "abscissa spacing",
                                                   "abscissa minimum",   "abscissa increment", "z-axis value"};
  if (t.size() < 5) {
    Error(line, "record 7",
          fmt::format("{} is not a data form record (expected ordinate data type, number of points, abscissa "
                      "spacing, abscissa minimum, increment, z-axis value)",
                      Quoted(Trim(s))));
    return false;
  }
  long long* ints[3] = {&ds->ordinate_type, &ds->num_points, &ds->spacing};
  double zvalue = 0.0;
  double* reals[3] = {&ds->x_min, &ds->x_increment, &zvalue};
  for (size_t k = 0; k < std::min<size_t>(t.size(), 6); ++k) {
    const bool ok = k < 3 ? ParseInt(t[k], ints[k]) : ParseDouble(t[k], reals[k - 3]) == NumberStatus::kOk;
    if (!ok) {
      Error(line, fmt::format("record 7: {}", names[k]),
            fmt::format("{} is not {}", Quoted(t[k]), k < 3 ? "an integer" : "a finite number"));
      return false;
    }
  }
  if (ds->ordinate_type != 2 && ds->ordinate_type != 4 && ds->ordinate_type != 5 && ds->ordinate_type != 6) {
    Error(line, "record 7: ordinate data type",
          fmt::format("{} is not 2, 4, 5 or 6 (real single, real double, complex single, complex double)",
                      ds->ordinate_type));
    return false;
  }
  if (ds->num_points < 1 || ds->num_points > kMaxPoints) {
    Error(line, "record 7: number of points", fmt::format("{} is not a number of points", ds->num_points));
    return false;
  }
  if (ds->spacing != 0 && ds->spacing != 1) {
    Error(line, "record 7: abscissa spacing", fmt::format("{} is not 0 (uneven) or 1 (even)", ds->spacing));
    return false;
  }
  if (ds->spacing == 1 && ds->num_points > 1 && !(ds->x_increment > 0.0)) {
    Error(line, "record 7: abscissa increment",
          fmt::format("{} must be greater than 0 for an even abscissa", ShortestText(ds->x_increment)));
    return false;
  }
  return true;
}

// Records 8..11 (k = 0..3: abscissa, numerator, denominator, z axis): Format(I10,3I5,2(1X,20A1)):
// data type, unit exponents, axis label, units label.
bool UffParser::ReadAxisRecord(std::string_view s, int line, int k, Dataset* ds) {
  const auto t = Tokens(Columns(s, 0, 25));
  AxisRecord& a = ds->axes[static_cast<size_t>(k)];
  if (t.empty() || !ParseInt(t[0], &a.type)) {
    Error(line, fmt::format("record {}", 8 + k),
          fmt::format("{} is not a data characteristics record (expected the specific data type, three unit "
                      "exponents, the axis label and the units label)",
                      Quoted(Trim(s))));
    return false;
  }
  a.label = ToUtf8(Trim(Columns(s, 26, 20)));
  a.units = ToUtf8(Trim(Columns(s, 47, 20)));
  return true;
}

bool UffParser::ReadAsciiData(Dataset* ds, size_t count) {
  // Record 12, in the fields of the standard: 6E13.5 for single precision, 4E20.12 for double
  // even, 2(E13.5,E20.12) real double uneven, E13.5,2E20.12 complex double uneven. Numbers are
  // read as blank-separated words, and by those columns when words run together.
  const bool single = ds->ordinate_type == 2 || ds->ordinate_type == 5;
  std::vector<size_t> widths;
  if (single) {
    widths = {13};
  } else if (ds->spacing == 1) {
    widths = {20};
  } else if (ds->ordinate_type == 4) {
    widths = {13, 20};
  } else {
    widths = {13, 20, 20};
  }
  std::vector<double> numbers;
  numbers.reserve(count);
  ds->data_line = cursor_.line + 1;
  bool closed = false;
  while (!cursor_.AtEnd()) {
    const std::string_view l = cursor_.Next();
    if (Trim(l) == "-1") {
      closed = true;
      break;
    }
    const auto words = Tokens(l);
    std::vector<std::string_view> fields;
    double v = 0.0;
    bool words_ok = true;
    for (auto w : words) words_ok = words_ok && ParseDouble(w, &v) != NumberStatus::kNotANumber;
    if (words_ok) {
      fields = words;
    } else {
      size_t pos = 0, k = 0;
      while (pos < l.size()) {
        const size_t w = widths[k++ % widths.size()];
        const std::string_view f = Trim(l.substr(pos, w));
        if (!f.empty()) fields.push_back(f);
        pos += w;
      }
    }
    for (auto f : fields) {
      const size_t index = numbers.size();
      switch (ParseDouble(f, &v)) {
        case NumberStatus::kOk: break;
        case NumberStatus::kNotANumber:
          Error(cursor_.line, fmt::format("record 12: value {}", index + 1),
                fmt::format("{} is not a number", Quoted(f)));
          return false;
        case NumberStatus::kNotFinite:
          Error(cursor_.line, fmt::format("record 12: value {}", index + 1),
                fmt::format("{} is not a finite number (NaN and Inf are not allowed)", Quoted(f)));
          return false;
      }
      numbers.push_back(v);
    }
  }
  const char* what = ds->ordinate_type >= 5 ? "complex" : "real";
  if (numbers.size() < count) {
    Error(closed ? cursor_.line : cursor_.line + 1, "record 12",
          fmt::format("the dataset 58 that starts at line {} holds {} numbers, but record 7 announces {} {} values "
                      "({} numbers){}",
                      ds->start_line, numbers.size(), ds->num_points, what, count, closed ? "" : ": truncated file?"));
    return false;
  }
  if (numbers.size() > count) {
    Error(cursor_.line, "record 12",
          fmt::format("the dataset 58 that starts at line {} holds {} numbers, more than the {} {} values ({} "
                      "numbers) record 7 announces",
                      ds->start_line, numbers.size(), ds->num_points, what, count));
    return false;
  }
  if (!closed) diagnostics_->Warning(file_, cursor_.line, "", "the last dataset has no closing '    -1' line");
  // Stored in the temporary x / values below by the caller's unpacking.
  ds->x.assign(numbers.begin(), numbers.end());
  return true;
}

bool UffParser::ReadBinaryData(Dataset* ds, size_t count, long long byte_order, long long n_bytes) {
  const bool single = ds->ordinate_type == 2 || ds->ordinate_type == 5;
  const size_t size = single ? 4 : 8;
  const size_t need = count * size;
  ds->data_line = cursor_.line + 1;
  const std::string_view text = cursor_.text;
  if (cursor_.pos + need > text.size()) {
    Error(cursor_.line + 1, "record 12",
          fmt::format("the binary dataset 58b that starts at line {} needs {} bytes for {} values, the file holds {}: "
                      "truncated file?",
                      ds->start_line, need, ds->num_points, text.size() > cursor_.pos ? text.size() - cursor_.pos : 0));
    return false;
  }
  if (n_bytes != static_cast<long long>(need))
    diagnostics_->Warning(file_, ds->start_line, "number of bytes",
                          fmt::format("the 58b header announces {} bytes; {} values of record 7 take {} (read as {})",
                                      n_bytes, ds->num_points, need, need));
  const bool swap = (byte_order == 1) != (std::endian::native == std::endian::little);
  std::vector<double> numbers(count);
  for (size_t i = 0; i < count; ++i) {
    unsigned char b[8];
    std::memcpy(b, text.data() + cursor_.pos + i * size, size);
    if (swap)
      for (size_t k = 0; k < size / 2; ++k) std::swap(b[k], b[size - 1 - k]);
    if (single) {
      float f;
      std::memcpy(&f, b, 4);
      numbers[i] = f;
    } else {
      std::memcpy(&numbers[i], b, 8);
    }
    if (!std::isfinite(numbers[i])) {
      Error(ds->data_line, fmt::format("record 12: value {}", i + 1),
            "binary value is not a finite number (NaN and Inf are not allowed)");
      return false;
    }
  }
  for (size_t i = 0; i < need; ++i) cursor_.line += text[cursor_.pos + i] == '\n';
  cursor_.pos += need;
  // The closing "-1" follows the data directly or after a line end.
  while (!cursor_.AtEnd()) {
    const std::string_view l = cursor_.Next();
    if (Trim(l).empty()) continue;
    if (Trim(l) == "-1") {
      ds->x.assign(numbers.begin(), numbers.end());
      return true;
    }
    Error(cursor_.line, "record 12",
          fmt::format("expected the '    -1' line that closes the binary dataset 58b of line {} after its {} bytes, "
                      "found {}",
                      ds->start_line, need, Quoted(Trim(l))));
    return false;
  }
  diagnostics_->Warning(file_, cursor_.line, "", "the last dataset has no closing '    -1' line");
  ds->x.assign(numbers.begin(), numbers.end());
  return true;
}

bool UffParser::ReadDataset(int start_line, std::string_view number_line, Dataset* ds) {
  ds->start_line = start_line;
  const auto t = Tokens(number_line);
  ds->binary = t[0] == "58b" || (number_line.size() > 6 && (number_line[6] == 'b' || number_line[6] == 'B'));
  long long byte_order = 1, fp_format = 2, ascii_lines = kHeaderRecords, n_bytes = 0;
  if (ds->binary) {
    // Format(I6,1A1,I6,I6,I12,I12,I6,I6,I12,I12): 58, 'b', byte ordering, floating-point format,
    // number of ASCII lines, number of bytes, four unused.
    const auto f = Tokens(number_line.size() > 7 ? number_line.substr(7) : std::string_view());
    const bool ok = f.size() >= 4 && ParseInt(f[0], &byte_order) && ParseInt(f[1], &fp_format) &&
                    ParseInt(f[2], &ascii_lines) && ParseInt(f[3], &n_bytes);
    if (!ok) {
      Error(cursor_.line, "58b header",
            fmt::format("{} does not give the byte ordering, floating-point format, number of ASCII lines and number "
                        "of bytes",
                        Quoted(Trim(number_line))));
      return false;
    }
    if (byte_order != 1 && byte_order != 2) {
      Error(cursor_.line, "58b header: byte ordering",
            fmt::format("{} is not 1 (little endian) or 2 (big endian)", byte_order));
      return false;
    }
    if (fp_format != 2) {
      Error(cursor_.line, "58b header: floating-point format",
            fmt::format("{} is not supported (only 2, IEEE 754; 1 is DEC VAX, 3 IBM 370)", fp_format));
      return false;
    }
    if (ascii_lines != kHeaderRecords) {
      Error(cursor_.line, "58b header: number of ASCII lines",
            fmt::format("{}: a dataset 58b has 11 ASCII header records", ascii_lines));
      return false;
    }
  }
  if (!ReadHeader(ds)) return false;
  const bool complex = ds->ordinate_type == 5 || ds->ordinate_type == 6;
  const size_t per_point = (complex ? 2 : 1) + (ds->spacing == 0 ? 1 : 0);
  const size_t count = static_cast<size_t>(ds->num_points) * per_point;
  std::vector<double> numbers;
  if (!(ds->binary ? ReadBinaryData(ds, count, byte_order, n_bytes) : ReadAsciiData(ds, count))) return false;
  numbers.swap(ds->x);
  // Unpack abscissa and ordinate.
  const auto n = static_cast<size_t>(ds->num_points);
  ds->x.resize(n);
  ds->values.resize(static_cast<Eigen::Index>(n));
  for (size_t i = 0; i < n; ++i) {
    const double* p = numbers.data() + i * per_point;
    if (ds->spacing == 0) {
      ds->x[i] = *p++;
    } else {
      ds->x[i] = ds->x_min + static_cast<double>(i) * ds->x_increment;
    }
    ds->values[static_cast<Eigen::Index>(i)] =
        complex ? std::complex<double>(p[0], p[1]) : std::complex<double>(p[0], 0.0);
  }
  return true;
}

std::optional<FrfQuantity> UffParser::QuantityOf(const Dataset& ds) {
  const AxisRecord& num = ds.axes[1];
  const AxisRecord& den = ds.axes[2];
  if (den.type != 0 && den.type != 1 && den.type != 13) {
    Error(ds.record9_line + 1, "record 10: specific data type",
          fmt::format("the ordinate denominator has data type {}, not 13 (excitation force): not a response per force",
                      den.type));
    return std::nullopt;
  }
  switch (num.type) {
    case 8: return FrfQuantity::kReceptance;
    case 11: return FrfQuantity::kMobility;
    case 12: return FrfQuantity::kAccelerance;
    case 0:
    case 1: {
      // General or unknown data type: the unit labels say what the ordinate is.
      const std::string u = NormalisedUnits(num.units + "|" + den.units);
      if (u.find("m/s^2") != std::string::npos || u.find("m/s2") != std::string::npos ||
          u.find("m/s**2") != std::string::npos || u.find("m/s/s") != std::string::npos)
        return FrfQuantity::kAccelerance;
      if (u.find("m/s") != std::string::npos) return FrfQuantity::kMobility;
      if (u.find("m/n") != std::string::npos || u.rfind("m|n", 0) == 0 || u == "(1/n)*(m)|none" ||
          u.find("(1/n)*m") != std::string::npos)
        return FrfQuantity::kReceptance;
      Error(ds.record9_line, "record 9: units label",
            fmt::format("the ordinate's data type is {} and its units label {} does not say whether it is "
                        "displacement, velocity or acceleration per force (expected data type 8, 11 or 12, or a "
                        "label such as m/N, (m/s)/N, (1/N)*(m/s^2))",
                        num.type == 0 ? "unknown" : "general", Quoted(num.units)));
      return std::nullopt;
    }
    default:
      Error(ds.record9_line, "record 9: specific data type",
            fmt::format("ordinate data type {} is not 8 (displacement), 11 (velocity) or 12 (acceleration)", num.type));
      return std::nullopt;
  }
}

// Every dataset of the file: the datasets 58 of FRFs and of coherences read, the others skipped
// with a note. Stops at the first error.
void UffParser::ReadDatasets(std::vector<Dataset>* frfs, std::vector<Dataset>* coherences) {
  while (!cursor_.AtEnd() && errors_ == 0) {
    const std::string_view l = cursor_.Next();
    if (Trim(l).empty()) continue;
    if (Trim(l) != "-1") {
      Error(cursor_.line, "",
            fmt::format("expected the '    -1' line that starts a dataset, found {}", Quoted(Trim(l))));
      return;
    }
    const int start = cursor_.line;
    // The dataset number (blank lines before it are tolerated).
    std::string_view number_line;
    while (!cursor_.AtEnd() && Trim(number_line = cursor_.Next()).empty()) {
    }
    if (Trim(number_line).empty()) return;  // a trailing delimiter
    const auto t = Tokens(number_line);
    const std::string number(t[0]);
    if (number != "58" && number != "58b" && number.rfind("58b", 0) != 0) {
      SkipDataset(start, number);
      continue;
    }
    Dataset ds;
    if (!ReadDataset(start, number_line, &ds)) return;
    if (ds.function_type == 4) {
      frfs->push_back(std::move(ds));
    } else if (ds.function_type == 6) {
      coherences->push_back(std::move(ds));
    } else {
      diagnostics_->Note(file_, start, "record 6: function type",
                         fmt::format("dataset 58 of function type {} skipped (only 4, frequency response function, "
                                     "and 6, coherence, are read)",
                                     ds.function_type));
    }
  }
}

// The quantity of the file: every FRF on the first one's frequency axis and of its quantity.
std::optional<FrfQuantity> UffParser::CommonAxisAndQuantity(const std::vector<Dataset>& frfs) {
  const Dataset& first = frfs.front();
  const auto quantity = QuantityOf(first);
  if (!quantity) return std::nullopt;
  for (const Dataset& ds : frfs) {
    if (ds.x != first.x) {
      Error(ds.record7_line, "record 7",
            fmt::format("the dataset 58 of line {} has another frequency axis than the one of line {} ({} points from "
                        "{} Hz vs {} from {} Hz): one file must hold its FRFs on one axis",
                        ds.start_line, first.start_line, ds.x.size(), ShortestText(ds.x.front()), first.x.size(),
                        ShortestText(first.x.front())));
      return std::nullopt;
    }
    const auto q = QuantityOf(ds);
    if (!q) return std::nullopt;
    if (*q != *quantity) {
      Error(ds.record9_line, "record 9",
            fmt::format("the dataset 58 of line {} is {} but the one of line {} is {}: one file holds one quantity",
                        ds.start_line, ToString(*q), first.start_line, ToString(*quantity)));
      return std::nullopt;
    }
  }
  return quantity;
}

// The axis: in Hz, positive and increasing; a 0 Hz first line is skipped. Returns the number of
// lines skipped (0 or 1), nullopt after an error.
std::optional<size_t> UffParser::CheckFrequencyAxis(const Dataset& first) {
  const AxisRecord& abscissa = first.axes[0];
  if (abscissa.type != 0 && abscissa.type != 1 && abscissa.type != 18) {
    Error(first.record7_line + 1, "record 8: specific data type",
          fmt::format("abscissa data type {} is not 18 (frequency)", abscissa.type));
    return std::nullopt;
  }
  size_t skip = 0;
  if (first.x[0] == 0.0) {
    diagnostics_->Note(file_, first.data_line, "record 12",
                       "the 0 Hz line carries no dynamic information and is skipped");
    skip = 1;
  }
  for (size_t i = 0; i < first.x.size(); ++i) {
    if (first.x[i] < 0.0 || (i > 0 && !(first.x[i] > first.x[i - 1]))) {
      Error(first.data_line, fmt::format("record 12: abscissa {}", i + 1),
            fmt::format(
                "frequency {} Hz {}: frequencies must be positive and strictly increasing", ShortestText(first.x[i]),
                first.x[i] < 0.0 ? "is negative"
                                 : fmt::format("does not exceed the previous {} Hz", ShortestText(first.x[i - 1]))));
      return std::nullopt;
    }
  }
  if (first.x.size() <= skip) {
    Error(first.record7_line, "record 7", "no frequency line other than 0 Hz");
    return std::nullopt;
  }
  return skip;
}

// One channel per FRF, on the last `lines` lines. Names: record 1 if every record 1 is a valid,
// distinct name; else from the DOFs.
void UffParser::AddChannels(const std::vector<Dataset>& frfs, Eigen::Index lines, FrfData* data) {
  const Dataset& first = frfs.front();
  std::set<std::string> ids;
  bool use_ids = true;
  for (const Dataset& ds : frfs)
    use_ids = use_ids && IsChannelName(ds.id[0]) && ds.id[0] != "NONE" && ids.insert(ds.id[0]).second;
  bool one_point = true;
  for (const Dataset& ds : frfs)
    one_point = one_point && ds.response.node == first.response.node && ds.reference.node == first.reference.node &&
                DirectionChar(ds.response.dir) != 0 && DirectionChar(ds.reference.dir) != 0;
  std::set<std::string> names;
  for (const Dataset& ds : frfs) {
    FrfChannel ch;
    if (use_ids) {
      ch.name = ds.id[0];
    } else if (one_point) {
      ch.name = std::string("H") + DirectionChar(ds.response.dir) + DirectionChar(ds.reference.dir);
    } else {
      ch.name = fmt::format("H{}{}_{}{}", NodeForName(ds.response.node), DirectionForName(ds.response.dir),
                            NodeForName(ds.reference.node), DirectionForName(ds.reference.dir));
    }
    const std::string base = ch.name;
    for (int k = 2; !names.insert(ch.name).second; ++k) ch.name = base + "_" + std::to_string(k);
    ch.response = DirectionChar(ds.response.dir);
    ch.excitation = DirectionChar(ds.reference.dir);
    ch.response_dof = ds.response.Label();
    ch.excitation_dof = ds.reference.Label();
    std::string id;
    for (const auto& s : ds.id)
      if (!s.empty() && s != "NONE" && s != ch.name) id += (id.empty() ? "" : "; ") + s;
    ch.description =
        use_ids ? (ds.id[1] == "NONE" ? std::string() : ds.id[1])
                : fmt::format("response {} node {} {} / reference {} node {} {}{}", ds.response.entity,
                              ds.response.node, DirectionCode(ds.response.dir), ds.reference.entity, ds.reference.node,
                              DirectionCode(ds.reference.dir), id.empty() ? std::string() : " (" + id + ")");
    ch.values = ds.values.tail(lines);
    if (ch.values.cwiseAbs().maxCoeff() == 0.0) {
      Error(ds.start_line, ch.name,
            fmt::format("channel '{}' is zero on every line (a dead or unconnected channel?)", ch.name));
    }
    data->channels.push_back(std::move(ch));
  }
}

// Each coherence to the FRF of the same response and reference DOF (node and direction, as the
// channels label them: entity names are free text), among several such FRFs to the one whose
// record 1 it repeats (the writer puts the channel's name there in both), else the last; one that
// matches none is skipped with a note.
void UffParser::AttachCoherences(const std::vector<Dataset>& coherences, const std::vector<Dataset>& frfs,
                                 Eigen::Index lines, FrfData* data) {
  for (const Dataset& ds : coherences) {
    int match = -1;
    bool named = false;
    for (size_t c = 0; c < frfs.size(); ++c) {
      if (!frfs[c].response.SameDof(ds.response) || !frfs[c].reference.SameDof(ds.reference)) continue;
      const bool same_name = frfs[c].id[0] == ds.id[0];
      if (same_name || !named) match = static_cast<int>(c);
      named = named || same_name;
    }
    if (match < 0) {
      diagnostics_->Note(file_, ds.start_line, "",
                         "coherence dataset matches no FRF's response and reference DOF: skipped");
      continue;
    }
    if (ds.x != frfs.front().x) {
      Error(ds.record7_line, "record 7", "the coherence's frequency axis differs from the FRFs'");
      continue;
    }
    Eigen::VectorXd coh = ds.values.real().tail(lines);
    if (coh.minCoeff() < 0.0 || coh.maxCoeff() > 1.0 + 1e-6) {
      Error(ds.data_line, "record 12", "coherence outside 0 to 1");
      continue;
    }
    data->channels[static_cast<size_t>(match)].coherence = coh.cwiseMin(1.0);
  }
}

std::optional<FrfData> UffParser::Parse() {
  std::vector<Dataset> frfs, coherences;
  ReadDatasets(&frfs, &coherences);
  if (errors_ > 0) return std::nullopt;
  if (frfs.empty()) {
    Error(cursor_.line, "", "no dataset 58 of function type 4 (frequency response function) in the file");
    return std::nullopt;
  }
  // One frequency axis and one quantity for the whole file.
  const auto quantity = CommonAxisAndQuantity(frfs);
  if (!quantity) return std::nullopt;
  const Dataset& first = frfs.front();
  const auto skip = CheckFrequencyAxis(first);
  if (!skip) return std::nullopt;

  FrfData data;
  data.file = file_;
  const auto lines = static_cast<Eigen::Index>(first.x.size() - *skip);
  data.freq_hz = Eigen::Map<const Eigen::VectorXd>(first.x.data() + *skip, lines);
  data.quantity = *quantity;
  data.units = SiUnits(*quantity);
  data.point_layout = false;
  data.header = {{"format", first.binary ? "uff-58b" : "uff-58"},
                 {"quantity", ToString(*quantity)},
                 {"units", data.units},
                 {"source", "universal file " + file_ + " (datasets 58)"}};
  const std::string labelled = first.axes[1].units;
  if (!labelled.empty() && labelled != "NONE")
    data.header.emplace_back(
        "units_as_labelled",
        labelled + (first.axes[2].units.empty() || first.axes[2].units == "NONE" ? std::string()
                                                                                 : " / " + first.axes[2].units));
  AddChannels(frfs, lines, &data);
  AttachCoherences(coherences, frfs, lines, &data);
  if (errors_ > 0) return std::nullopt;
  return data;
}

// ---------------------------------------------------------------------------------------------
// Writing

/// The fewest digits that read back exactly, right-aligned in `width` columns (wider if needed,
/// always with a leading blank).
std::string ExactField(double v, size_t width) {
  std::string s = ShortestScientific(v);
  if (s.size() + 1 > width) return " " + s;
  return std::string(width - s.size(), ' ') + s;
}

struct UffDof {
  long long node = 1;
  int dir = 0;
};

UffDof DofOf(const std::string& label, char direction, int channel) {
  const size_t colon = label.find(':');
  if (colon != std::string::npos) {
    long long node = 0;
    const std::string d = label.substr(colon + 1);
    if (ParseInt(label.substr(0, colon), &node)) {
      for (int code = -6; code <= 6; ++code)
        if (d == DirectionCode(code)) return {node, code};
    }
  }
  if (direction == 'x') return {1, 1};
  if (direction == 'y') return {1, 2};
  if (direction == 'z') return {1, 3};
  return {channel + 1, 0};
}

void AppendDouble(std::string* out, double v) {
  unsigned char b[8];
  std::memcpy(b, &v, 8);
  if constexpr (std::endian::native != std::endian::little)
    for (int k = 0; k < 4; ++k) std::swap(b[k], b[7 - k]);
  out->append(reinterpret_cast<const char*>(b), 8);
}

// The delimiter, the dataset number line and records 1-11 of channel c's FRF (or coherence).
void AppendHeaderRecords(std::string* out, const FrfData& data, int c, bool coherence,
                         const std::vector<double>& axis_min_inc, bool binary, size_t n_bytes) {
  const FrfChannel& ch = data.channels[static_cast<size_t>(c)];
  const bool even = !axis_min_inc.empty();
  const int ordinate_type = coherence ? 4 : 6;
  *out += "    -1\n";
  if (binary) {
    *out += fmt::format("{:>6}b{:>6}{:>6}{:>12}{:>12}{:>6}{:>6}{:>12}{:>12}\n", 58, 1, 2, kHeaderRecords, n_bytes, 0, 0,
                        0, 0);
  } else {
    *out += fmt::format("{:>6}{:74}\n", 58, "");
  }
  auto record = [&](const std::string& s) { *out += fmt::format("{:<80}\n", ToLatin1(s, 80)); };
  record(ch.name);
  record(ch.description.empty() ? "NONE" : ch.description);
  record("NONE");
  record(coherence ? "coherence" : fmt::format("{} in SI units", ToString(data.quantity)));
  record("written by identify");
  const UffDof r = DofOf(ch.response_dof, ch.response, c);
  const UffDof e = DofOf(ch.excitation_dof, ch.excitation, c);
  *out += fmt::format("{:>5}{:>10}{:>5}{:>10} {:<10}{:>10}{:>4} {:<10}{:>10}{:>4}\n", coherence ? 6 : 4, 0, 0, 0,
                      "NONE", r.node, r.dir, "NONE", e.node, e.dir);
  *out += fmt::format("{:>10}{:>10}{:>10}{}{}{}\n", ordinate_type, data.num_lines(), even ? 1 : 0,
                      ExactField(even ? axis_min_inc[0] : 0.0, 13), ExactField(even ? axis_min_inc[1] : 0.0, 13),
                      ExactField(0.0, 13));
  auto axis = [&](int type, int len, int force, const char* label, const char* units) {
    *out += fmt::format("{:>10}{:>5}{:>5}{:>5} {:<20} {:<20}\n", type, len, force, 0, label, units);
  };
  axis(18, 0, 0, "Frequency", "Hz");
  if (coherence) {
    axis(0, 0, 0, "Coherence", "NONE");
    axis(0, 0, 0, "NONE", "NONE");
  } else {
    switch (data.quantity) {
      case FrfQuantity::kReceptance: axis(8, 1, 0, "Displacement", "m"); break;
      case FrfQuantity::kMobility: axis(11, 1, 0, "Velocity", "m/s"); break;
      case FrfQuantity::kAccelerance: axis(12, 1, 0, "Acceleration", "m/s^2"); break;
    }
    axis(13, 0, 1, "Force", "N");
  }
  axis(0, 0, 0, "NONE", "NONE");
}

// Record 12 of channel ch: binary doubles, or the text fields of an even or uneven abscissa.
void AppendValues(std::string* out, const FrfData& data, const FrfChannel& ch, bool coherence, bool even, bool binary) {
  const int n = data.num_lines();
  if (binary) {
    for (int l = 0; l < n; ++l) {
      if (!even) AppendDouble(out, data.freq_hz[l]);
      if (coherence) {
        AppendDouble(out, ch.coherence[l]);
      } else {
        AppendDouble(out, ch.values[l].real());
        AppendDouble(out, ch.values[l].imag());
      }
    }
  } else if (even) {
    // 4E20.12
    int k = 0;
    auto put = [&](double v) {
      *out += fmt::format("{:20.12e}", v);
      if (++k % 4 == 0) *out += '\n';
    };
    for (int l = 0; l < n; ++l) {
      if (coherence) {
        put(ch.coherence[l]);
      } else {
        put(ch.values[l].real());
        put(ch.values[l].imag());
      }
    }
    if (k % 4 != 0) *out += '\n';
  } else if (coherence) {
    // 2(E13.5,E20.12), the abscissa in its exact digits
    for (int l = 0; l < n; ++l) {
      *out += ExactField(data.freq_hz[l], 13) + fmt::format("{:20.12e}", ch.coherence[l]);
      if (l % 2 == 1 || l + 1 == n) *out += '\n';
    }
  } else {
    // E13.5,2E20.12
    for (int l = 0; l < n; ++l)
      *out += ExactField(data.freq_hz[l], 13) +
              fmt::format("{:20.12e}{:20.12e}\n", ch.values[l].real(), ch.values[l].imag());
  }
}

void AppendDataset(std::string* out, const FrfData& data, int c, bool coherence,
                   const std::vector<double>& axis_min_inc, Uff58Encoding encoding) {
  const bool binary = encoding == Uff58Encoding::kBinary;
  const bool even = !axis_min_inc.empty();
  const size_t per_point = (coherence ? 1 : 2) + (even ? 0 : 1);
  const size_t n_bytes = static_cast<size_t>(data.num_lines()) * per_point * 8;
  AppendHeaderRecords(out, data, c, coherence, axis_min_inc, binary, n_bytes);
  if (binary) out->reserve(out->size() + n_bytes + 8);
  AppendValues(out, data, data.channels[static_cast<size_t>(c)], coherence, even, binary);
  *out += "    -1\n";
}

}  // namespace

std::optional<FrfData> ParseUff58(std::string_view contents, const std::string& file, Diagnostics* diagnostics) {
  UffParser parser(contents, file, diagnostics);
  return parser.Parse();
}

std::string FormatUff58(const FrfData& data, Uff58Encoding encoding) {
  // Even abscissa iff min + l * inc reproduces every line exactly.
  std::vector<double> min_inc;
  const int n = data.num_lines();
  if (n >= 1) {
    const double f0 = data.freq_hz[0];
    for (double inc : {n > 1 ? data.freq_hz[1] - f0 : 1.0, n > 1 ? (data.freq_hz[n - 1] - f0) / (n - 1) : 1.0}) {
      bool even = true;
      for (int l = 0; l < n && even; ++l) even = f0 + static_cast<double>(l) * inc == data.freq_hz[l];
      if (even) {
        min_inc = {f0, inc};
        break;
      }
    }
  }
  std::string out;
  for (int c = 0; c < data.num_channels(); ++c) AppendDataset(&out, data, c, false, min_inc, encoding);
  for (int c = 0; c < data.num_channels(); ++c)
    if (data.channels[static_cast<size_t>(c)].coherence.size() == n && n > 0)
      AppendDataset(&out, data, c, true, min_inc, encoding);
  return out;
}

void WriteUff58(const std::filesystem::path& path, const FrfData& data, Uff58Encoding encoding) {
  WriteFileAtomically(path, FormatUff58(data, encoding));
}

}  // namespace identify
