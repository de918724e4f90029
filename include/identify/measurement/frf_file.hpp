// One entry point for every measured-FRF file the tool reads: the format is decided by content,
// not by the file name.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "identify/common/diagnostics.hpp"
#include "identify/measurement/frf_data.hpp"

namespace identify {

enum class FrfFileFormat {
  kUnknown,
  kFrfCsv,  ///< frf-csv/1 (FORMATS.md): starts with `#` comment lines or the `freq_hz,...` row
  kUff58,   ///< universal file with datasets 58 / 58b: starts with a `    -1` delimiter line
};

/// Decides the format from the first non-blank bytes of the file.
FrfFileFormat DetectFrfFormat(std::string_view contents);

/// Reads measured FRFs from frf-csv/1 or universal file format 58 (ASCII or 58b binary), whichever
/// the contents are. Never throws: an unreadable or malformed file appends errors (file, line,
/// field, what was expected) and returns nullopt; notes and warnings may be appended on success.
std::optional<FrfData> ReadFrfFile(const std::filesystem::path& path, Diagnostics* diagnostics);

/// The same from contents already in memory; `file` names them in messages.
std::optional<FrfData> ParseFrfFile(std::string_view contents, const std::string& file, Diagnostics* diagnostics);

}  // namespace identify
