#include "identify/export/state_space_export.hpp"

#include <gtest/gtest.h>
#include <matio.h>

#include <Eigen/LU>
#include <filesystem>

#include "identify/common/atomic_file.hpp"
#include "identify/modal/receptance.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;
using nlohmann::json;

Eigen::MatrixXd FromJson(const json& rows) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()),
                    rows.empty() ? 0 : static_cast<Eigen::Index>(rows[0].size()));
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      m(r, c) = rows[static_cast<size_t>(r)][static_cast<size_t>(c)].get<double>();
  return m;
}

// Reads a double matrix and a cell of strings back with matio (what MATLAB, Octave and scipy see).
struct MatFile {
  explicit MatFile(const std::string& path) : mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY)) {}
  ~MatFile() {
    if (mat) Mat_Close(mat);
  }
  Eigen::MatrixXd Matrix(const char* name) {
    matvar_t* v = Mat_VarRead(mat, name);
    EXPECT_NE(v, nullptr) << name;
    if (!v) return {};
    EXPECT_EQ(v->class_type, MAT_C_DOUBLE);
    Eigen::MatrixXd m = Eigen::Map<Eigen::MatrixXd>(
        static_cast<double*>(v->data), static_cast<Eigen::Index>(v->dims[0]), static_cast<Eigen::Index>(v->dims[1]));
    Mat_VarFree(v);
    return m;
  }
  std::string Text(matvar_t* v) {
    std::string s;
    const size_t n = v->dims[0] * v->dims[1];
    if (v->data_type == MAT_T_UINT16 || v->data_type == MAT_T_UTF16) {
      for (size_t i = 0; i < n; ++i) s += static_cast<char>(static_cast<const uint16_t*>(v->data)[i]);
    } else {
      s.assign(static_cast<const char*>(v->data), n);
    }
    return s;
  }
  std::string Text(const char* name) {
    matvar_t* v = Mat_VarRead(mat, name);
    EXPECT_NE(v, nullptr) << name;
    if (!v) return {};
    std::string s = Text(v);
    Mat_VarFree(v);
    return s;
  }
  std::vector<std::string> Cell(const char* name) {
    matvar_t* v = Mat_VarRead(mat, name);
    EXPECT_NE(v, nullptr) << name;
    std::vector<std::string> out;
    if (!v) return out;
    EXPECT_EQ(v->class_type, MAT_C_CELL);
    for (size_t i = 0; i < v->dims[0] * v->dims[1]; ++i) out.push_back(Text(Mat_VarGetCell(v, static_cast<int>(i))));
    Mat_VarFree(v);
    return out;
  }
  mat_t* mat;
};

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("identify_export_test_" + std::to_string(::getpid()) + "_" + name);
}

TEST(StateSpaceExport, JsonReproducesTheReceptanceAtEveryLine) {
  const ChainModel model = testing::DroopRein();
  const Mbk mbk = testing::StartMbk(model);
  const StateSpaceModel ss = RealiseStateSpace(model, mbk);
  // Through text, as a user gets it.
  const json j = json::parse(StateSpaceToJson(model, ss).dump());
  EXPECT_EQ(j["format"], "identify-statespace/1");
  EXPECT_EQ(j["inputs"][0]["name"], "F_x");
  EXPECT_EQ(j["inputs"][0]["unit"], "N");
  EXPECT_EQ(j["outputs"][6]["name"], "a_x");
  EXPECT_EQ(j["outputs"][6]["unit"], "m/s^2");
  EXPECT_EQ(j["model"]["parameters"][0]["name"], "k_theta");
  EXPECT_EQ(j["model"]["parameters"][0]["unit"], "N m/rad");
  const Eigen::MatrixXd A = FromJson(j["A"]), B = FromJson(j["B"]), C = FromJson(j["C"]), D = FromJson(j["D"]);
  EXPECT_EQ(A, ss.A);  // numbers round-trip exactly through JSON
  const Eigen::VectorXd w = AngularFrequencies(Eigen::VectorXd::LinSpaced(800, 0.625, 500));
  const ReceptanceMatrix H = DirectReceptance(mbk, w);
  double worst = 0;
  for (Eigen::Index l = 0; l < w.size(); ++l) {
    const cd s(0, w[l]);
    const Eigen::MatrixXcd T =
        C.topRows(3).cast<cd>() *
            (s * Eigen::MatrixXcd::Identity(A.rows(), A.rows()) - A.cast<cd>()).partialPivLu().solve(B.cast<cd>()) +
        D.topRows(3).cast<cd>();
    Eigen::Matrix3cd Hl;
    for (int i = 0; i < 9; ++i) Hl(i / 3, i % 3) = H(l, i);
    worst = std::max(worst, (T - Hl).norm() / Hl.norm());
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(StateSpaceExport, MatFileEqualsTheJson) {
  const ChainModel model = testing::DroopRein();
  const StateSpaceModel ss = RealiseStateSpace(model);
  const json j = StateSpaceToJson(model, ss);
  const auto path = TempPath("ss.mat");
  WriteStateSpaceMat(path, model, ss);
  {
    MatFile f(path.string());
    ASSERT_NE(f.mat, nullptr);
    EXPECT_EQ(f.Matrix("A"), FromJson(j["A"]));
    EXPECT_EQ(f.Matrix("B"), FromJson(j["B"]));
    EXPECT_EQ(f.Matrix("C"), FromJson(j["C"]));
    EXPECT_EQ(f.Matrix("D"), FromJson(j["D"]));
    EXPECT_EQ(f.Cell("state_names"), j["states"].get<std::vector<std::string>>());
    EXPECT_EQ(f.Cell("input_names"), (std::vector<std::string>{"F_x", "F_y", "F_z"}));
    EXPECT_EQ(f.Cell("output_units")[8], "m/s^2");
    EXPECT_EQ(f.Text("format"), "identify-statespace/1");
    EXPECT_EQ(f.Text("model_name"), model.name);
    const auto names = f.Cell("parameter_names");
    const Eigen::MatrixXd values = f.Matrix("parameter_values");
    ASSERT_EQ(names.size(), j["model"]["parameters"].size());
    for (size_t i = 0; i < names.size(); ++i) {
      EXPECT_EQ(names[i], j["model"]["parameters"][i]["name"]);
      EXPECT_EQ(values(static_cast<Eigen::Index>(i), 0), j["model"]["parameters"][i]["value"].get<double>());
    }
  }
  std::filesystem::remove(path);
}

TEST(StateSpaceExport, HystereticModelCarriesItsLadder) {
  ChainModel model = testing::DroopRein();
  model.dofs[4].damping_model = DampingModel::kHysteretic;
  model.dofs[4].loss_factor = {0.1, 0.1, 0.1, true};
  const StateSpaceModel ss = RealiseStateSpace(model);
  const json j = StateSpaceToJson(model, ss);
  EXPECT_FALSE(j["exact"].get<bool>());
  ASSERT_EQ(j["hysteresis"].size(), 1u);
  EXPECT_EQ(j["hysteresis"][0]["dof"], "gamma");
  EXPECT_EQ(j["states"].size(), 10 + j["hysteresis"][0]["k_m"].size());
}

TEST(StateSpaceExport, UnwritablePathIsAnIoError) {
  const ChainModel model = testing::DroopRein();
  EXPECT_THROW(WriteStateSpaceMat("/proc/no/such/dir/x.mat", model, RealiseStateSpace(model)), IoError);
}

}  // namespace
}  // namespace identify
