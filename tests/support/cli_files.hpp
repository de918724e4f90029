// Files for command-line tests: a temporary folder per test, small models written as JSON, and
// the exact FRFs of a known machine written as frf-csv/1.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "identify/dynamics/mbk.hpp"
#include "identify/measurement/frf_csv.hpp"
#include "identify/modal/receptance.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"

namespace identify::testing {

/// A folder of its own for the running test (ctest runs tests in parallel), removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("identify_" + std::string(info ? info->test_suite_name() : "x") + "_" +
             std::string(info ? info->name() : "x") + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  /// Every entry of the folder, hidden ones included, sorted.
  std::vector<std::string> Entries(const std::string& sub = "") const {
    std::vector<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator(path_ / sub)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  std::filesystem::path path_;
};

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// A parameter the fit may change, over two decades either way.
inline nlohmann::json Range(double start) { return {{"start", start}, {"lower", start / 100}, {"upper", start * 100}}; }
inline nlohmann::json Range(double start, double lower, double upper) {
  return {{"start", start}, {"lower", lower}, {"upper", upper}};
}
inline nlohmann::json Fixed(double value) { return {{"value", value}}; }

/// A translation of the body "b" along `axis`.
inline nlohmann::json Translation(const std::string& name, const std::vector<double>& axis, nlohmann::json stiffness,
                                  nlohmann::json damping) {
  return {{"name", name}, {"kind", "translation"},  {"axis", axis},
          {"moves", "b"}, {"stiffness", stiffness}, {"damping", damping}};
}

/// One rigid body "b" of 100 kg, moved by `dofs`, measured at P; no gravity stiffness.
inline nlohmann::json OneBodyModel(const nlohmann::json& dofs) {
  return {{"format", "identify-model/1"},
          {"name", "one body"},
          {"gravity", {{"g", 9.81}, {"include_stiffness", false}}},
          {"measurement_point", "P"},
          {"points", {{{"name", "P"}, {"body", "b"}, {"position", {0.1, 0.2, 1.0}}}}},
          {"bodies",
           {{{"name", "b"},
             {"carried_by", "ground"},
             {"mass", 100.0},
             {"cog", {0.0, 0.0, 1.0}},
             {"inertia", {{"xx", 10.0}, {"yy", 10.0}, {"zz", 10.0}}}}}},
          {"dofs", dofs}};
}

inline std::string WriteModel(const std::string& path, const nlohmann::json& model) {
  WriteText(path, model.dump(1) + "\n");
  return path;
}

/// The exact receptances H_ab (`channels`: "Hxx", "Hyx", ...) of `truth` at its start values, by
/// direct solution of (K - w^2 M + i w B) at `freq_hz`, as a general-layout frf-csv/1 file with
/// coherence 1.
inline std::string WriteExactFrf(const std::string& path, const nlohmann::json& truth,
                                 const std::vector<double>& freq_hz, const std::vector<std::string>& channels) {
  Diagnostics d;
  const auto model = ParseChainModel(truth.dump(), "truth.json", &d);
  EXPECT_TRUE(model) << d.ToString();
  const auto params = ListParameters(*model);
  const Mbk mbk = AssembleMbk(*model, params, StartValues(params));
  FrfData data;
  data.header = {{"format", "frf-csv/1"}, {"quantity", "receptance"}, {"units", "m/N"}, {"source", "exact, test"}};
  data.freq_hz = Eigen::Map<const Eigen::VectorXd>(freq_hz.data(), static_cast<Eigen::Index>(freq_hz.size()));
  const ReceptanceMatrix H = DirectReceptance(mbk, AngularFrequencies(data.freq_hz));
  for (const std::string& name : channels) {
    FrfChannel ch;
    ch.name = name;
    const int a = name[1] - 'x', b = name[2] - 'x';
    ch.values = H.col(ReceptanceColumn(a, b));
    ch.coherence = Eigen::VectorXd::Ones(data.num_lines());
    data.channels.push_back(ch);
  }
  WriteFrfCsv(path, data);
  return path;
}

/// Lines from `lo` to `hi` Hz every `step`, plus `extra` lines (sorted in).
inline std::vector<double> Lines(double lo, double hi, double step, std::vector<double> extra = {}) {
  for (double f = lo; f <= hi + 1e-9; f += step) extra.push_back(f);
  std::sort(extra.begin(), extra.end());
  return extra;
}

/// True if `j` holds no null where a number should be: nlohmann writes NaN and infinity as
/// null, so a null among numbers is a NaN that reached the output.
inline bool HasNull(const nlohmann::json& j, const std::string& path, std::string* where) {
  if (j.is_null()) {
    *where = path;
    return true;
  }
  if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i)
      if (HasNull(j[i], path + "[" + std::to_string(i) + "]", where)) return true;
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (HasNull(it.value(), path + "." + it.key(), where)) return true;
  }
  return false;
}

}  // namespace identify::testing
