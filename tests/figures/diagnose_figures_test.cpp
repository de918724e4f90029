// The diagnosis's acceptance figures on the shipped effects datasets (measurements/effects/<name>,
// copies of ../shared/data/effects): each names its folder's effect, at its README's place where
// it has one, and removes 70 % of the gap or more; gravity_stiffness (below the noise by its
// README) and the plain machine get "none".
#include <gtest/gtest.h>

#include <string>

#include "identify/diagnose/diagnose.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/model/model_io.hpp"
#include "identify/report/diagnose_report.hpp"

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

}  // namespace
}  // namespace identify
