#include "identify/measurement/frf_file.hpp"

#include <fstream>
#include <sstream>

#include "identify/measurement/frf_csv.hpp"
#include "identify/measurement/uff58.hpp"

namespace identify {

FrfFileFormat DetectFrfFormat(std::string_view contents) {
  size_t start = 0;
  while (start < contents.size()) {
    size_t eol = contents.find('\n', start);
    if (eol == std::string_view::npos) eol = contents.size();
    std::string_view line = contents.substr(start, eol - start);
    start = eol + 1;
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
    while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
    if (line.empty()) continue;
    if (line == "-1") return FrfFileFormat::kUff58;  // the universal file's dataset delimiter
    if (line.front() == '#' || line.substr(0, 7) == "freq_hz") return FrfFileFormat::kFrfCsv;
    return FrfFileFormat::kUnknown;
  }
  return FrfFileFormat::kUnknown;
}

std::optional<FrfData> ParseFrfFile(std::string_view contents, const std::string& file, Diagnostics* diagnostics) {
  switch (DetectFrfFormat(contents)) {
    case FrfFileFormat::kFrfCsv: return ParseFrfCsv(contents, file, diagnostics);
    case FrfFileFormat::kUff58: return ParseUff58(contents, file, diagnostics);
    case FrfFileFormat::kUnknown: break;
  }
  diagnostics->Error(file, 1, "",
                     contents.empty() ? "empty file (expected frf-csv/1 or a universal file with datasets 58)"
                                      : "not a measured-FRF file: expected frf-csv/1 ('# format: frf-csv/1' header "
                                        "lines or the 'freq_hz,...' column row) or a universal file (a '    -1' "
                                        "line, then dataset 58)");
  return std::nullopt;
}

std::optional<FrfData> ReadFrfFile(const std::filesystem::path& path, Diagnostics* diagnostics) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    diagnostics->Error(path.string(), 0, "", "is a directory, not an FRF file");
    return std::nullopt;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    diagnostics->Error(path.string(), 0, "", "cannot open the file for reading (missing or not readable)");
    return std::nullopt;
  }
  std::ostringstream s;
  s << in.rdbuf();
  return ParseFrfFile(s.str(), path.string(), diagnostics);
}

}  // namespace identify
