#include "identify/report/compare_report.hpp"

#include <gtest/gtest.h>

#include "identify/report/html_report.hpp"
#include "support/synthetic_fit_data.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

ChainModel Variant(const std::string& name) { return LoadChainModelOrThrow(testing::SourcePath("models/variants/" + name + ".json")); }

// One small comparison shared by the tests: two chains on the shipped model's own receptance.
struct Fixture {
  FitData data = testing::MakeSyntheticFitData(testing::DroopRein(), 0.01, 5);
  std::vector<std::string> paths = {"models/variants/chain4_rigid_crossbeam.json", "models/variants/chain5_paper.json"};
  Comparison comparison;
  CompareRun run;
  Fixture() {
    CompareOptions o;
    o.fit.starts = 2;
    o.max_band_folds = 3;
    comparison = CompareModels({Variant("chain4_rigid_crossbeam"), Variant("chain5_paper")},
                               {"chain4_rigid_crossbeam", "chain5_paper"}, data, o, nullptr);
    run.model_paths = paths;
    run.frf_path = "synthetic.csv";
    run.command = "identify compare ...";
    run.data = &data;
    run.comparison = &comparison;
    run.options = o;
  }
};

const Fixture& Shared() {
  static const Fixture f;
  return f;
}

TEST(CompareReport, TextHasTheRankingTheRecommendationAndStepTwo) {
  const Fixture& f = Shared();
  const std::string t = CompareResultText(f.run);
  for (const char* part : {"identify compare: 2 chains against synthetic.csv", "ranking (misfit", "rank  model",
                           "recommendation: Keep chain5_paper (10 parameters)", "misfit per channel (in sample):",
                           "held-out misfit per cut", "(1) fit x-impacts, predict y-impacts", "how the ranking was made:",
                           "N_eff", "step (ii) of the paper", "every chain's G has rank 3", "time:"})
    EXPECT_NE(t.find(part), std::string::npos) << part << "\n" << t;
  // Best first: chain5 on the line of rank 1.
  const size_t first = t.find("     1  ");
  ASSERT_NE(first, std::string::npos);
  EXPECT_EQ(t.compare(first + 8, 12, "chain5_paper"), 0) << t.substr(first, 80);
}

TEST(CompareReport, JsonHasTheFieldsOfTheIssue) {
  const Fixture& f = Shared();
  const nlohmann::json j = CompareResultJson(f.run);
  ASSERT_EQ(j["ranking"].size(), 2u);
  const auto& top = j["ranking"][0];
  EXPECT_EQ(top["model"], "models/variants/chain5_paper.json");
  EXPECT_EQ(top["rank"], 1);
  EXPECT_EQ(top["parameters"], 10);
  for (const char* key : {"aic", "bic", "heldout_misfit", "heldout_loss", "misfit", "misfit_channels", "identifiable",
                          "worst_interval", "starts", "verdict", "tier", "heldout", "tip_pattern", "fitted_parameters"})
    EXPECT_TRUE(top.contains(key)) << key;
  EXPECT_TRUE(top["aic"].is_number());
  EXPECT_TRUE(top["identifiable"].is_boolean());
  EXPECT_TRUE(top["vs_reference"].is_null() || top["vs_reference"].contains("p_value"));
  EXPECT_EQ(j["ranking"][1]["model"], "models/variants/chain4_rigid_crossbeam.json");
  EXPECT_TRUE(j["ranking"][1]["vs_reference"]["p_value"].is_number());
  EXPECT_EQ(j["recommendation"].get<std::string>().rfind("Keep chain5_paper", 0), 0u);
  EXPECT_EQ(j["splits"].size(), 2u + 3u);
  EXPECT_TRUE(j["statistics"]["effective_residuals"].is_number());
  EXPECT_EQ(j["tip_patterns"]["chains"].size(), 2u);
  EXPECT_EQ(j["tip_patterns"]["modes"].size(), f.data.modes.size());
}

TEST(CompareReport, DocumentFollowsTheReportSchema) {
  const Fixture& f = Shared();
  const nlohmann::json doc = CompareReportDocument(f.run);
  Diagnostics d;
  EXPECT_TRUE(ValidateReportDocument(doc, &d)) << d.ToString();
  std::vector<std::string> ids;
  for (const auto& s : doc["sections"]) ids.push_back(s["id"]);
  for (const char* id : {"summary", "recommendation", "ranking", "misfit-bars", "channels", "heldout", "parameters-1",
                         "statistics", "tip-patterns", "output"})
    EXPECT_NE(std::find(ids.begin(), ids.end(), id), ids.end()) << id;
}

TEST(CompareReport, PatternsOnlyShowsStepTwoAlone) {
  const Fixture& f = Shared();
  const Comparison patterns = CompareTipPatterns({Variant("chain4_rigid_crossbeam"), Variant("chain5_paper")},
                                                 {"chain4_rigid_crossbeam", "chain5_paper"}, f.data);
  CompareRun run = f.run;
  run.comparison = &patterns;
  run.patterns_only = true;
  const std::string t = CompareResultText(run);
  EXPECT_NE(t.find("step (ii) of the paper"), std::string::npos);
  EXPECT_EQ(t.find("ranking"), std::string::npos);
  const nlohmann::json j = CompareResultJson(run);
  EXPECT_TRUE(j["ranking"].empty());
  EXPECT_TRUE(j["recommendation"].is_null());
  Diagnostics d;
  EXPECT_TRUE(ValidateReportDocument(CompareReportDocument(run), &d)) << d.ToString();
}

}  // namespace
}  // namespace identify
