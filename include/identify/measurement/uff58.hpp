// Universal file format, dataset 58 ("function at nodal DOF"), as modal test systems export
// measured FRFs: ASCII (58) and binary (58b), real or complex, single or double precision, even or
// uneven abscissa, LF or CRLF line ends, ISO-8859-1 bytes in the free-text header records.
//
// Reading: every dataset 58 / 58b of function type 4 (frequency response function) becomes one
// channel; datasets of function type 6 (coherence) are attached to the FRF of the same response
// and reference DOF; other datasets (151, 164, 2411, time functions, spectra) are skipped with a
// note. All FRFs must share one frequency axis. The quantity comes from the ordinate (numerator)
// data type of record 9: 8 displacement -> receptance, 11 velocity -> mobility, 12 acceleration
// -> accelerance (with a general type, from the unit label); the denominator (record 10) must be
// force (13) or unstated. A 0 Hz line is skipped with a note.
// Channel names: record 1 (ID line 1) when it is a valid, unique channel name (letters, digits,
// underscores; this is what the writer stores); otherwise from the DOFs: `Hxy` (response x,
// reference y) when every dataset has the same response node and the same reference node and
// +X/+Y/+Z directions, `H<node><dir>_<node><dir>` (`H1x_2x`) otherwise.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "identify/common/diagnostics.hpp"
#include "identify/measurement/frf_data.hpp"

namespace identify {

/// Parses the datasets 58 / 58b of a universal file into one FrfData. Never throws; findings name
/// the file, the line and the record and field. Returns nullopt iff an error was appended.
std::optional<FrfData> ParseUff58(std::string_view contents, const std::string& file, Diagnostics* diagnostics);

enum class Uff58Encoding {
  kAscii,   ///< dataset 58: complex double values in E20.12 fields (13 significant digits)
  kBinary,  ///< dataset 58b: IEEE 754 doubles, little endian (byte ordering 1): exact
};

/// The universal file of `data`: per channel one dataset 58 of function type 4 (complex double,
/// the quantity of `data`: ordinate data type 8, 11 or 12 over force 13), then per channel with
/// coherence one dataset of function type 6 (real double). Record 1 holds the channel name,
/// record 2 its description, records 6 the DOFs (from response_dof/excitation_dof when they are
/// "<integer>:<+X..-Z>", else node 1 with the channel's direction, or node = channel number and
/// direction 0 when the direction is unknown). The abscissa is written even (minimum and
/// increment in record 7) when freq_hz[l] == min + l * inc for every line, uneven otherwise;
/// abscissa numbers are written in the fewest digits that read back exactly, in at least 13
/// columns (wider only if they need more than 12 characters).
std::string FormatUff58(const FrfData& data, Uff58Encoding encoding);

/// FormatUff58() to `path` through WriteFileAtomically (throws IoError if it cannot write).
void WriteUff58(const std::filesystem::path& path, const FrfData& data, Uff58Encoding encoding);

}  // namespace identify
