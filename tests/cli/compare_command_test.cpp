#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "identify/cli/cli.hpp"
#include "support/run_cli.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using testing::CliRun;
using testing::RunIdentify;
using testing::SourcePath;

std::vector<std::string> Variants() {
  std::vector<std::string> v;
  for (const char* n : {"chain3_rigid_spindle", "chain4_rigid_crossbeam", "chain5_paper", "chain6_saddle_z",
                        "chain6_column_twist", "chain6_saddle_rx"})
    v.push_back(SourcePath(std::string("models/variants/") + n + ".json"));
  return v;
}

TEST(CompareCommand, PatternsOnlyOnTheShippedVariants) {
  std::vector<std::string> args = {"compare", "--patterns-only"};
  for (const auto& v : Variants()) args.push_back(v);
  args.push_back(SourcePath("measurements/droop_rein/frf.csv"));
  const CliRun r = RunIdentify(args);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("identify compare: 6 chains"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("5 measured modes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("every chain's G has rank 3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[6] chain6_saddle_rx"), std::string::npos) << r.out;
}

TEST(CompareCommand, JsonOfTwoChains) {
  const CliRun r =
      RunIdentify({"compare", SourcePath("models/variants/chain5_paper.json"),
                   SourcePath("models/variants/chain4_rigid_crossbeam.json"),
                   SourcePath("measurements/droop_rein/frf.csv"), "--json", "--starts", "2", "--folds", "3"});
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["ranking"].size(), 2u);
  EXPECT_EQ(j["ranking"][0]["model"], SourcePath("models/variants/chain5_paper.json"));
  EXPECT_EQ(j["ranking"][0]["label"], "chain5_paper");
  EXPECT_EQ(j["splits"].size(), 2u + 3u);
  EXPECT_EQ(j["recommendation"].get<std::string>().rfind("Keep chain5_paper", 0), 0u) << j["recommendation"];
  EXPECT_TRUE(j["written"].empty());
}

TEST(CompareCommand, OutFolderHoldsTheJsonDocumentAndTheReport) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "identify_compare_out_test";
  std::filesystem::remove_all(dir);
  const std::vector<std::string> base = {"compare",
                                         SourcePath("models/variants/chain5_paper.json"),
                                         SourcePath("models/variants/chain4_rigid_crossbeam.json"),
                                         SourcePath("measurements/droop_rein/frf.csv"),
                                         "--starts",
                                         "2",
                                         "--folds",
                                         "3"};
  std::vector<std::string> args = base;
  for (const char* a : {"-o", dir.c_str(), "--json"}) args.push_back(a);
  const CliRun r = RunIdentify(args);
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  const auto printed = nlohmann::json::parse(r.out);
  std::ifstream in(dir / "comparison.json");
  ASSERT_TRUE(in) << "no comparison.json";
  const auto saved = nlohmann::json::parse(in);
  // The file is the printed document without the run's list of written files.
  EXPECT_EQ(saved["ranking"], printed["ranking"]);
  EXPECT_EQ(saved["recommendation"], printed["recommendation"]);
  EXPECT_FALSE(saved.contains("written"));
  const bool report = std::filesystem::exists(dir / "report.html");
  EXPECT_EQ(printed["written"].size(), report ? 2u : 1u) << printed["written"];
  EXPECT_EQ(printed["written"][0], (dir / "comparison.json").string());

  // --no-report: the JSON document alone; --report PATH: the report there instead.
  std::filesystem::remove_all(dir);
  args = base;
  for (const char* a : {"-o", dir.c_str(), "--no-report"}) args.push_back(a);
  const CliRun no_report = RunIdentify(args);
  ASSERT_EQ(no_report.status, 0) << no_report.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "comparison.json"));
  EXPECT_FALSE(std::filesystem::exists(dir / "report.html"));
  EXPECT_NE(no_report.out.find("wrote: " + (dir / "comparison.json").string()), std::string::npos) << no_report.out;
  args.push_back("--report");
  args.push_back((dir / "x.html").string());
  EXPECT_EQ(RunIdentify(args).status, 2);  // --report and --no-report
  std::filesystem::remove_all(dir);
}

TEST(CompareCommand, TooFewFilesIsExitTwo) {
  const CliRun r =
      RunIdentify({"compare", SourcePath("models/droop_rein.json"), SourcePath("measurements/droop_rein/frf.csv")});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("error: field 'FILES'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("expected two or more model files and then the FRF file, found 2 files"), std::string::npos)
      << r.err;
}

TEST(CompareCommand, AModelOfAnotherMeasurementPointIsExitTwo) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "identify_compare_test";
  std::filesystem::create_directories(dir);
  std::ifstream in(SourcePath("models/droop_rein.json"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string from = "\"position\": [2.120, 0.340, 2.700]";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "\"position\": [2.120, 0.340, 2.500]");
  const std::string moved = (dir / "moved_p.json").string();
  std::ofstream(moved) << text;
  const CliRun r = RunIdentify(
      {"compare", SourcePath("models/droop_rein.json"), moved, SourcePath("measurements/droop_rein/frf.csv")});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(moved + ": error: field 'measurement_point': the measurement point is at (2.12, 0.34, 2.5) m"),
            std::string::npos)
      << r.err;
  std::filesystem::remove_all(dir);
}

TEST(CompareCommand, BadFilesAndOptionsAreExitTwo) {
  const std::string a = SourcePath("models/variants/chain5_paper.json"),
                    b = SourcePath("models/variants/chain4_rigid_crossbeam.json");
  const CliRun missing = RunIdentify({"compare", a, b, "/nonexistent.csv"});
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.err.find("/nonexistent.csv"), std::string::npos) << missing.err;
  const CliRun bad_model =
      RunIdentify({"compare", a, "/nonexistent.json", SourcePath("measurements/droop_rein/frf.csv")});
  EXPECT_EQ(bad_model.status, 2);
  EXPECT_NE(bad_model.err.find("/nonexistent.json: error: cannot open for reading"), std::string::npos)
      << bad_model.err;
  const CliRun folds = RunIdentify({"compare", a, b, SourcePath("measurements/droop_rein/frf.csv"), "--folds", "1"});
  EXPECT_EQ(folds.status, 2);
  EXPECT_NE(folds.err.find("--folds 1 leaves nothing to fit"), std::string::npos) << folds.err;
  const CliRun over = RunIdentify({"compare", a, b, SourcePath("measurements/droop_rein/frf.csv"), "--report", a});
  EXPECT_EQ(over.status, 2);
}

}  // namespace
}  // namespace identify
