#include "identify/compare/compare.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "identify/estimation/modal_estimation.hpp"
#include "identify/fit/fit_data.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/model/parameters.hpp"
#include "support/synthetic_fit_data.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using testing::Variant;

// A machine of known truth: a variant with its parameters set (the truth is not the start).
ChainModel WithValues(ChainModel m, const std::vector<std::pair<std::string, double>>& values) {
  auto params = ListParameters(m);
  Eigen::VectorXd v = StartValues(params);
  for (const auto& [name, value] : values) v[FindParameter(params, name)] = value;
  return WithParameterValues(m, params, v);
}

const std::vector<std::pair<std::string, double>> kFive = {
    {"k_theta", 1.15e11}, {"b_theta", 1.5e7}, {"k_beta", 3.7e9},  {"b_beta", 2.8e6},   {"k_alpha", 4.0e8},
    {"b_alpha", 1.07e5},  {"k_zeta", 1.8e9},  {"b_zeta", 1.67e5}, {"k_gamma", 1.16e9}, {"b_gamma", 2.05e5}};

std::vector<std::string> Order(const Comparison& c) {
  std::vector<std::string> out;
  for (const auto& r : c.ranking.order) out.push_back(c.models[static_cast<size_t>(r.index)].label);
  return out;
}

CompareOptions Quick() {
  CompareOptions o;
  o.fit.starts = 4;
  o.max_band_folds = 5;
  return o;
}

TEST(Compare, OnDataOfTheFiveRotationChainItWinsOverAReductionAndAnExtension) {
  const ChainModel truth = WithValues(Variant("chain5_paper"), kFive);
  const FitData data = testing::MakeSyntheticFitData(truth, 0.01, 11);
  const std::vector<ChainModel> models = {Variant("chain4_rigid_crossbeam"), Variant("chain5_paper"),
                                          Variant("chain6_saddle_rx")};
  const Comparison c = CompareModels(models, {"four", "five", "six"}, data, Quick(), nullptr);
  ASSERT_EQ(c.models.size(), 3u);
  EXPECT_EQ(c.splits.size(), 2u + 5u);
  EXPECT_EQ(Order(c).front(), "five") << c.ranking.recommendation;
  const ModelComparison& five = c.models[1];
  EXPECT_TRUE(five.identifiable);
  EXPECT_EQ(five.parameters, 10);
  // The reduction predicts significantly worse, the extension's extra rotation is undetermined.
  for (const auto& r : c.ranking.order) {
    if (c.models[static_cast<size_t>(r.index)].label == "four") {
      EXPECT_EQ(r.tier, RankTier::kWorsePrediction);
    }
    if (c.models[static_cast<size_t>(r.index)].label == "six") {
      EXPECT_NE(r.tier, RankTier::kSupported);
    }
  }
  EXPECT_EQ(c.ranking.recommendation.rfind("Keep five (10 parameters)", 0), 0u) << c.ranking.recommendation;
  // Every held-out fit ran, and the nested extension fits at least as well as the chain it holds.
  for (const auto& m : c.models) {
    ASSERT_EQ(m.heldout.size(), c.splits.size());
    for (const auto& h : m.heldout) EXPECT_TRUE(h.ok);
  }
  // (within the 1 % the fit counts as the same optimum: at its upper bound the extra rotation is
  // not quite rigid).
  EXPECT_LE(c.models[2].fit.objective, c.models[1].fit.objective * 1.01);
  // White noise: the residuals of the best fit are nearly independent.
  EXPECT_LT(c.correlation.tau, 1.5);
  EXPECT_GT(c.correlation.n_eff, 0.5 * c.correlation.n);
}

TEST(Compare, OnDataWithAnExtraRotationTheChainThatHasItWins) {
  auto six = kFive;
  six.push_back({"k_saddle_rx", 3.3e9});
  six.push_back({"b_saddle_rx", 6.8e5});
  const ChainModel truth = WithValues(Variant("chain6_saddle_rx"), six);
  const FitData data = testing::MakeSyntheticFitData(truth, 0.01, 12);
  ASSERT_EQ(data.modes.size(), 6u);
  const std::vector<ChainModel> models = {Variant("chain5_paper"), Variant("chain6_saddle_rx"),
                                          Variant("chain6_saddle_z")};
  const Comparison c = CompareModels(models, {"five", "six rx", "six z"}, data, Quick(), nullptr);
  EXPECT_EQ(Order(c).front(), "six rx") << c.ranking.recommendation;
  EXPECT_EQ(c.ranking.order.front().tier, RankTier::kSupported);
  for (size_t k = 1; k < c.ranking.order.size(); ++k) EXPECT_EQ(c.ranking.order[k].tier, RankTier::kWorsePrediction);
  EXPECT_GT(c.models[0].unpaired_modes, 0);  // five rotations cannot make six modes
}

TEST(Compare, TipPatternsAloneNeedNoFit) {
  const FitData data = testing::MakeSyntheticFitData(testing::DroopRein(), 0.0);
  const Comparison c =
      CompareTipPatterns({Variant("chain3_rigid_spindle"), Variant("chain5_paper")}, {"three", "five"}, data);
  ASSERT_EQ(c.models.size(), 2u);
  EXPECT_EQ(c.patterns.size(), data.modes.size());
  EXPECT_EQ(c.models[0].parameters, 6);
  EXPECT_FALSE(c.models[0].fit.ok());
  for (const auto& m : c.models) EXPECT_TRUE(m.tip.spans_all);
}

TEST(Compare, OptionsSayWhichRuleTheyBreak) {
  CompareOptions o;
  EXPECT_EQ(o.Validate(), "");
  EXPECT_EQ(o.fit.starts, kCompareStarts);
  o.max_band_folds = 1;
  EXPECT_EQ(o.Validate(), "max_band_folds = 1: expected 0 (none) or at least 2");
  o = {};
  o.alpha = 0.7;
  EXPECT_EQ(o.Validate(), "alpha = 0.7: expected a significance level in (0, 0.5)");
}

TEST(Compare, StandardisedResidualsAreZeroAtTheTruthOfExactData) {
  const ChainModel truth = WithValues(Variant("chain5_paper"), kFive);
  const FitData data = testing::MakeSyntheticFitData(truth, 0.0);
  const Eigen::MatrixXcd e = StandardisedResiduals(truth, data, StartValues(ListParameters(truth)));
  ASSERT_EQ(e.rows(), data.num_lines());
  ASSERT_EQ(e.cols(), data.num_channels());
  // sigma is 1e-6 of the level: the residuals are rounding of H over that.
  EXPECT_LT(e.cwiseAbs().maxCoeff(), 1e-6);
}

// The acceptance figures on the shipped measurements (a subset of the variants, to keep the
// test short; `identify compare models/variants/*.json ...` runs all six).
struct ShippedCase {
  const char* dataset;
  std::vector<const char*> variants;
  const char* winner;
  std::vector<const char*> says = {};  ///< phrases the recommendation must hold
};

class ShippedData : public ::testing::TestWithParam<ShippedCase> {};

TEST_P(ShippedData, TheChainWithTheMachinesDofsRanksFirst) {
  const ShippedCase& k = GetParam();
  const std::string path = testing::SourcePath(std::string("measurements/") + k.dataset + "/frf.csv");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is not in this checkout";
  Diagnostics d;
  const FrfData measured = ToReceptance(*ReadFrfFile(path, &d));
  std::vector<ChainModel> models;
  std::vector<std::string> labels;
  for (const char* v : k.variants) models.push_back(Variant(v)), labels.push_back(v);
  FitData data = *PrepareFitData(measured, models[0], {}, &d);
  ModalEstimationOptions eo;
  eo.band_lo_hz = data.band_lo_hz;
  eo.band_hi_hz = data.band_hi_hz;
  const ModalEstimate estimate = EstimateModes(measured, eo);
  ASSERT_TRUE(estimate.ok());
  AttachMeasuredModes(estimate, &data);
  CompareOptions o;
  o.fit.starts = 8;
  const Comparison c = CompareModels(models, labels, data, o, nullptr);
  EXPECT_EQ(Order(c).front(), k.winner) << c.ranking.recommendation;
  EXPECT_EQ(c.ranking.order.front().tier, RankTier::kSupported) << c.ranking.recommendation;
  EXPECT_EQ(c.ranking.recommendation.rfind(std::string("Keep ") + k.winner, 0), 0u) << c.ranking.recommendation;
  // Every other chain loses on prediction or identifiability.
  for (size_t i = 1; i < c.ranking.order.size(); ++i) EXPECT_NE(c.ranking.order[i].tier, RankTier::kSupported);
  for (const char* phrase : k.says)
    EXPECT_NE(c.ranking.recommendation.find(phrase), std::string::npos) << phrase << "\n" << c.ranking.recommendation;
}

INSTANTIATE_TEST_SUITE_P(
    Figures, ShippedData,
    ::testing::Values(ShippedCase{"droop_rein",
                                  {"chain4_rigid_crossbeam", "chain5_paper", "chain6_saddle_rx"},
                                  "chain5_paper",
                                  // the reduction loses on misfit, the extension on identifiability
                                  {"the simpler chain4_rigid_crossbeam fits worse in sample (misfit",
                                   "the richer chain6_saddle_rx", "not identifiable"}},
                      ShippedCase{"effects/extra_rotation",
                                  {"chain5_paper", "chain6_saddle_z", "chain6_saddle_rx"},
                                  "chain6_saddle_rx"},
                      ShippedCase{"effects/extra_translation",
                                  {"chain5_paper", "chain6_saddle_rx", "chain6_saddle_z"},
                                  "chain6_saddle_z"}),
    [](const ::testing::TestParamInfo<ShippedCase>& info) {
      std::string n = info.param.dataset;
      for (char& ch : n)
        if (ch == '/') ch = '_';
      return n;
    });

}  // namespace
}  // namespace identify
