// Universal file format, dataset 58 ("function at nodal DOF"), as modal test systems export
// measured FRFs: ASCII (58) and binary (58b), real or complex, single or double precision, even or
// uneven abscissa, LF or CRLF line ends, ISO-8859-1 bytes in the free-text header records.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "identify/common/diagnostics.hpp"
#include "identify/measurement/frf_data.hpp"

namespace identify {

/// Parses the datasets 58 / 58b of a universal file into one FrfData (one channel per FRF
/// dataset; datasets of other numbers are skipped with a note). Never throws.
std::optional<FrfData> ParseUff58(std::string_view contents, const std::string& file, Diagnostics* diagnostics);

}  // namespace identify
