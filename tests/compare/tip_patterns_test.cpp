#include "identify/compare/tip_patterns.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "identify/model/kinematics.hpp"
#include "support/synthetic_fit_data.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

// |a^H b|^2 / (|a|^2 |b|^2): 1 for the same direction whatever the complex scale.
double Mac(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) {
  return std::norm(a.dot(b)) / (a.squaredNorm() * b.squaredNorm());
}

// A measured mode whose residue block is psi psi^T / a at the six channels of the synthetic data.
MeasuredMode ModeWithPattern(const Eigen::Vector3cd& psi, cd a, const FitData& layout) {
  MeasuredMode m;
  m.f_hz = 50;
  m.zeta = 0.05;
  m.residues.resize(layout.num_channels());
  for (int c = 0; c < layout.num_channels(); ++c)
    m.residues[c] = psi[layout.channels[static_cast<size_t>(c)].response] *
                    psi[layout.channels[static_cast<size_t>(c)].excitation] / a;
  return m;
}

TEST(TipPatterns, RecoverTheModelsOwnShapeAtPFromExactResidues) {
  const ChainModel model = testing::DroopRein();
  const FitData data = testing::MakeSyntheticFitData(model, 0.0);
  const auto patterns = MeasuredTipPatterns(data);
  ASSERT_EQ(patterns.size(), data.modes.size());
  const Mbk mbk = testing::StartMbk(model);
  const ModalSolution sol = ComputePoles(mbk);
  for (const auto& p : patterns) {
    ASSERT_EQ(p.psi.size(), 3);
    EXPECT_EQ(p.excitations, 2);
    EXPECT_NEAR(p.psi.norm(), 1.0, 1e-14);
    // The block of an exact symmetric model is rank one: sigma_2 is rounding.
    EXPECT_LT(p.rank_one_ratio, 1e-10);
    // The same direction as psi = G U of the model's pole nearest in frequency.
    double best = 0;
    for (int j : sol.modes)
      if (sol.s[j].imag() > 0 && std::abs(NaturalFrequencyHz(sol.s[j]) - p.f_hz) < 1e-6 * p.f_hz)
        best = Mac(p.psi, sol.psi.col(j));
    EXPECT_GT(best, 1.0 - 1e-10) << p.f_hz;
    // Phase convention: the largest entry is real and positive.
    Eigen::Index big = 0;
    p.psi.cwiseAbs().maxCoeff(&big);
    EXPECT_NEAR(p.psi[big].imag(), 0.0, 1e-14);
    EXPECT_GT(p.psi[big].real(), 0.0);
  }
}

TEST(TipPatterns, ARankThreeTipMapReproducesEveryPatternExactly) {
  const ChainModel model = testing::DroopRein();
  const FitData data = testing::MakeSyntheticFitData(model, 0.0);
  const TipReproduction t = ReproduceTipPatterns(model, MeasuredTipPatterns(data));
  EXPECT_EQ(t.rank, 3);
  EXPECT_TRUE(t.spans_all);
  ASSERT_EQ(t.residual.size(), data.modes.size());
  // A projection onto the whole space: the residual is rounding of a unit vector.
  for (double r : t.residual) EXPECT_LT(r, 1e-13);
  // X reproduces the pattern: G X = psi.
  const auto patterns = MeasuredTipPatterns(data);
  for (size_t k = 0; k < patterns.size(); ++k) EXPECT_LT((t.G.cast<cd>() * t.X[k] - patterns[k].psi).norm(), 1e-13);
}

TEST(TipPatterns, APlanarChainCannotReproduceMotionAcrossItsPlane) {
  // Only rotations about y: P moves in the xz plane, G has rank 2, and the share of a pattern
  // along y is what no X can produce: the residual is |psi_y| / |psi| exactly.
  ChainModel planar = testing::DroopRein();
  planar.dofs.erase(planar.dofs.begin() + 3);  // zeta (about x)
  planar.dofs.erase(planar.dofs.begin() + 2);  // alpha (about z)
  FitData layout = testing::MakeSyntheticFitData(testing::DroopRein(), 0.0);
  layout.modes.clear();
  layout.modes.push_back(ModeWithPattern(Eigen::Vector3cd(1.0, 0.0, 0.5), cd(0, 3), layout));
  layout.modes.push_back(ModeWithPattern(Eigen::Vector3cd(0.6, 0.8, 0.0), cd(1, 2), layout));
  layout.modes.push_back(ModeWithPattern(Eigen::Vector3cd(cd(0.2, 0.1), cd(0.9, -0.3), 0.1), cd(2, 1), layout));
  const auto patterns = MeasuredTipPatterns(layout);
  const TipReproduction t = ReproduceTipPatterns(planar, patterns);
  EXPECT_EQ(t.rank, 2);
  EXPECT_FALSE(t.spans_all);
  ASSERT_EQ(t.residual.size(), 3u);
  for (size_t k = 0; k < 3; ++k) EXPECT_NEAR(t.residual[k], std::abs(patterns[k].psi[1]), 1e-12) << k;
  EXPECT_NEAR(t.residual[0], 0.0, 1e-12);
  EXPECT_NEAR(t.residual[1], 0.8, 1e-12);
  EXPECT_EQ(t.worst_residual, *std::max_element(t.residual.begin(), t.residual.end()));
}

TEST(TipPatterns, OneExcitationGivesTheColumnAndNoRankRatio) {
  FitData d = testing::MakeSyntheticFitData(testing::DroopRein(), 0.0);
  const Eigen::Vector3cd psi(cd(1, 0.2), cd(-0.3, 0.1), cd(0.05, 0));
  d.modes = {ModeWithPattern(psi, cd(0.5, 2), d)};
  // Keep the x-impact channels only.
  FitData x = d;
  x.channels.erase(x.channels.begin() + 3, x.channels.end());
  x.modes[0].residues.conservativeResize(3);
  const auto p = MeasuredTipPatterns(x);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].excitations, 1);
  EXPECT_EQ(p[0].rank_one_ratio, 0.0);
  EXPECT_GT(Mac(p[0].psi, psi), 1.0 - 1e-14);
}

TEST(TipPatterns, OnlyResponsesMeasuredForEveryExcitationAreUsed) {
  FitData d = testing::MakeSyntheticFitData(testing::DroopRein(), 0.0);
  // Drop Hzy: z is then measured for the x impact only, and the block has rows x and y.
  d.channels.erase(d.channels.begin() + 5);
  for (auto& m : d.modes) m.residues.conservativeResize(5);
  const auto p = MeasuredTipPatterns(d);
  ASSERT_FALSE(p.empty());
  EXPECT_EQ(p[0].responses, (std::vector<int>{0, 1}));
  EXPECT_EQ(p[0].psi.size(), 2);
  const TipReproduction t = ReproduceTipPatterns(testing::DroopRein(), p);
  EXPECT_EQ(t.num_responses, 2);
  EXPECT_EQ(t.rank, 2);
  EXPECT_TRUE(t.spans_all);
}

TEST(TipPatterns, AModeWithoutResiduesHasNoPatternAndANanResidual) {
  FitData d = testing::MakeSyntheticFitData(testing::DroopRein(), 0.0);
  d.modes.resize(1);
  d.modes[0].residues.setZero();
  const auto p = MeasuredTipPatterns(d);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].psi.size(), 0);
  const TipReproduction t = ReproduceTipPatterns(testing::DroopRein(), p);
  ASSERT_EQ(t.residual.size(), 1u);
  EXPECT_TRUE(std::isnan(t.residual[0]));
  EXPECT_EQ(t.worst_residual, 0.0);
}

}  // namespace
}  // namespace identify
