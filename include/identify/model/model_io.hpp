// The model file (format identify-model/1, JSON, written by hand or by a fit): see
// models/README.md for the schema. It holds the machine (ChainModel) and, beside it, the fit's
// settings and a fitted model's covariance (FitRecord). Every finding names its JSON path.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "identify/common/diagnostics.hpp"
#include "identify/model/chain_model.hpp"
#include "identify/model/fit_record.hpp"

namespace identify {

inline constexpr const char* kModelFormat = "identify-model/1";

/// Reads and validates a model file. Returns nullopt (with errors in `diagnostics`) for a file
/// that cannot be read, is not JSON, misses a field, has an unknown key, or describes an
/// impossible machine (zero or negative mass, an inertia tensor that is not positive
/// semi-definite or violates the triangle inequality, a zero-length axis, a cycle in the chain,
/// bounds with lower above upper, ...). Its "fit" and "fitted" sections are checked whether or
/// not `record` is given; if given, it receives them (defaults where the file has none).
std::optional<ChainModel> LoadChainModel(const std::string& path, Diagnostics* diagnostics,
                                         FitRecord* record = nullptr);

/// The same from JSON text; `file` is used in messages.
std::optional<ChainModel> ParseChainModel(const std::string& text, const std::string& file, Diagnostics* diagnostics,
                                          FitRecord* record = nullptr);

/// LoadChainModel or throw its findings as an InputError (ValueOrThrow): for the command line,
/// tests and scripts.
ChainModel LoadChainModelOrThrow(const std::string& path, FitRecord* record = nullptr);

/// The model and its record as JSON in the same schema: the record's settings as "fit", its
/// covariance, if any, as "fitted.covariance". Round trip: ParseChainModel(ChainModelToJson(m, r),
/// ..., &r2) gives back m and r2 == r.
nlohmann::json ChainModelToJson(const ChainModel& model, const FitRecord& record = {});

}  // namespace identify
