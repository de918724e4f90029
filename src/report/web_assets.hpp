// The files of src/report/web embedded at build time (see web_assets.cmake).
#pragma once

#include <optional>
#include <string_view>

namespace identify::report {

/// The text of an embedded web asset, by its path under src/report/web: "report.html",
/// "report.css", "report.js" (always present), "dist/plotly.min.js", "dist/three.min.js",
/// "dist/versions.json" (present when `npm ci` ran before the build). nullopt if absent.
std::optional<std::string_view> FindWebAsset(std::string_view name);

}  // namespace identify::report
