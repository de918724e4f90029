#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "support/cli_files.hpp"
#include "support/run_cli.hpp"

namespace identify {
namespace {

using nlohmann::json;
using testing::RunIdentify;
using testing::TempDir;

const std::string kDroopRein = IDENTIFY_SOURCE_DIR "/models/droop_rein.json";
const std::string kDroopReinFrf = IDENTIFY_SOURCE_DIR "/measurements/droop_rein/frf.csv";

// A 100 kg body on two translations at P: x at 40 Hz, y at 55 Hz, 3 % damping (G = 1/(k - m w^2 + i b w)).
json TwoTranslations() {
  const double m = 100, wx = 2 * M_PI * 40, wy = 2 * M_PI * 55;
  return testing::OneBodyModel(
      {testing::Translation("x", {1, 0, 0}, testing::Fixed(m * wx * wx), testing::Fixed(2 * 0.03 * m * wx)),
       testing::Translation("y", {0, 1, 0}, testing::Fixed(m * wy * wy), testing::Fixed(2 * 0.03 * m * wy))});
}

std::vector<std::string> Args(const std::string& model, std::vector<std::string> extra) {
  std::vector<std::string> a = {"stability", model,         "--teeth", "4",          "--kt", "7e8",      "--kr",
                                "0.3",       "--entry-deg", "0",       "--exit-deg", "180",  "--speeds", "200:3000"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

TEST(StabilityCommand, PrintsTheLobesAsJsonWithTheClosedFormMinimum) {
  TempDir dir;
  const std::string model = testing::WriteModel(dir / "two.json", TwoTranslations());
  const auto r = RunIdentify(Args(model, {"--points", "300", "--json"}));
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  const json j = json::parse(r.out);
  for (const char* key :
       {"method", "teeth", "kt", "kr", "entry_deg", "exit_deg", "lobes", "min_depth_mm", "best_speeds"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["method"], "zoa");
  ASSERT_EQ(j["lobes"].size(), 300u);
  for (const char* key : {"rpm", "depth_mm", "depth_lo_mm", "depth_hi_mm", "chatter_hz", "lobe"})
    EXPECT_TRUE(j["lobes"][0].contains(key)) << key;
  // The x mode alone would give 8 k zeta (1 + zeta) / (N Kt Kr) in slotting; the y mode, coupled to x
  // through the directional coefficients, can only lower it. No covariance: no band.
  const double kx = 100 * std::pow(2 * M_PI * 40, 2);
  const double x_only = 8 * kx * 0.03 * 1.03 / (4 * 7e8 * 0.3);
  EXPECT_LT(j["min_depth_mm"].get<double>(), 1e3 * x_only);
  EXPECT_GT(j["min_depth_mm"].get<double>(), 0.1 * 1e3 * x_only);
  EXPECT_TRUE(j["lobes"][0]["depth_lo_mm"].is_null());
  EXPECT_FALSE(j["band"]["present"].get<bool>());
}

TEST(StabilityCommand, WritesLobesCsvAndTheReportIntoTheOutputFolder) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();  // it checks the report it writes
  TempDir dir;
  const std::string model = testing::WriteModel(dir / "two.json", TwoTranslations());
  const auto r = RunIdentify(Args(model, {"--points", "50", "-o", dir / "out"}));
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("stable pockets"), std::string::npos);
  const std::string csv = testing::ReadText(dir / "out/lobes.csv");
  EXPECT_NE(csv.find("rpm,depth_mm,depth_lo_mm,depth_hi_mm,chatter_hz,lobe"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "out/report.html"));
  EXPECT_NE(testing::ReadText(dir / "out/report.html").find("\"lobes\""), std::string::npos);
}

TEST(StabilityCommand, BadInputNamesTheOptionAndExitsTwo) {
  TempDir dir;
  const std::string model = testing::WriteModel(dir / "two.json", TwoTranslations());
  json no_point = TwoTranslations();
  no_point.erase("measurement_point");
  const std::string without_p = testing::WriteModel(dir / "no_p.json", no_point);
  struct Case {
    std::vector<std::string> args;
    std::string field;
  };
  const std::vector<Case> cases = {
      {{"stability", model, "--teeth", "0", "--kt", "7e8", "--kr", "0.3", "--entry-deg", "0", "--exit-deg", "180",
        "--speeds", "200:3000"},
       "--teeth"},
      {{"stability", model, "--teeth", "2", "--kt", "0", "--kr", "0.3", "--entry-deg", "0", "--exit-deg", "180",
        "--speeds", "200:3000"},
       "--kt"},
      {{"stability", model, "--teeth", "2", "--kt", "7e8", "--kr", "0.3", "--entry-deg", "90", "--exit-deg", "90",
        "--speeds", "200:3000"},
       "--entry-deg"},
      {{"stability", model, "--teeth", "2", "--kt", "7e8", "--kr", "0.3", "--entry-deg", "0", "--exit-deg", "200",
        "--speeds", "200:3000"},
       "--exit-deg"},
      {{"stability", model, "--teeth", "2", "--kt", "7e8", "--kr", "0.3", "--entry-deg", "0", "--exit-deg", "180",
        "--speeds", "3000:200"},
       "--speeds"},
      {{"stability", without_p, "--teeth", "2", "--kt", "7e8", "--kr", "0.3", "--entry-deg", "0", "--exit-deg", "180",
        "--speeds", "200:3000"},
       "measurement_point"},
  };
  for (const Case& c : cases) {
    auto args = c.args;
    args.push_back("--json");
    const auto r = RunIdentify(args);
    EXPECT_EQ(r.status, 2) << c.field << ": " << r.out;
    const json j = json::parse(r.out, nullptr, false);
    ASSERT_TRUE(j.contains("error")) << r.out;
    EXPECT_EQ(j["error"]["field"], c.field) << r.out;
    const auto plain = RunIdentify(c.args);
    EXPECT_EQ(plain.status, 2);
    EXPECT_NE(plain.err.find(c.field), std::string::npos) << plain.err;
  }
}

TEST(StabilityCommand, NeverOverwritesAnInput) {
  TempDir dir;
  const std::string model = testing::WriteModel(dir / "two.json", TwoTranslations());
  const std::string before = testing::ReadText(model);
  const auto r = RunIdentify(Args(model, {"--report", model}));
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_EQ(testing::ReadText(model), before);
}

TEST(StabilityCommand, OfTheFittedMachineHasABandAndTheMeasuredLobesBeside) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();  // the main job writes its report
  // The main job on the shipped data, then its fitted model's lobes with the measured FRFs.
  TempDir dir;
  const auto fit = RunIdentify({kDroopRein, kDroopReinFrf, "-o", dir / "fit", "--json"});
  ASSERT_EQ(fit.status, 0) << fit.err;
  const auto r = RunIdentify({"stability",   dir / "fit/fitted_model.json",
                              "--teeth",     "4",
                              "--kt",        "7e8",
                              "--kr",        "0.3",
                              "--entry-deg", "0",
                              "--exit-deg",  "180",
                              "--speeds",    "500:6000",
                              "--points",    "200",
                              "--frf",       kDroopReinFrf,
                              "--json",      "-o",
                              dir / "st"});
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  const json j = json::parse(r.out);
  EXPECT_TRUE(j["band"]["present"].get<bool>()) << j["band"];
  EXPECT_GT(j["band"]["parameters"].get<int>(), 0);
  int with_band = 0;
  for (const auto& row : j["lobes"]) {
    if (row["depth_lo_mm"].is_null()) continue;
    ++with_band;
    EXPECT_LE(row["depth_lo_mm"].get<double>(), row["depth_mm"].get<double>());
    EXPECT_GE(row["depth_hi_mm"].get<double>(), row["depth_mm"].get<double>());
  }
  EXPECT_GT(with_band, 150);
  ASSERT_TRUE(j.contains("measured"));
  EXPECT_EQ(j["measured"]["lobes"].size(), 200u);
  EXPECT_TRUE(j.contains("disagreements"));
  EXPECT_TRUE(std::filesystem::exists(dir / "st/report.html"));
  std::printf("fitted machine: min depth %.4g mm (measured FRFs %.4g mm), %zu speed ranges outside the band\n",
              j["min_depth_mm"].get<double>(), j["measured"]["min_depth_mm"].get<double>(), j["disagreements"].size());
}

TEST(StabilityCommand, HelpStatesTheConventions) {
  const auto r = RunIdentify({"stability", "--help"});
  EXPECT_EQ(r.status, 0);
  for (const char* s : {"from +y, clockwise", "F_t = Kt a h", "N/m^2", "rpm", "linearisation"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
}

}  // namespace
}  // namespace identify
