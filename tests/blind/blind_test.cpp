// Unit tests of the independent blind test's parts: the Clopper-Pearson interval against known
// values, the model edits (every edited model loads with `identify check`, every simulate option
// is accepted), the effect size and the scoring of both layouts of the diagnosis JSON.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "blind/interval.hpp"
#include "blind/model_edits.hpp"
#include "blind/trial.hpp"

namespace identify::blind {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

TEST(BlindInterval, IncompleteBetaKnownValues) {
  EXPECT_NEAR(RegularizedIncompleteBeta(2, 3, 0.5), 11.0 / 16.0, 1e-12);
  EXPECT_NEAR(RegularizedIncompleteBeta(1, 1, 0.3), 0.3, 1e-12);
  EXPECT_NEAR(RegularizedIncompleteBeta(5, 1, 0.8), std::pow(0.8, 5), 1e-12);
  EXPECT_NEAR(BetaQuantile(0.5, 3, 3), 0.5, 1e-12);
}

TEST(BlindInterval, ClopperPearsonKnownValues) {
  auto [lo, hi] = ClopperPearson(0, 10);
  EXPECT_EQ(lo, 0.0);
  EXPECT_NEAR(hi, 0.3085, 5e-5);
  std::tie(lo, hi) = ClopperPearson(5, 10);
  EXPECT_NEAR(lo, 0.1871, 5e-5);
  EXPECT_NEAR(hi, 0.8129, 5e-5);
  std::tie(lo, hi) = ClopperPearson(10, 10);
  EXPECT_NEAR(lo, 0.6915, 5e-5);
  EXPECT_EQ(hi, 1.0);
  std::tie(lo, hi) = ClopperPearson(1, 20);
  EXPECT_NEAR(lo, 0.001265, 5e-6);
  EXPECT_NEAR(hi, 0.2487, 5e-5);
  std::tie(lo, hi) = ClopperPearson(0, 0);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 1.0);
}

json ReferenceModel() {
  std::ifstream in(std::string(IDENTIFY_SOURCE_DIR) + "/models/droop_rein.json");
  return json::parse(in);
}

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("identify_blind_test_" + name + std::to_string(getpid()));
  fs::create_directories(d);
  return d;
}

int Identify(const std::vector<std::string>& args, const fs::path& dir) {
  std::vector<std::string> all = {IDENTIFY_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  return RunCommand(all, (dir / "stdout").string(), (dir / "stderr").string());
}

std::string Stderr(const fs::path& dir) {
  std::ifstream in(dir / "stderr");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(BlindEdits, PerturbationStaysWithinBounds) {
  std::mt19937_64 rng(7);
  const json ref = ReferenceModel();
  json m = ref;
  PerturbBase(&m, &rng);
  for (size_t i = 0; i < ref["dofs"].size(); ++i)
    for (const char* p : {"stiffness", "damping"}) {
      const double r = m["dofs"][i][p]["start"].get<double>() / ref["dofs"][i][p]["start"].get<double>();
      EXPECT_GE(r, std::pow(10.0, -0.3));
      EXPECT_LE(r, std::pow(10.0, 0.3));
      EXPECT_NE(r, 1.0);
    }
}

TEST(BlindEdits, EveryEditedModelLoadsAndSimulates) {
  const fs::path dir = TempDir("edits");
  for (const auto& cls : StructuralClasses())
    for (int seed = 0; seed < 3; ++seed) {
      std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
      json m = ReferenceModel();
      PerturbBase(&m, &rng);
      const json truth = AddStructuralEffect(cls, &m, &rng);
      EXPECT_EQ(truth["kind"], cls);
      if (seed == 0) AddStructuralEffect(StructuralClasses()[(&cls - StructuralClasses().data() + 1) % 8], &m, &rng);
      std::ofstream(dir / "model.json") << m.dump(2);
      EXPECT_EQ(Identify({"check", (dir / "model.json").string()}, dir), 0) << cls << " " << seed << Stderr(dir);
      EXPECT_EQ(Identify({"simulate", (dir / "model.json").string(), "-o", (dir / "f.csv").string()}, dir), 0)
          << cls << " " << seed << Stderr(dir);
    }
  fs::remove_all(dir);
}

TEST(BlindEdits, EverySimulateOptionIsAccepted) {
  const fs::path dir = TempDir("options");
  const std::string model = std::string(IDENTIFY_SOURCE_DIR) + "/models/droop_rein.json";
  for (const char* cls : {"window_bias", "forced_line", "double_hit", "clipping"}) {
    std::mt19937_64 rng(3);
    json truth;
    std::vector<std::string> args = SimulateOptions(cls, &rng, &truth);
    ASSERT_FALSE(args.empty()) << cls;
    EXPECT_EQ(truth["kind"], cls);
    args.insert(args.begin(), {"simulate", model, "-o", (dir / "f.csv").string()});
    EXPECT_EQ(Identify(args, dir), 0) << cls << Stderr(dir);
  }
  std::mt19937_64 rng(3);
  std::vector<std::string> args;
  const json joint = AmplitudeDependentJoint(json::parse(std::ifstream(model)), &rng, &args);
  EXPECT_EQ(joint["kind"], "amplitude_dependent_joint");
  args.insert(args.begin(), {"simulate", model, "-o", (dir / "f.csv").string()});
  EXPECT_EQ(Identify(args, dir), 0) << Stderr(dir);
  json truth;
  EXPECT_TRUE(SimulateOptions("tool_mode", &rng, &truth).empty());
  fs::remove_all(dir);
}

TEST(BlindEffectSize, RelativeRmsOfTheReceptances) {
  const std::string head = "# format: frf-csv/1\nfreq_hz,Hxx_re,Hxx_im,coh_xx\n";
  const std::string a = head + "1,3,4,0.5\n2,0,0,0.9\n", b = head + "1,3,4,0.1\n2,0,1,0.2\n";
  EXPECT_EQ(RelativeRmsChange(a, a), 0.0);
  EXPECT_NEAR(RelativeRmsChange(a, b), 1.0 / 5.0, 1e-15);  // the coherence columns do not count
  std::string rest;
  EXPECT_EQ(SplitHeader(a, &rest), "# format: frf-csv/1\n");
  EXPECT_EQ(rest.substr(0, 7), "freq_hz");
}

TEST(BlindEffectSize, IdentifiableSizeIsTheFitsMisfitOnItsOwnLines) {
  // The truth has a line (0.5 Hz) below the fit's band and a channel (Hyy) the fit lacks: neither
  // counts. On the shared line and channel: |(3,4) - (3,5)| / |(3,4)| = 1/5.
  const std::string truth =
      "# format: frf-csv/1\nfreq_hz,Hxx_re,Hxx_im,Hyy_re,Hyy_im,coh_xx,coh_yy\n"
      "0.5,9,9,9,9,1,1\n1.000,3,4,7,7,1,1\n";
  const std::string fit =
      "# format: identify-fit-frf/1\nfreq_hz,Hxx_meas_re,Hxx_meas_im,Hxx_fit_re,Hxx_fit_im,coh_Hxx\n"
      "1,0,0,3,5,1\n";
  EXPECT_NEAR(RelativeRmsMisfit(truth, fit), 1.0 / 5.0, 1e-15);
  EXPECT_THROW(RelativeRmsMisfit(truth, "freq_hz,Hzz_fit_re,Hzz_fit_im\n1,0,0\n"), std::runtime_error);
}

TrialResult Scored(const std::string& cls, const json& truth, const json& diagnosis) {
  TrialResult t;
  t.cls = cls;
  t.truth = truth;
  ScoreTrial(diagnosis, &t);
  return t;
}

TEST(BlindScore, TodaysAndTheNewLayout) {
  const json tool = {{"effect", "tool_mode"}, {"significant", true}};
  const json mass = {{"effect", "missing_mass"}, {"significant", true}, {"equivalent", {"tool_mode"}}};
  EXPECT_TRUE(Scored("tool_mode", {}, {{"verdict", "effect"}, {"effects", json::array({tool, mass})}}).correct);
  EXPECT_TRUE(
      Scored("tool_mode", {}, {{"verdict", "effect"}, {"effects", json::array({mass})}}).correct);  // equivalent
  const json mounts = {{"effect", "foundation"},
                       {"significant", true},
                       {"equivalent", {"extra_rotation (gantry about z at (1, 2, 0))"}},
                       {"indistinguishable", {"missing_mass (on gantry)"}}};
  EXPECT_TRUE(Scored("extra_rotation", {}, {{"verdict", "effect"}, {"effects", json::array({mounts})}}).correct);
  EXPECT_FALSE(Scored("missing_mass", {}, {{"verdict", "effect"}, {"effects", json::array({mounts})}}).correct);
  // One effect does not name both parts of a pair, whatever its equivalent names.
  const json rock = {{"kinds", {"foundation", "extra_rotation"}}};
  EXPECT_FALSE(
      Scored("pair", rock, {{"verdict", "effect"}, {"effects", json::array({mounts})}, {"candidates", {}}}).correct);
  EXPECT_TRUE(
      Scored("pair", rock, {{"verdict", "effect"}, {"effects", json::array({mounts, mounts})}, {"candidates", {}}})
          .correct);
  EXPECT_FALSE(Scored("tool_mode", {}, {{"verdict", "unexplained"}, {"effects", json::array({tool})}}).correct);
  EXPECT_FALSE(Scored("missing_mass", {}, {{"verdict", "effect"}, {"effects", json::array({tool, mass})}}).correct);
  const json pair = {{"kinds", {"tool_mode", "missing_mass"}}};
  EXPECT_TRUE(
      Scored("pair", pair, {{"verdict", "effect"}, {"effects", json::array({tool})}, {"best_two", mass}}).correct);
  EXPECT_FALSE(
      Scored("pair", pair, {{"verdict", "effect"}, {"effects", json::array({tool, mass})}}).correct);  // today: ranking
  EXPECT_TRUE(Scored("pair", pair, {{"verdict", "effect"}, {"effects", json::array({tool, mass})}, {"candidates", {}}})
                  .correct);
  const json line = {{"kind", "forced_line"}, {"f_hz", 50.2}};
  const json found = {{"verdict", "disturbance"},
                      {"disturbances", json::array({json{{"kind", "forced_line"}, {"f_hz", 50.9}}})}};
  EXPECT_TRUE(Scored("forced_line", line, found).correct);
  EXPECT_EQ(Scored("forced_line", line, found).answered, "forced_line");
  EXPECT_FALSE(Scored("forced_line", {{"kind", "forced_line"}, {"f_hz", 52.0}}, found).correct);
  // An amplitude-dependent joint: named within 1 Hz of a line where its noise-free test is least coherent.
  const json joint = {
      {"kind", "amplitude_dependent_joint"},
      {"size_r", 0.2},
      {"lines", json::array({json{{"f_hz", 58.75}, {"share", 0.2}}, json{{"f_hz", 59.375}, {"share", 0.06}}})}};
  auto amplitude_at = [](double f) {
    return json{{"verdict", "disturbance"},
                {"disturbances", json::array({json{{"kind", "amplitude_dependence"}, {"f_hz", f}}})}};
  };
  EXPECT_TRUE(Scored("amplitude_dependent_joint", joint, amplitude_at(59.4)).correct);
  EXPECT_FALSE(Scored("amplitude_dependent_joint", joint, amplitude_at(67.0)).correct);  // a mode it does not move
  EXPECT_FALSE(Scored("amplitude_dependent_joint", joint, found).correct);               // another kind
  EXPECT_TRUE(Scored("none", {}, {{"verdict", "none"}, {"effects", json::array()}}).correct);
  EXPECT_FALSE(Scored("none", {}, {{"verdict", "effect"}, {"effects", json::array({tool})}}).correct);
  EXPECT_EQ(Scored("none", {}, {{"verdict", "effect"}, {"effects", json::array({tool})}}).answered, "tool_mode");
}

}  // namespace
}  // namespace identify::blind
