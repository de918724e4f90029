// The diagnosis's acceptance figures on the shipped effects datasets (measurements/effects/<name>,
// copies of ../shared/data/effects): each names its folder's effect, at its README's place where
// it has one, and removes 70 % of the gap or more; gravity_stiffness (below the noise by its
// README) and the plain machine get "none".
#include <gtest/gtest.h>

#include <string>

#include "identify/common/atomic_file.hpp"
#include "identify/diagnose/diagnose.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/model/model_io.hpp"
#include "identify/report/diagnose_report.hpp"
#include "identify/simulate/hammer_test.hpp"

namespace identify {
namespace {

Diagnosis DiagnoseShipped(const std::string& name) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  Diagnostics d;
  auto read = ReadFrfFile("measurements/effects/" + name + "/frf.csv", &d);
  const FrfData measured = ToReceptance(ValueOrThrow(std::move(read), d));
  return DiagnoseMeasurement(model, measured, {}, DiagnosisOptions{}, nullptr);
}

struct Expected {
  const char* dataset;
  const char* effect;
  const char* location;  ///< the README's place, "" where the effect has none on the chain
  double min_reduction;
};

class EffectsDataset : public testing::TestWithParam<Expected> {};

TEST_P(EffectsDataset, NamesItsEffectAndRemovesTheGap) {
  const Expected& e = GetParam();
  const Diagnosis d = DiagnoseShipped(e.dataset);
  ASSERT_EQ(d.verdict, Verdict::kEffect) << VerdictSentence(d);
  ASSERT_GE(d.verdict_effect, 0);
  const EffectScore& named = d.candidates[static_cast<size_t>(d.verdict_effect)];
  EXPECT_STREQ(EffectName(named.kind), e.effect) << VerdictSentence(d);
  if (*e.location) {
    EXPECT_EQ(named.location, e.location);
  }
  EXPECT_GE(named.reduction, e.min_reduction) << VerdictSentence(d);
  EXPECT_GT(named.identifiable_size, 0.01) << "the effect changes more than the model alone can take up";
}

INSTANTIATE_TEST_SUITE_P(Shipped, EffectsDataset,
                         testing::Values(Expected{"extra_rotation", "extra_rotation", "saddle about x at K", 0.7},
                                         Expected{"extra_translation", "extra_translation", "", 0.7},
                                         Expected{"foundation", "foundation", "mounts tz+ty+rx", 0.7},
                                         Expected{"joint_coupling", "joint_coupling", "beta-alpha", 0.7},
                                         Expected{"missing_mass", "missing_mass", "on saddle", 0.7},
                                         Expected{"sensor_misalignment", "sensor_misalignment", "", 0.7},
                                         Expected{"tool_mode", "tool_mode", "at P", 0.7},
                                         Expected{"window_bias", "window_bias", "", 0.7},
                                         // The data's hysteresis is causal (storage stiffness rising as
                                         // (f / 99.6 Hz)^0.095); the candidate's constant-Q joint follows that rise,
                                         // which a frequency-independent k (1 + i eta) cannot.
                                         Expected{"hysteretic_damping", "hysteretic_damping", "joint gamma", 0.7}),
                         [](const testing::TestParamInfo<Expected>& info) { return std::string(info.param.dataset); });

TEST(EffectsDataset, GravityStiffnessIsBelowTheNoise) {
  const Diagnosis d = DiagnoseShipped("gravity_stiffness");
  EXPECT_EQ(d.verdict, Verdict::kNone) << VerdictSentence(d);
}

// Two effects at once, made here by editing the machine's own description (not by the candidate
// library): the saddle 35 % heavier with its centre of gravity moved, and the accelerometer turned
// by 2.9 degrees about z. The mass dominates the gap; the rotation must be found on top of it.
TEST(TwoEffects, BothAreAddedInTurn) {
  const ChainModel plain = LoadChainModelOrThrow("models/droop_rein.json");
  nlohmann::json j = nlohmann::json::parse(ReadFileToString("models/droop_rein.json"));
  j["observation"] = {{"sensor_angle_z", {{"value", 0.05}}}};
  for (auto& b : j["bodies"])
    if (b["name"] == "saddle") {
      b["mass"] = b["mass"].get<double>() * 1.35;
      b["cog"] = {b["cog"][0].get<double>() + 0.15, b["cog"][1].get<double>() + 0.1, b["cog"][2].get<double>() - 0.2};
    }
  Diagnostics diagnostics;
  const ChainModel truth = ValueOrThrow(ParseChainModel(j.dump(), "two_effects.json", &diagnostics), diagnostics);
  HammerTestOptions o;
  o.seed = 5;
  const Diagnosis d = DiagnoseMeasurement(plain, SimulateHammerTest(truth, o), {}, DiagnosisOptions{}, nullptr);
  ASSERT_EQ(d.verdict, Verdict::kEffect) << VerdictSentence(d);
  ASSERT_GE(d.added.size(), 2u) << VerdictSentence(d);
  EXPECT_STREQ(EffectName(d.added[0].kind), "missing_mass");
  EXPECT_EQ(d.added[0].location, "on saddle");
  EXPECT_STREQ(EffectName(d.added[1].kind), "sensor_misalignment") << VerdictSentence(d);
  EXPECT_GT(d.added[1].share, 0.0);
  EXPECT_GE(d.added.back().reduction, 0.95);
}

// A forced line (a pump at 118.9 Hz with its harmonic) on the plain machine: a disturbance, not a
// structural effect, and the fit without its lines is the fit of the undisturbed test.
TEST(Disturbed, AForcedLineIsADisturbanceNotAnEffect) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  HammerTestOptions o;
  o.seed = 11;
  o.disturbance.forced_hz = 118.9;
  o.disturbance.forced_amplitude = {0.05, 0.02, 0.08};
  o.disturbance.harmonic_ratio = 0.5;
  const Diagnosis d = DiagnoseMeasurement(model, SimulateHammerTest(model, o), {}, DiagnosisOptions{}, nullptr);
  EXPECT_EQ(d.verdict, Verdict::kDisturbance) << VerdictSentence(d);
  ASSERT_EQ(d.disturbances.size(), 1u);
  EXPECT_NEAR(d.disturbances[0].f_hz, 118.9, 1.0);
  ASSERT_FALSE(d.disturbances[0].harmonics_hz.empty());
  EXPECT_NEAR(d.disturbances[0].harmonics_hz[0], 237.8, 1.0);
  EXPECT_LT(d.disturbance_fit_shift, 1.0);
  EXPECT_TRUE(d.added.empty());
}

}  // namespace
}  // namespace identify
