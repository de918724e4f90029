#include "identify/export/uff_export.hpp"

#include <gtest/gtest.h>

#include <map>
#include <sstream>

#include "identify/modal/poles.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

// A small universal-file reader for the datasets written here: splits at the "    -1" delimiters
// and reads the fixed-format records back (fields by column, as a Fortran reader would).
struct Dataset {
  int number = 0;
  std::vector<std::string> lines;
};
std::vector<Dataset> SplitDatasets(const std::string& text) {
  std::vector<Dataset> out;
  std::istringstream in(text);
  std::vector<std::string> block;
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    if (line == "    -1") {
      if (inside && !block.empty()) out.push_back({std::stoi(block[0]), {block.begin() + 1, block.end()}});
      block.clear();
      inside = !inside;
      continue;
    }
    if (inside) block.push_back(line);
  }
  EXPECT_FALSE(inside) << "unterminated dataset";
  return out;
}
double Field(const std::string& line, size_t at, size_t width) { return std::stod(line.substr(at, width)); }

TEST(UffExport, NodesReadBackAsThePoints) {
  const ChainModel model = testing::DroopRein();
  const auto ds = SplitDatasets(FormatUff15(model));
  ASSERT_EQ(ds.size(), 1u);
  EXPECT_EQ(ds[0].number, 15);
  ASSERT_EQ(ds[0].lines.size(), model.points.size());
  for (size_t i = 0; i < model.points.size(); ++i) {
    const std::string& l = ds[0].lines[i];
    ASSERT_EQ(l.size(), 4 * 10 + 3 * 13u);
    EXPECT_EQ(Field(l, 0, 10), static_cast<double>(i + 1));
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(Field(l, 40 + 13 * a, 13), model.points[i].position[a], 5e-6);
  }
  const auto tl = SplitDatasets(FormatUff82(model));
  ASSERT_EQ(tl.size(), 1u);
  EXPECT_EQ(tl[0].number, 82);
  EXPECT_EQ(Field(tl[0].lines[0], 10, 10), 5.0);  // five nodes on the trace line
}

TEST(UffExport, ModeShapesReadBackAndGiveTheResidueAtP) {
  const ChainModel model = testing::DroopRein();
  const ModalSolution sol = ComputePoles(testing::StartMbk(model));
  ASSERT_TRUE(sol.ok());
  const PointModeShapes modes = ModeShapesAtPoints(model, sol);
  ASSERT_EQ(modes.s.size(), 5u);
  const auto ds = SplitDatasets(FormatUff55(model, modes));
  ASSERT_EQ(ds.size(), 5u);
  const int P = model.measurement_point;
  for (size_t m = 0; m < ds.size(); ++m) {
    const auto& L = ds[m].lines;
    EXPECT_EQ(ds[m].number, 55);
    ASSERT_EQ(L.size(), 5 + 3 + 2 * model.points.size());
    EXPECT_EQ(L[5], "         1         3         2         8         5         3");
    EXPECT_EQ(Field(L[6], 30, 10), static_cast<double>(m + 1));  // mode number
    const cd s(Field(L[7], 0, 13), Field(L[7], 13, 13));
    EXPECT_NEAR(std::abs(s - modes.s[m]) / std::abs(modes.s[m]), 0, 1e-5);
    Eigen::MatrixX3cd shape(static_cast<Eigen::Index>(model.points.size()), 3);
    for (size_t p = 0; p < model.points.size(); ++p) {
      EXPECT_EQ(Field(L[8 + 2 * p], 0, 10), static_cast<double>(p + 1));
      for (int a = 0; a < 3; ++a)
        shape(static_cast<Eigen::Index>(p), a) =
            cd(Field(L[9 + 2 * p], 26 * a, 13), Field(L[9 + 2 * p], 26 * a + 13, 13));
    }
    const double scale = modes.shapes[m].cwiseAbs().maxCoeff();
    EXPECT_LT((shape - modes.shapes[m]).cwiseAbs().maxCoeff(), 1e-5 * scale);  // 6 digits of E13.5
    // Unit modal A: the residue at P from the file is psi psi^T / a of the modal solution.
    const Eigen::Vector3cd u = shape.row(P).transpose();
    const Eigen::Matrix3cd R = Residue(sol, sol.modes[m]);
    EXPECT_LT((u * u.transpose() - R).norm(), 3e-5 * R.norm()) << "mode " << m + 1;
  }
  // O is theta's pivot, on the gantry's only axis of rotation: it does not move; P does.
  for (const auto& shape : modes.shapes) {
    EXPECT_EQ(shape.row(0).norm(), 0.0);
    EXPECT_GT(shape.row(P).norm(), 0.0);
  }
}

}  // namespace
}  // namespace identify

#include "identify/measurement/uff58.hpp"
#include "identify/modal/receptance.hpp"

namespace identify {
namespace {

TEST(UffExport, WholeFileFrfsReadBackAsTheReceptance) {
  const ChainModel model = testing::DroopRein();
  const Mbk mbk = testing::StartMbk(model);
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(800, 0.625, 500);
  const std::string text = FormatModelUff(model, mbk, ComputePoles(mbk), f);
  std::vector<int> numbers;
  for (const auto& d : SplitDatasets(text)) numbers.push_back(d.number);
  EXPECT_EQ(numbers.size(), 4u + 5u + 9u);
  EXPECT_EQ(std::vector<int>(numbers.begin(), numbers.begin() + 5), (std::vector<int>{151, 164, 15, 82, 55}));
  Diagnostics d;
  const auto frf = ParseUff58(text, "model.uff", &d);
  ASSERT_TRUE(frf) << d.ToString();
  ASSERT_EQ(frf->num_channels(), 9);
  EXPECT_EQ(frf->quantity, FrfQuantity::kReceptance);
  const ReceptanceMatrix H = DirectReceptance(mbk, AngularFrequencies(f));
  for (const auto& ch : frf->channels) {
    const int col = ReceptanceColumn(ch.response - 'x', ch.excitation - 'x');
    const double peak = H.col(col).abs().maxCoeff();
    EXPECT_LT((ch.values - H.col(col).matrix()).cwiseAbs().maxCoeff(), 1e-12 * peak) << ch.name;  // E20.12
    EXPECT_EQ(ch.response_dof, "5:+" + std::string(1, static_cast<char>(std::toupper(ch.response))));
  }
}

}  // namespace
}  // namespace identify
