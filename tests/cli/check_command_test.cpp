#include <gtest/gtest.h>

#include <sstream>

#include "identify/cli/cli.hpp"
#include "reference/droop_rein_spec.hpp"
#include "support/run_cli.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using testing::CliRun;
using testing::RunIdentify;

TEST(CheckCommand, JsonHasTheSpecsMatricesAndModes) {
  const CliRun r = RunIdentify({"check", testing::SourcePath("models/droop_rein.json"), "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["dofs"], nlohmann::json({"theta", "beta", "alpha", "zeta", "gamma"}));
  const auto G = reference::DroopReinSpec::G();
  for (int a = 0; a < 3; ++a)
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(j["G"][a][i].get<double>(), G(a, i), 1e-12);
  for (int r_ = 0; r_ < 5; ++r_)
    for (int c = 0; c < 5; ++c) {
      EXPECT_TRUE(reference::EqualToPrintedDigits(j["M"][r_][c].get<double>(), reference::DroopReinSpec::kM[r_][c]));
      EXPECT_TRUE(reference::EqualToPrintedDigits(j["Kp"][r_][c].get<double>(), reference::DroopReinSpec::kKp[r_][c]));
    }
  ASSERT_EQ(j["modes"].size(), 5u);
  for (size_t i = 1; i < 5; ++i)
    EXPECT_GE(j["modes"][i]["f_hz"].get<double>(), j["modes"][i - 1]["f_hz"].get<double>());
  const std::string dir = j["modes"][0]["dominant_direction"];
  EXPECT_TRUE(dir == "x" || dir == "y" || dir == "z");
}

TEST(CheckCommand, HumanOutputShowsEveryPart) {
  const CliRun r = RunIdentify({"check", testing::SourcePath("models/droop_rein.json")});
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* part : {"bodies", "compliant DOFs", "G: tip map", "M: mass matrix", "B: damping", "K: stiffness",
                           "Kp: gravity stiffness", "modes at the start values", "k_theta", "b_gamma"})
    EXPECT_NE(r.out.find(part), std::string::npos) << part;
}

TEST(CheckCommand, BadModelIsExitTwoWithTheFieldNamed) {
  const CliRun r = RunIdentify({"check", "/nonexistent.json"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("/nonexistent.json: error: cannot open for reading"), std::string::npos);
  const CliRun j = RunIdentify({"check", "/nonexistent.json", "--json"});
  EXPECT_EQ(j.status, 2);
  const auto e = nlohmann::json::parse(j.out);
  EXPECT_EQ(e["error"]["file"], "/nonexistent.json");
  EXPECT_NE(e["error"]["message"].get<std::string>().find("cannot open"), std::string::npos);
}

TEST(CheckCommand, UnknownOptionIsExitTwo) {
  const CliRun r = RunIdentify({"check", testing::SourcePath("models/droop_rein.json"), "--frobnicate"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("frobnicate"), std::string::npos);
}

}  // namespace
}  // namespace identify
