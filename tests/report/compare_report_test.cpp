#include "identify/report/compare_report.hpp"

#include <gtest/gtest.h>

#include "identify/report/html_report.hpp"
#include "report/compare_demo.hpp"
#include "support/synthetic_fit_data.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

ChainModel Variant(const std::string& name) {
  return LoadChainModelOrThrow(testing::SourcePath("models/variants/" + name + ".json"));
}

// One small comparison shared by the tests (compare_demo.hpp).
using Fixture = testing::CompareDemo;

const Fixture& Shared() {
  static const Fixture f;
  return f;
}

TEST(CompareReport, TextHasTheRankingTheRecommendationAndStepTwo) {
  const Fixture& f = Shared();
  const std::string t = CompareResultText(f.run);
  for (const char* part :
       {"identify compare: 2 chains against synthetic.csv", "ranking (misfit", "rank  model",
        "recommendation: Keep chain5_paper (10 parameters)",
        "misfit per channel (in sample):", "held-out misfit per cut", "(1) fit x-impacts, predict y-impacts",
        "how the ranking was made:", "N_eff", "step (ii) of the paper", "every chain's G has rank 3", "time:"})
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
  for (const char* id : {"summary", "recommendation", "ranking", "misfit-bars", "frf-1", "frf-2", "channels", "heldout",
                         "parameters-1", "statistics", "tip-patterns", "output"})
    EXPECT_NE(std::find(ids.begin(), ids.end(), id), ids.end()) << id;
}

const nlohmann::json& SectionOf(const nlohmann::json& doc, const std::string& id) {
  for (const auto& s : doc["sections"])
    if (s["id"] == id) return s;
  static const nlohmann::json none;
  return none;
}

// The plots hold this run's numbers (6 significant digits, as the document rounds them): the
// bars the misfits of the comparison, the overlays the measured H and each chain's own fit.
TEST(CompareReport, PlotsHoldTheRunsData) {
  const Fixture& f = Shared();
  const Comparison& c = f.comparison;
  const nlohmann::json doc = CompareReportDocument(f.run);
  const nlohmann::json& bars = SectionOf(doc, "misfit-bars");
  ASSERT_EQ(bars["series"].size(), 2u);
  for (size_t i = 0; i < c.models.size(); ++i) {
    EXPECT_NEAR(bars["series"][0]["values"][i].get<double>(), 100 * c.models[i].fit.misfit_total, 1e-5 * 100);
    EXPECT_NEAR(bars["series"][1]["values"][i].get<double>(), 100 * c.models[i].heldout_misfit, 1e-5 * 100);
  }
  EXPECT_EQ(bars["highlight"], c.ranking.order.front().index);
  auto near = [](const nlohmann::json& a, double b) {
    return std::abs(a.get<double>() - b) <= 1e-5 * std::abs(b) + 1e-300;
  };
  for (size_t k = 0; k < c.ranking.order.size(); ++k) {
    const ModelComparison& m = c.models[static_cast<size_t>(c.ranking.order[k].index)];
    const nlohmann::json& s = SectionOf(doc, "frf-" + std::to_string(k + 1));
    ASSERT_EQ(s["type"], "frf_overlay");
    ASSERT_EQ(s["freq_hz"].size(), static_cast<size_t>(f.data.num_lines()));
    ASSERT_EQ(s["channels"].size(), static_cast<size_t>(f.data.num_channels()));
    const Eigen::MatrixXcd H = FittedReceptance(m.fit.fitted_model, f.data, m.fit.values);
    for (int ch = 0; ch < f.data.num_channels(); ++ch) {
      const auto& channel = s["channels"][static_cast<size_t>(ch)];
      EXPECT_EQ(channel["name"], f.data.channels[static_cast<size_t>(ch)].name);
      ASSERT_EQ(channel["curves"].size(), 2u);
      EXPECT_EQ(channel["curves"][1]["label"], m.label);
      for (int l = 0; l < f.data.num_lines(); l += 37) {
        const auto u = static_cast<size_t>(l);
        EXPECT_TRUE(near(s["freq_hz"][u], f.data.f_hz[l]));
        EXPECT_TRUE(near(channel["curves"][0]["re"][u], f.data.channels[static_cast<size_t>(ch)].H[l].real()));
        EXPECT_TRUE(near(channel["curves"][0]["im"][u], f.data.channels[static_cast<size_t>(ch)].H[l].imag()));
        EXPECT_TRUE(near(channel["curves"][1]["re"][u], H(l, ch).real())) << m.label << " line " << l;
        EXPECT_TRUE(near(channel["curves"][1]["im"][u], H(l, ch).imag())) << m.label << " line " << l;
      }
    }
  }
  // The two chains' fits differ (the overlays are not one curve drawn twice).
  EXPECT_NE(SectionOf(doc, "frf-1")["channels"][0]["curves"][1]["re"],
            SectionOf(doc, "frf-2")["channels"][0]["curves"][1]["re"]);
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
