// What every export says about its origin: the model (name, file), its parameters with values and
// units, and the tool. JSON exports embed ModelMetadataJson(); text formats (CSV, UFF, MBDyn)
// carry ModelMetadataLines() in their comment or header records.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "identify/model/chain_model.hpp"

namespace identify {

/// {"name", "file", "parameters": [{"name", "value", "unit"}], "generator"} at the model's own
/// (start) values, which for a fitted model are the fitted values.
nlohmann::json ModelMetadataJson(const ChainModel& model);

/// The same as lines of text without comment markers: "model: ...", "model_file: ...",
/// "parameter k_theta = 2.4e+11 N m/rad", ...
std::vector<std::string> ModelMetadataLines(const ChainModel& model);

}  // namespace identify
