#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "identify/common/atomic_file.hpp"
#include "reference/single_dof_time_response.hpp"
#include "support/run_cli.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using testing::RunIdentify;

std::string Temp(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("identify_simulate_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

TEST(SimulateCommand, ForceHistoryGivesTheClosedFormResponse) {
  // One 120 kg mass on a spring along x (45 Hz, zeta 4 %), a unit step force from t = 0.
  const double m = 120, w0 = 2 * M_PI * 45, k = m * w0 * w0, b = 2 * 0.04 * m * w0;
  const std::string model = Temp("sdof.json");
  WriteFileAtomically(model, fmt::format(R"({{
    "format": "identify-model/1", "name": "sdof", "gravity": {{"g": 9.81, "include_stiffness": false}},
    "measurement_point": "P", "points": [{{"name": "P", "body": "m", "position": [0, 0, 0]}}],
    "bodies": [{{"name": "m", "carried_by": "ground", "mass": {}, "cog": [0, 0, 0], "inertia": {{"xx": 1, "yy": 1, "zz": 1}}}}],
    "dofs": [{{"name": "x", "kind": "translation", "axis": [1, 0, 0], "moves": "m", "stiffness": {:.17g}, "damping": {:.17g}}}]}})",
                                         m, k, b));
  std::string force = "# unit step\ntime_s,F_x\n";
  for (int i = 0; i < 1000; ++i) force += fmt::format("{:.6f},1\n", i * 1e-3);
  const std::string force_path = Temp("force.csv"), out = Temp("response.csv");
  WriteFileAtomically(force_path, force);
  const auto r = RunIdentify({"simulate", model, "--force", force_path, "-o", out, "--json"});
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["samples"], 1000);
  const reference::SingleDofTimeResponse osc{{m, b, k}};
  std::istringstream in(ReadFileToString(out));
  int rows = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#' || line[0] == 't') continue;
    std::stringstream ss(line);
    std::string t, ux;
    std::getline(ss, t, ',');
    std::getline(ss, ux, ',');
    // 10 significant digits in the file.
    EXPECT_NEAR(std::stod(ux), osc.StepDisplacement(std::stod(t)), 1e-9 * 2 / k) << t;
    ++rows;
  }
  EXPECT_EQ(rows, 1000);
}

TEST(SimulateCommand, BadForceFileAndOptionsExitTwo) {
  const std::string model = testing::SourcePath("models/droop_rein.json");
  const std::string force_path = Temp("bad.csv");
  WriteFileAtomically(force_path, "time_s,F_x\n0,1\n0.1,x\n");
  auto r = RunIdentify({"simulate", model, "--force", force_path, "-o", Temp("r.csv")});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("bad.csv:3: error: field 'F_x': value \"x\" is not a number"), std::string::npos) << r.err;
  r = RunIdentify({"simulate", model, "-o", Temp("frf.csv"), "--averages", "0", "--json"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("averages = 0 violates 1 <= averages <= 10000"), std::string::npos) << r.out;
  r = RunIdentify({"simulate", model, "-o", Temp("frf.csv"), "--impacts", "x,q"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("impacts[1] = 'q' violates impacts in {x, y, z}"), std::string::npos) << r.err;
  // A force window closing before the pulse has ended.
  r = RunIdentify({"simulate", model, "-o", Temp("frf.csv"), "--force-window", "0.01,0.001", "--json"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("force_window_post_s"), std::string::npos) << r.out;
  // An amplitude-dependent joint that the model does not have, or of no exponent.
  r = RunIdentify({"simulate", model, "-o", Temp("frf.csv"), "--amplitude-dependent", "omega,1"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("DOF 'omega': expected the name of one of the model's DOFs"), std::string::npos) << r.err;
  r = RunIdentify({"simulate", model, "-o", Temp("frf.csv"), "--amplitude-dependent", "gamma,soft"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("exponent 'soft': expected a number"), std::string::npos) << r.err;
  r = RunIdentify({"simulate", model, "-o", Temp("frf.csv"), "--amplitude-dependent", "gamma,0"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("amplitude_exponent = 0 violates 0 < exponent <= 3"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace identify

#include "identify/measurement/frf_csv.hpp"
#include "identify/model/model_io.hpp"
#include "identify/simulate/hammer_test.hpp"

namespace identify {
namespace {

TEST(SimulateCommand, HammerTestWritesTheLibrarysDataAsFrfCsv) {
  const std::string model = testing::SourcePath("models/droop_rein.json");
  const std::string out = Temp("frf.csv");
  const auto r = RunIdentify({"simulate", model, "-o", out, "--seed", "3"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("exponential window corrected"), std::string::npos) << r.out;
  Diagnostics d;
  const auto read = ReadFrfCsv(out, &d);
  ASSERT_TRUE(read) << d.ToString();
  EXPECT_TRUE(read->point_layout);
  EXPECT_EQ(read->HeaderValue("source").rfind("synthetic", 0), 0u);
  EXPECT_EQ(read->HeaderValue("simulation_seed"), "3");
  HammerTestOptions o;
  o.seed = 3;
  const FrfData direct = SimulateHammerTest(LoadChainModelOrThrow(model), o);
  ASSERT_EQ(read->num_channels(), 6);
  for (int c = 0; c < 6; ++c) {
    EXPECT_EQ(read->channels[static_cast<size_t>(c)].values, direct.channels[static_cast<size_t>(c)].values);
    EXPECT_EQ(read->channels[static_cast<size_t>(c)].coherence, direct.channels[static_cast<size_t>(c)].coherence);
  }
  // The analyser's force window, as the library's options set it and as the header says.
  const std::string windowed = Temp("windowed.csv");
  ASSERT_EQ(RunIdentify({"simulate", model, "-o", windowed, "--seed", "3", "--force-window", "0.005,0.006"}).status, 0);
  const auto w = ReadFrfCsv(windowed, &d);
  ASSERT_TRUE(w) << d.ToString();
  EXPECT_NE(w->HeaderValue("window").find("5 ms before to 6 ms after the trigger"), std::string::npos)
      << w->HeaderValue("window");
  o.force_window_pre_s = 0.005, o.force_window_post_s = 0.006;
  EXPECT_EQ(w->channels[0].values, SimulateHammerTest(LoadChainModelOrThrow(model), o).channels[0].values);
  // An amplitude-dependent joint, as the library's options set it.
  const std::string soft = Temp("soft.csv");
  ASSERT_EQ(RunIdentify({"simulate", model, "-o", soft, "--seed", "3", "--amplitude-dependent", "beta,0.5"}).status, 0);
  const auto a = ReadFrfCsv(soft, &d);
  ASSERT_TRUE(a) << d.ToString();
  HammerTestOptions q;
  q.seed = 3;
  q.disturbance.amplitude_dof = 1;  // beta
  q.disturbance.amplitude_exponent = 0.5;
  EXPECT_EQ(a->channels[0].values, SimulateHammerTest(LoadChainModelOrThrow(model), q).channels[0].values);
  EXPECT_NE(a->channels[0].values, read->channels[0].values);
}

}  // namespace
}  // namespace identify
