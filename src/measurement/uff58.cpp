#include "identify/measurement/uff58.hpp"

namespace identify {

std::optional<FrfData> ParseUff58(std::string_view contents, const std::string& file, Diagnostics* diagnostics) {
  diagnostics->Error(file, 1, "", "universal file format 58 is not read yet");
  return std::nullopt;
}

}  // namespace identify
