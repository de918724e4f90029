// The model file (format identify-model/1, JSON, written by hand): see models/README.md for the
// schema. Every finding names its JSON path.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "identify/common/diagnostics.hpp"
#include "identify/model/chain_model.hpp"

namespace identify {

inline constexpr const char* kModelFormat = "identify-model/1";

/// Reads and validates a model file. Returns nullopt (with errors in `diagnostics`) for a file
/// that cannot be read, is not JSON, misses a field, has an unknown key, or describes an
/// impossible machine (zero or negative mass, an inertia tensor that is not positive
/// semi-definite or violates the triangle inequality, a zero-length axis, a cycle in the chain,
/// bounds with lower above upper, ...).
std::optional<ChainModel> LoadChainModel(const std::string& path, Diagnostics* diagnostics);

/// The same from JSON text; `file` is used in messages.
std::optional<ChainModel> ParseChainModel(const std::string& text, const std::string& file, Diagnostics* diagnostics);

/// LoadChainModel or throw its findings as an InputError (ValueOrThrow): for the command line,
/// tests and scripts.
ChainModel LoadChainModelOrThrow(const std::string& path);

/// The model as JSON in the same schema (round trip: ParseChainModel(ChainModelToJson(m)) == m).
nlohmann::json ChainModelToJson(const ChainModel& model);

}  // namespace identify
