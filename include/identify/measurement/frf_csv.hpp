// frf-csv/1 (shared FORMATS.md): the project's text format for measured FRFs, in its two layouts.
//
// * Point layout: the exact 19-column row `freq_hz,Hxx_re,...,coh_zy`, ten required header keys,
//   receptance in m/N, lines > 0 Hz. Channel directions come from the names (Hyx: response y,
//   excitation x).
// * General layout: `freq_hz` then `<name>_re,<name>_im` pairs, then optional `coh_<name>` columns;
//   required keys format, quantity, units, source; a 0 Hz line is skipped with a note.
//
// Reading never throws: findings go to `diagnostics` as `file:line: error: field 'col': message`
// and the result is empty if any error was found.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "identify/common/diagnostics.hpp"
#include "identify/measurement/frf_data.hpp"

namespace identify {

/// Parses frf-csv/1 text. `file` is the name used in messages and stored in FrfData::file.
/// Accepts '\n' and "\r\n" line ends. Returns nullopt iff an error was appended.
std::optional<FrfData> ParseFrfCsv(std::string_view text, const std::string& file, Diagnostics* diagnostics);

/// Reads and parses a frf-csv/1 file (an unreadable file is an error, not an exception).
std::optional<FrfData> ReadFrfCsv(const std::filesystem::path& path, Diagnostics* diagnostics);

/// The text of `data` in frf-csv/1: `# format: frf-csv/1`, the other header keys in their order
/// (quantity and units as in `data`; `source: unknown` added if absent; `channel_<name>` lines
/// from the channel descriptions), the column row, one row per line. Every number is written with
/// the fewest digits that read back to the same double, so ParseFrfCsv(FormatFrfCsv(d)) == d.
/// The point layout is written iff data.point_layout, the channels are the six Hxx, Hyx, Hzx,
/// Hxy, Hyy, Hzy in that order with coherence, and the ten required keys are present; otherwise
/// the general layout (coherence columns for the channels that have coherence).
/// Precondition: the channels have num_lines() values (and coherence, if any).
std::string FormatFrfCsv(const FrfData& data);

/// FormatFrfCsv() to `path` through WriteFileAtomically (throws IoError if it cannot write).
void WriteFrfCsv(const std::filesystem::path& path, const FrfData& data);

/// The exact column header row of the point layout (without line end).
extern const char* const kPointLayoutHeaderRow;

}  // namespace identify
