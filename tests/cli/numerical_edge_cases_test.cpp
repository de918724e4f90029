// Numerical edge cases, end to end through `identify check` and the fit: each gives the right
// answer (compared with its closed form) or a clear message, never a NaN in the output.
//
// The machine is one rigid body of m = 100 kg moved by two translations tx, ty at P, so that
// each DOF is a single oscillator m x'' + b x' + k x = f with poles s = (-b +- sqrt(b^2 - 4km)) / 2m.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "support/cli_files.hpp"
#include "support/run_cli.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using nlohmann::json;
using testing::CliRun;
using testing::Fixed;
using testing::OneBodyModel;
using testing::Range;
using testing::RunIdentify;
using testing::Translation;

constexpr double kMass = 100.0;  // kg, the body of OneBodyModel
double Hz(double omega) { return omega / (2.0 * std::numbers::pi); }

json Check(const std::string& model_path, int expected_status = 0) {
  const CliRun r = RunIdentify({"check", model_path, "--json"});
  EXPECT_EQ(r.status, expected_status) << r.out << r.err;
  return json::parse(r.out);
}

// The fitted value of a parameter in the fit's --json output.
double Fitted(const json& fit, const std::string& name) {
  for (const auto& p : fit["parameters"])
    if (p["name"] == name) return p["value"].get<double>();
  ADD_FAILURE() << "no fitted parameter " << name;
  return 0.0;
}

// The numbers a script reads from a fit must all be numbers (nlohmann writes NaN as null).
void ExpectNoNaN(const json& fit) {
  std::string where;
  for (const char* key : {"parameters", "objective", "misfit", "starts"})
    EXPECT_FALSE(testing::HasNull(fit[key], key, &where)) << "NaN in the output at " << where;
}

class EdgeCases : public ::testing::Test {
 protected:
  testing::TempDir dir_;
};

// A DOF without stiffness (k = 0, with a damper): a rigid-body motion. Its poles are 0 and
// -b/m; the other DOF is untouched.
TEST_F(EdgeCases, ZeroStiffnessIsARigidBodyMotionAtZeroHz) {
  const json truth = OneBodyModel(
      {Translation("tx", {1, 0, 0}, Fixed(0.0), Fixed(100.0)), Translation("ty", {0, 1, 0}, Range(1e6), Range(100.0))});
  const std::string model = testing::WriteModel(dir_ / "model.json", truth);
  const json j = Check(model);
  EXPECT_EQ(j["modal_status"], "success");
  ASSERT_EQ(j["modes"].size(), 3u);
  EXPECT_NEAR(j["modes"][0]["f_hz"].get<double>(), Hz(std::sqrt(1e6 / kMass)), 1e-9);
  EXPECT_EQ(j["modes"][0]["dominant_direction"], "y");
  EXPECT_TRUE(j["modes"][1]["rigid_body"].get<bool>());
  EXPECT_EQ(j["modes"][1]["f_hz"].get<double>(), 0.0);
  EXPECT_TRUE(j["modes"][2]["overdamped"].get<bool>());
  EXPECT_NEAR(j["modes"][2]["f_hz"].get<double>(), Hz(100.0 / kMass), 1e-12);  // s = -b/m
  EXPECT_EQ(j["warnings"], json::array());
  const CliRun text = RunIdentify({"check", model});
  EXPECT_NE(text.out.find("0.000   1.0000   x                  (1.00 / 0.00 / 0.00)  rigid-body motion (a DOF without "
                          "stiffness)"),
            std::string::npos)
      << text.out;
}

// Without a damper either, the pole at 0 is double and defective: said so, the tool goes on.
TEST_F(EdgeCases, AFreeDofWithoutDamperIsADefectivePoleWithANote) {
  const std::string model =
      testing::WriteModel(dir_ / "model.json", OneBodyModel({Translation("tx", {1, 0, 0}, Fixed(0.0), Fixed(0.0)),
                                                             Translation("ty", {0, 1, 0}, Range(1e6), Range(100.0))}));
  const json j = Check(model);
  EXPECT_EQ(j["modal_status"], "defective");
  EXPECT_EQ(j["modal_message"],
            "a repeated pole has no independent mode shapes (critically damped joint, or a free DOF without a damper): "
            "modal superposition is not valid; receptances are computed by direct solution");
}

// The fit of a machine with a free DOF: the free DOF's 1/(-w^2 m + i w b) is fitted through the
// receptances, the other DOF's mode as usual; exact data give the truth back.
TEST_F(EdgeCases, TheFitOfAMachineWithAFreeDofFindsTheOtherDof) {
  const json truth = OneBodyModel({Translation("tx", {1, 0, 0}, Fixed(0.0), Fixed(100.0)),
                                   Translation("ty", {0, 1, 0}, Fixed(1.3e6), Fixed(150.0))});
  const std::string frf = testing::WriteExactFrf(dir_ / "frf.csv", truth, testing::Lines(1, 60, 0.25), {"Hxx", "Hyy"});
  const std::string model =
      testing::WriteModel(dir_ / "model.json", OneBodyModel({Translation("tx", {1, 0, 0}, Fixed(0.0), Range(100.0)),
                                                             Translation("ty", {0, 1, 0}, Range(1e6), Range(100.0))}));
  const CliRun r = RunIdentify({model, frf, "-o", dir_ / "out", "--starts", "4", "--no-report", "--json"});
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const json j = json::parse(r.out);
  ExpectNoNaN(j);
  EXPECT_NEAR(Fitted(j, "k_ty") / 1.3e6, 1.0, 1e-4);
  EXPECT_NEAR(Fitted(j, "b_ty") / 150.0, 1.0, 1e-3);
  EXPECT_NEAR(Fitted(j, "b_tx") / 100.0, 1.0, 1e-3);
}

// An overdamped joint (b^2 > 4 k m): two real poles, the closed form's.
TEST_F(EdgeCases, AnOverdampedJointHasTwoRealPoles) {
  const double k = 1e6, b = 1e5;
  const std::string model =
      testing::WriteModel(dir_ / "model.json", OneBodyModel({Translation("tx", {1, 0, 0}, Range(k), Range(b)),
                                                             Translation("ty", {0, 1, 0}, Range(1e6), Range(100.0))}));
  const json j = Check(model);
  EXPECT_EQ(j["modal_status"], "success");
  ASSERT_EQ(j["modes"].size(), 3u);
  const double root = std::sqrt(b * b - 4 * k * kMass);
  const double slow = (b - root) / (2 * kMass), fast = (b + root) / (2 * kMass);  // -s
  EXPECT_TRUE(j["modes"][1]["overdamped"].get<bool>());
  EXPECT_TRUE(j["modes"][2]["overdamped"].get<bool>());
  EXPECT_NEAR(-j["modes"][1]["pole"]["re"].get<double>() / slow, 1.0, 1e-10);
  EXPECT_NEAR(-j["modes"][2]["pole"]["re"].get<double>() / fast, 1.0, 1e-10);
  EXPECT_EQ(j["modes"][1]["zeta"].get<double>(), 1.0);
}

// The fit of an overdamped joint: no resonance of it in the data, only the background its real
// poles give; the receptance terms still find it.
TEST_F(EdgeCases, TheFitFindsAnOverdampedJoint) {
  const json truth = OneBodyModel(
      {Translation("tx", {1, 0, 0}, Fixed(2e6), Fixed(8e4)), Translation("ty", {0, 1, 0}, Fixed(1.3e6), Fixed(150.0))});
  const std::string frf = testing::WriteExactFrf(dir_ / "frf.csv", truth, testing::Lines(1, 60, 0.25), {"Hxx", "Hyy"});
  const std::string model =
      testing::WriteModel(dir_ / "model.json", OneBodyModel({Translation("tx", {1, 0, 0}, Range(1e6), Range(3e4)),
                                                             Translation("ty", {0, 1, 0}, Range(1e6), Range(100.0))}));
  const CliRun r = RunIdentify({model, frf, "-o", dir_ / "out", "--starts", "4", "--no-report", "--json"});
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const json j = json::parse(r.out);
  ExpectNoNaN(j);
  EXPECT_NEAR(Fitted(j, "k_tx") / 2e6, 1.0, 1e-3);
  EXPECT_NEAR(Fitted(j, "b_tx") / 8e4, 1.0, 1e-3);
  EXPECT_NEAR(Fitted(j, "k_ty") / 1.3e6, 1.0, 1e-4);
}

// Two modes at one frequency (k/m equal for both DOFs): a double pole with two independent
// mode shapes, along x and along y.
TEST_F(EdgeCases, TwoModesAtOneFrequencyAreBothFound) {
  const json truth = OneBodyModel(
      {Translation("tx", {1, 0, 0}, Fixed(1e6), Fixed(100.0)), Translation("ty", {0, 1, 0}, Fixed(1e6), Fixed(100.0))});
  const json j = Check(testing::WriteModel(dir_ / "truth.json", truth));
  EXPECT_EQ(j["modal_status"], "success");
  ASSERT_EQ(j["modes"].size(), 2u);
  for (int i = 0; i < 2; ++i)
    EXPECT_NEAR(j["modes"][i]["f_hz"].get<double>(), Hz(std::sqrt(1e6 / kMass)), 1e-9);  // |s|
  EXPECT_NE(j["modes"][0]["dominant_direction"], j["modes"][1]["dominant_direction"]);

  const std::string frf =
      testing::WriteExactFrf(dir_ / "frf.csv", truth, testing::Lines(1, 60, 0.25), {"Hxx", "Hyy"});  // Hyx = 0
  const std::string model =
      testing::WriteModel(dir_ / "model.json", OneBodyModel({Translation("tx", {1, 0, 0}, Range(5e5), Range(60.0)),
                                                             Translation("ty", {0, 1, 0}, Range(2e6), Range(200.0))}));
  const CliRun r = RunIdentify({model, frf, "-o", dir_ / "out", "--starts", "4", "--no-report", "--json"});
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const json fit = json::parse(r.out);
  ExpectNoNaN(fit);
  EXPECT_NEAR(Fitted(fit, "k_tx") / 1e6, 1.0, 1e-4);
  EXPECT_NEAR(Fitted(fit, "k_ty") / 1e6, 1.0, 1e-4);
}

// Two translations along almost the same axis: their difference moves almost no mass. Below
// CheckMbk's limit it is an error; just above it, a warning that names both DOFs.
TEST_F(EdgeCases, AnAlmostSingularMassMatrixIsWarnedAndASingularOneRefused) {
  const std::string almost = testing::WriteModel(
      dir_ / "almost.json", OneBodyModel({Translation("tx", {1, 0, 0}, Range(1e6), Range(100.0)),
                                          Translation("tx2", {1, 1e-5, 0}, Range(1e6), Range(100.0))}));
  const json j = Check(almost);
  ASSERT_EQ(j["warnings"].size(), 1u) << j["warnings"];
  const std::string warning = j["warnings"][0];
  EXPECT_EQ(warning.substr(0, warning.find('(')), "mass matrix is nearly singular ");
  EXPECT_NE(warning.find("DOFs 'tx' and 'tx2' move almost the same way (their difference moves almost no mass); "
                         "expect a spurious, very high mode and about 11 digits lost in every result"),
            std::string::npos)
      << warning;
  const CliRun text = RunIdentify({"check", almost});
  EXPECT_NE(text.err.find(almost + ": warning: mass matrix is nearly singular"), std::string::npos) << text.err;
  const CliRun fit = RunIdentify({almost, testing::SourcePath("measurements/droop_rein/frf.csv"), "--starts", "1",
                                  "--no-report", "-o", dir_ / "out"});
  EXPECT_NE(fit.err.find(almost + ": warning: mass matrix is nearly singular"), std::string::npos) << fit.err;

  const std::string singular = testing::WriteModel(
      dir_ / "singular.json", OneBodyModel({Translation("tx", {1, 0, 0}, Range(1e6), Range(100.0)),
                                            Translation("tx2", {1, 1e-9, 0}, Range(1e6), Range(100.0))}));
  const CliRun r = RunIdentify({"check", singular});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(singular + ": error: mass matrix is singular or not positive definite"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("moves (almost) no mass or inertia; check 'moves', the axis and the bodies' masses"),
            std::string::npos);
}

// An undamped model and a measured line exactly at its natural frequency, 100 rad/s: its
// receptance is infinite there. `check` says the mode is undamped; the fit refuses the model
// with the reason (exit 1), and writes nothing.
TEST_F(EdgeCases, AnUndampedModelAtAMeasuredResonanceIsRefusedWithTheReason) {
  const double resonance = Hz(std::sqrt(1e6 / kMass));
  const json undamped = OneBodyModel(
      {Translation("tx", {1, 0, 0}, Range(1e6), Fixed(0.0)), Translation("ty", {0, 1, 0}, Range(4e6), Fixed(0.0))});
  const std::string model = testing::WriteModel(dir_ / "undamped.json", undamped);
  const json c = Check(model);
  ASSERT_EQ(c["warnings"].size(), 2u);
  EXPECT_EQ(c["warnings"][0],
            "the mode at 15.9155 Hz is undamped (no damper or loss factor acts on it): its receptance is infinite at "
            "that frequency, and the fit cannot use this model");
  EXPECT_TRUE(c["modes"][0]["undamped"].get<bool>());
  EXPECT_EQ(c["modes"][0]["zeta"].get<double>(), 0.0);

  const json truth = OneBodyModel({Translation("tx", {1, 0, 0}, Fixed(1.2e6), Fixed(60.0)),
                                   Translation("ty", {0, 1, 0}, Fixed(4.4e6), Fixed(90.0))});
  const std::string frf =
      testing::WriteExactFrf(dir_ / "frf.csv", truth, testing::Lines(1, 60, 0.25, {resonance}), {"Hxx", "Hyy"});
  const CliRun r = RunIdentify({model, frf, "-o", dir_ / "out", "--starts", "4", "--json"});
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  const json j = json::parse(r.out);
  EXPECT_FALSE(j["ok"].get<bool>());
  EXPECT_EQ(j["written"], json::array());
  ASSERT_GE(j["warnings"].size(), 1u);
  EXPECT_EQ(j["warnings"].back(),
            "no start gave a physical model (every evaluation failed: at the start values, the mode at 15.9155 Hz is "
            "undamped (no damper or loss factor acts on it): its receptance is infinite at that frequency and cannot "
            "be fitted to measured FRFs; give the DOFs it moves a damping to fit); check the model's bounds");
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out"));
  const CliRun text = RunIdentify({model, frf, "-o", dir_ / "out", "--starts", "4"});
  EXPECT_EQ(text.status, 1);
  EXPECT_NE(text.out.find("no estimate: the fit found no usable optimum (the warnings say why)\nwarning: no start gave "
                          "a physical model (every evaluation failed: at the start values, the mode at 15.9155 Hz is "
                          "undamped"),
            std::string::npos)
      << text.out;
}

}  // namespace
}  // namespace identify
