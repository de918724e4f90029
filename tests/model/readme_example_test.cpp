// The README's library example, compiled and run, so that the first code a user copies works.
// The README must keep showing these calls (checked below), and they must give the machine's
// five modes.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

TEST(ReadmeExample, RunsAndGivesTheFiveModes) {
  // --- as in README.md ---
  const identify::ChainModel model = identify::LoadChainModelOrThrow("models/droop_rein.json");
  const auto params = identify::ListParameters(model);  // k_theta, b_theta, ...
  const identify::Mbk mbk = identify::AssembleMbk(model, params, identify::StartValues(params));  // M, B, K, G
  const identify::ModalSolution modes = identify::ComputePoles(mbk);  // poles, mode shapes at P
  for (int j : modes.modes)
    std::printf("%.2f Hz  zeta %.4f\n", identify::NaturalFrequencyHz(modes.s[j]), identify::DampingRatio(modes.s[j]));
  // ---
  ASSERT_TRUE(modes.ok()) << modes.message;
  ASSERT_EQ(modes.modes.size(), 5u);
  for (int j : modes.modes) {
    EXPECT_GT(identify::NaturalFrequencyHz(modes.s[j]), 10.0);
    EXPECT_LT(identify::NaturalFrequencyHz(modes.s[j]), 300.0);
    EXPECT_GT(identify::DampingRatio(modes.s[j]), 0.0);
  }
}

TEST(ReadmeExample, ReadmeShowsTheseCalls) {
  std::ifstream in("README.md");
  ASSERT_TRUE(in) << "README.md not found in the working directory";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string readme = ss.str();
  for (const char* call :
       {"identify::LoadChainModelOrThrow(\"models/droop_rein.json\")", "identify::ListParameters(model)",
        "identify::AssembleMbk(model, params, identify::StartValues(params))", "identify::ComputePoles(mbk)",
        "identify::NaturalFrequencyHz(modes.s[j])"})
    EXPECT_NE(readme.find(call), std::string::npos) << call;
}

}  // namespace
}  // namespace identify
