// Strict reading of hand-written JSON: every finding names its JSON path (`dofs[2].axis`), and a
// key the reader does not know is an error with a did-you-mean, because a typo in a field name
// must be reported, not silently ignored.
#pragma once

#include <Eigen/Core>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>

#include "identify/common/diagnostics.hpp"

namespace identify {

/// Parses text as JSON; on a syntax error appends a diagnostic with the line and returns nullopt.
std::optional<nlohmann::json> ParseJson(const std::string& text, const std::string& file, Diagnostics* diagnostics);

/// Reads the members of one JSON object. Each Get marks its key as known; Finish() reports the
/// keys nobody asked for.
class JsonObject {
 public:
  /// `value` must outlive the reader. If it is not an object, an error is recorded and every Get
  /// returns nullopt.
  JsonObject(const nlohmann::json& value, std::string path, std::string file, Diagnostics* diagnostics);

  bool ok() const { return object_ != nullptr; }
  bool Has(const std::string& key) const;
  const std::string& path() const { return path_; }
  std::string PathOf(const std::string& key) const;

  /// The raw member (marked known), or nullptr; records "missing" when required.
  const nlohmann::json* Get(const std::string& key, bool required);
  /// A finite number. `what` describes the expected value for the message ("a mass in kg").
  std::optional<double> GetNumber(const std::string& key, bool required, const char* what = "a number");
  std::optional<int> GetInt(const std::string& key, bool required);
  std::optional<std::string> GetString(const std::string& key, bool required);
  std::optional<bool> GetBool(const std::string& key, bool required);
  /// Three finite numbers.
  std::optional<Eigen::Vector3d> GetVector3(const std::string& key, bool required, const char* what = "[x, y, z]");

  void Error(const std::string& key, const std::string& message);
  void Warning(const std::string& key, const std::string& message);
  /// Reports unknown keys (with the nearest known key); call once all Gets are done.
  void Finish(const std::set<std::string>& also_allowed = {});

  const std::string& file() const { return file_; }
  Diagnostics* diagnostics() const { return diagnostics_; }

 private:
  const nlohmann::json* object_ = nullptr;
  std::string path_, file_;
  Diagnostics* diagnostics_;
  std::set<std::string> known_;
  std::map<std::string, size_t> missing_;  ///< required keys found missing: index of their error
};

/// A JSON number or nullopt (with an error naming `path`) if it is not a finite number.
std::optional<double> JsonToFinite(const nlohmann::json& value, const std::string& path, const std::string& file,
                                   Diagnostics* diagnostics, const char* what = "a number");

/// Levenshtein distance, for did-you-mean suggestions.
int EditDistance(const std::string& a, const std::string& b);

/// A matrix as an array of rows.
nlohmann::json JsonMatrix(const Eigen::MatrixXd& m);

}  // namespace identify
