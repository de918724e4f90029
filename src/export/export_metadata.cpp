#include "identify/export/export_metadata.hpp"

#include <fmt/format.h>

#include "identify/model/parameters.hpp"

namespace identify {

nlohmann::json ModelMetadataJson(const ChainModel& model) {
  nlohmann::json j;
  j["name"] = model.name;
  j["file"] = model.source_file;
  j["parameters"] = nlohmann::json::array();
  for (const auto& p : ListParameters(model))
    j["parameters"].push_back({{"name", p.name}, {"value", p.spec.start}, {"unit", p.unit}});
  j["generator"] = "identify export " IDENTIFY_VERSION;
  return j;
}

std::vector<std::string> ModelMetadataLines(const ChainModel& model) {
  std::vector<std::string> out = {"model: " + model.name, "model_file: " + model.source_file,
                                  "generator: identify export " IDENTIFY_VERSION};
  for (const auto& p : ListParameters(model))
    out.push_back(fmt::format("parameter {} = {:.10g} {}", p.name, p.spec.start, p.unit));
  return out;
}

}  // namespace identify
