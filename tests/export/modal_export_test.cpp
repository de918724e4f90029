#include "identify/export/modal_export.hpp"

#include <gtest/gtest.h>

#include <sstream>

#include "identify/modal/receptance.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

double WorstLineError(const Eigen::ArrayXXcd& A, const Eigen::ArrayXXcd& B) {
  double e = 0;
  for (Eigen::Index l = 0; l < A.rows(); ++l)
    e = std::max(e, (A.row(l) - B.row(l)).matrix().norm() / B.row(l).matrix().norm());
  return e;
}

// The CSV read back by splitting on commas: poles and residues only.
std::vector<ExportedPole> ParseCsv(const std::string& text) {
  std::vector<ExportedPole> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#' || line.rfind("mode,", 0) == 0) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    if (line.back() == ',') f.push_back("");
    EXPECT_EQ(f.size(), 9u + 18u);
    ExportedPole p;
    p.mode = std::stoi(f[0]);
    p.s = cd(std::stod(f[3]), std::stod(f[4]));
    p.kind = f[5] == "pair" ? PoleKind::kPair : f[5] == "real" ? PoleKind::kReal : PoleKind::kSingle;
    for (int i = 0; i < 9; ++i) p.residue(i / 3, i % 3) = cd(std::stod(f[9 + 2 * i]), std::stod(f[10 + 2 * i]));
    out.push_back(p);
  }
  return out;
}

TEST(ModalExport, PolesAndResiduesReproduceTheReceptance) {
  const ChainModel model = testing::DroopRein();
  const Mbk mbk = testing::StartMbk(model);
  const ModalSolution sol = ComputePoles(mbk);
  ASSERT_TRUE(sol.ok());
  const auto poles = ExportedPoles(sol);
  ASSERT_EQ(poles.size(), 5u);
  const Eigen::VectorXd w = AngularFrequencies(Eigen::VectorXd::LinSpaced(800, 0.625, 500));
  const ReceptanceMatrix Hd = DirectReceptance(mbk, w);
  EXPECT_LT(WorstLineError(ReceptanceFromPoles(poles, w), Hd), 1e-9);
  // Through the CSV text (17 significant digits) and through the JSON.
  EXPECT_LT(WorstLineError(ReceptanceFromPoles(ParseCsv(FormatModalCsv(model, poles)), w), Hd), 1e-9);
  const auto j = nlohmann::json::parse(ModalToJson(model, poles).dump());
  EXPECT_EQ(j["format"], "identify-modal/1");
  std::vector<ExportedPole> back;
  for (const auto& jp : j["poles"]) {
    ExportedPole p;
    p.s = cd(jp["s"]["re"].get<double>(), jp["s"]["im"].get<double>());
    p.kind = jp["kind"] == "pair" ? PoleKind::kPair : PoleKind::kReal;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        p.residue(a, b) = cd(jp["residue"]["re"][a][b].get<double>(), jp["residue"]["im"][a][b].get<double>());
    back.push_back(p);
  }
  EXPECT_LT(WorstLineError(ReceptanceFromPoles(back, w), Hd), 1e-9);
}

TEST(ModalExport, ModalStiffnessOfASingleDofIsItsSpring) {
  // One mass on one spring along x: k_x = w_n^2 / (-2 w_d Im R_xx) is exactly the spring.
  ChainModel model = testing::ParseOk(R"({
    "format": "identify-model/1", "name": "sdof", "gravity": {"g": 9.81, "include_stiffness": false},
    "measurement_point": "P", "points": [{"name": "P", "body": "m", "position": [0, 0, 0]}],
    "bodies": [{"name": "m", "carried_by": "ground", "mass": 25, "cog": [0, 0, 0],
                "inertia": {"xx": 1, "yy": 1, "zz": 1}}],
    "dofs": [{"name": "x", "kind": "translation", "axis": [1, 0, 0], "moves": "m",
              "stiffness": 1.2e8, "damping": 3200}]})");
  const auto poles = ExportedPoles(ComputePoles(testing::StartMbk(model)));
  ASSERT_EQ(poles.size(), 1u);
  EXPECT_NEAR(poles[0].modal_stiffness.x(), 1.2e8, 1e-9 * 1.2e8);
  EXPECT_EQ(poles[0].modal_stiffness.y(), 0.0);
  const std::string csv = FormatModalCsv(model, poles);
  EXPECT_NE(csv.find("# format: identify-modal-csv/1\n"), std::string::npos);
  EXPECT_NE(csv.find("# parameter k_x = 120000000 N/m\n"), std::string::npos);
}

TEST(ModalExport, HystereticModelListsEveryPoleSingly) {
  ChainModel model = testing::DroopRein();
  model.dofs[4].damping_model = DampingModel::kHysteretic;
  model.dofs[4].loss_factor = {0.1, 0.1, 0.1, true};
  const Mbk mbk = testing::StartMbk(model);
  const ModalSolution sol = ComputePoles(mbk);
  ASSERT_TRUE(sol.ok());
  const auto poles = ExportedPoles(sol);
  EXPECT_EQ(poles.size(), 10u);
  for (const auto& p : poles) EXPECT_EQ(p.kind, PoleKind::kSingle);
  const Eigen::VectorXd w = AngularFrequencies(Eigen::VectorXd::LinSpaced(800, 0.625, 500));
  EXPECT_LT(WorstLineError(ReceptanceFromPoles(poles, w), DirectReceptance(mbk, w)), 1e-8);
}

}  // namespace
}  // namespace identify
