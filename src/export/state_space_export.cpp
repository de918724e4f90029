#include "identify/export/state_space_export.hpp"

#include <fmt/format.h>
#include <matio.h>
#include <unistd.h>

#include <atomic>
#include <memory>

#include "identify/common/atomic_file.hpp"
#include "identify/common/diagnostics.hpp"
#include "identify/common/json_reader.hpp"
#include "identify/export/export_metadata.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

const char* kEquations = "dx/dt = A x + B u, y = C x + D u (continuous time, SI units)";
const char* kFrame = "machine frame of the model (forces and responses along its x, y, z axes)";

std::string PointText(const ChainModel& model) {
  const NamedPoint& p = model.point(model.measurement_point);
  return fmt::format("{} at ({:.6g}, {:.6g}, {:.6g}) m: inputs are forces there, outputs its motion", p.name,
                     p.position.x(), p.position.y(), p.position.z());
}

std::string Notes(const ChainModel& model, const StateSpaceModel& ss) {
  std::string s = ss.exact() ? "exact realisation of M Xddot + B Xdot + K X = G^T F, u_P = G X."
                             : "hysteretic joints realised as static spring + Maxwell elements (see hysteresis).";
  if (model.observation.active)
    s += " The model's observation (sensor rotation, window decay) belongs to the test and is not included.";
  return s;
}

nlohmann::json Ladders(const ChainModel& model, const StateSpaceModel& ss) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& L : ss.ladders)
    out.push_back({{"dof", model.dofs[static_cast<size_t>(L.dof)].name},
                   {"stiffness", L.stiffness},
                   {"loss_factor", L.loss_factor},
                   {"reference_hz", L.reference_hz},
                   {"band_hz", {L.band_lo_hz, L.band_hi_hz}},
                   {"k_static", L.k_static},
                   {"k_m", L.k},
                   {"tau_m_s", L.tau},
                   {"max_relative_error", L.max_relative_error},
                   {"max_loss_factor_error", L.max_loss_factor_error}});
  return out;
}

// matio variables, freed on scope exit.
struct VarDeleter {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using Var = std::unique_ptr<matvar_t, VarDeleter>;

Var DoubleMatrix(const char* name, const Eigen::MatrixXd& m) {
  size_t dims[2] = {static_cast<size_t>(m.rows()), static_cast<size_t>(m.cols())};
  // Eigen's default storage is column-major, as MATLAB's.
  return Var(Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(m.data()), 0));
}

Var Text(const char* name, const std::string& s) {
  size_t dims[2] = {1, s.size()};
  return Var(Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UINT8, 2, dims, const_cast<char*>(s.data()), 0));
}

Var Cell(const char* name, const std::vector<std::string>& items) {
  size_t dims[2] = {items.size(), 1};
  Var cell(Mat_VarCreate(name, MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0));
  for (size_t i = 0; i < items.size(); ++i)
    Mat_VarSetCell(cell.get(), static_cast<int>(i), Text(nullptr, items[i]).release());  // the cell owns it
  return cell;
}

}  // namespace

nlohmann::json StateSpaceToJson(const ChainModel& model, const StateSpaceModel& ss) {
  nlohmann::json j;
  j["format"] = kStateSpaceFormat;
  j["model"] = ModelMetadataJson(model);
  j["equations"] = kEquations;
  j["frame"] = kFrame;
  j["point"] = PointText(model);
  j["states"] = ss.state_names;
  j["inputs"] = nlohmann::json::array();
  for (int i = 0; i < ss.num_inputs(); ++i)
    j["inputs"].push_back(
        {{"name", ss.input_names[static_cast<size_t>(i)]}, {"unit", ss.input_units[static_cast<size_t>(i)]}});
  j["outputs"] = nlohmann::json::array();
  for (int i = 0; i < ss.num_outputs(); ++i)
    j["outputs"].push_back(
        {{"name", ss.output_names[static_cast<size_t>(i)]}, {"unit", ss.output_units[static_cast<size_t>(i)]}});
  j["A"] = JsonMatrix(ss.A);
  j["B"] = JsonMatrix(ss.B);
  j["C"] = JsonMatrix(ss.C);
  j["D"] = JsonMatrix(ss.D);
  j["exact"] = ss.exact();
  j["hysteresis"] = Ladders(model, ss);
  j["notes"] = Notes(model, ss);
  return j;
}

void WriteStateSpaceMat(const std::filesystem::path& path, const ChainModel& model, const StateSpaceModel& ss) {
  // matio writes to a path: a temporary file unique to this process and call (the blind test may
  // export from several threads), read back and written in place atomically.
  static std::atomic<int> counter{0};
  const std::filesystem::path tmp = std::filesystem::temp_directory_path() /
                                    fmt::format("identify-export-{}-{}.mat", static_cast<long>(::getpid()), counter++);
  mat_t* mat = Mat_CreateVer(tmp.c_str(), ("MATLAB 5.0 MAT-file, identify export statespace: " + model.name).c_str(),
                             MAT_FT_MAT5);
  if (!mat) throw IoError(path.string(), "cannot create a temporary .mat file at " + tmp.string());
  std::vector<Var> vars;
  vars.push_back(DoubleMatrix("A", ss.A));
  vars.push_back(DoubleMatrix("B", ss.B));
  vars.push_back(DoubleMatrix("C", ss.C));
  vars.push_back(DoubleMatrix("D", ss.D));
  vars.push_back(Cell("state_names", ss.state_names));
  vars.push_back(Cell("input_names", ss.input_names));
  vars.push_back(Cell("input_units", ss.input_units));
  vars.push_back(Cell("output_names", ss.output_names));
  vars.push_back(Cell("output_units", ss.output_units));
  std::vector<std::string> pnames, punits;
  std::vector<double> pvalues;
  for (const auto& p : ListParameters(model)) {
    pnames.push_back(p.name);
    punits.push_back(p.unit);
    pvalues.push_back(p.spec.start);
  }
  const Eigen::VectorXd values = Eigen::Map<Eigen::VectorXd>(pvalues.data(), static_cast<Eigen::Index>(pvalues.size()));
  vars.push_back(Cell("parameter_names", pnames));
  vars.push_back(Cell("parameter_units", punits));
  vars.push_back(DoubleMatrix("parameter_values", values));
  vars.push_back(Text("format", kStateSpaceFormat));
  vars.push_back(Text("model_name", model.name));
  vars.push_back(Text("model_file", model.source_file));
  vars.push_back(Text("equations", kEquations));
  vars.push_back(Text("frame", kFrame));
  vars.push_back(Text("point", PointText(model)));
  vars.push_back(Text("notes", Notes(model, ss)));
  bool ok = true;
  for (const auto& v : vars) ok = ok && v && Mat_VarWrite(mat, v.get(), MAT_COMPRESSION_NONE) == 0;
  Mat_Close(mat);
  Diagnostics read_back;
  const std::optional<std::string> bytes = ReadInputFile(tmp, &read_back);
  std::filesystem::remove(tmp);
  if (!ok || !bytes) throw IoError(path.string(), "could not write the .mat file (matio failed)");
  WriteFileAtomically(path, *bytes);
}

}  // namespace identify
