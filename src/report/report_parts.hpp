// What the report stage's texts and documents share (not part of the library's interface).
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

namespace identify::report {

/// A number of a --json document, null where it is not finite (JSON has no NaN).
inline nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// A share as "12.34 %"; "-" where it is not finite.
inline std::string Percent(double x) { return std::isfinite(x) ? fmt::format("{:.2f} %", 100.0 * x) : "-"; }

/// Sets the "nav_title" of the document's sections with these ids: short names for the
/// navigation bar, which the titles would wrap onto two lines.
inline void SetNavTitles(nlohmann::json* document, const std::map<std::string, std::string>& titles) {
  for (auto& section : (*document)["sections"]) {
    if (const auto it = titles.find(section.value("id", "")); it != titles.end()) section["nav_title"] = it->second;
  }
}

}  // namespace identify::report
