// The diagnosis's acceptance figures on the shipped effects datasets (measurements/effects/<name>,
// copies of ../shared/data/effects): each names its folder's effect, at its README's place where
// it has one, and removes 70 % of the gap or more; gravity_stiffness (below the noise by its
// README) and the plain machine get "none".
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>
#include <vector>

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

// The diagnosis, with the reference model, of a virtual hammer test (seed `seed`) of the machine
// that `truth` describes (the reference's description edited).
// The reference machine's description with its joints' k and b as a blind trial drew them
// (theta, beta, alpha, zeta, gamma in turn): the machine off the model that trial tested.
nlohmann::json ReferenceWithJoints(const std::array<std::pair<double, double>, 5>& kb) {
  nlohmann::json j = nlohmann::json::parse(ReadFileToString("models/droop_rein.json"));
  const std::map<std::string, size_t> index = {{"theta", 0}, {"beta", 1}, {"alpha", 2}, {"zeta", 3}, {"gamma", 4}};
  for (auto& dof : j["dofs"]) {
    dof["stiffness"]["start"] = kb.at(index.at(dof["name"])).first;
    dof["damping"]["start"] = kb.at(index.at(dof["name"])).second;
  }
  return j;
}

Diagnosis DiagnoseTestOf(const nlohmann::json& truth, const char* name, int seed) {
  Diagnostics diagnostics;
  const ChainModel machine = ValueOrThrow(ParseChainModel(truth.dump(), name, &diagnostics), diagnostics);
  HammerTestOptions o;
  o.seed = seed;
  return DiagnoseMeasurement(LoadChainModelOrThrow("models/droop_rein.json"), SimulateHammerTest(machine, o), {},
                             DiagnosisOptions{}, nullptr);
}

// A tool of mass m (kg) at P on one lateral spring of stiffness k and damping b along azimuth_deg
// from x, added to the machine's description.
void AddToolAtP(nlohmann::json* j, double m, double azimuth_deg, double k, double b) {
  const double azimuth = azimuth_deg * 3.14159265358979323846 / 180;
  (*j)["bodies"].push_back({{"name", "tool"},
                            {"carried_by", "spindle"},
                            {"mass", m},
                            {"cog", {2.12, 0.34, 2.70}},
                            {"inertia", {{"xx", 0}, {"yy", 0}, {"zz", 0}, {"xy", 0}, {"xz", 0}, {"yz", 0}}}});
  (*j)["dofs"].push_back({{"name", "tool_spring"},
                          {"kind", "translation"},
                          {"axis", {std::cos(azimuth), std::sin(azimuth), 0.0}},
                          {"moves", "tool"},
                          {"stiffness", {{"start", k}, {"lower", k / 100}, {"upper", k * 100}}},
                          {"damping", {{"start", b}, {"lower", b / 100}, {"upper", b * 100}}}});
}

// Two effects at once, made here by editing the machine's own description (not by the candidate
// library): the saddle 35 % heavier with its centre of gravity moved, and the accelerometer turned
// by 2.9 degrees about z. The mass dominates the gap; the rotation must be found on top of it.
TEST(TwoEffects, BothAreAddedInTurn) {
  nlohmann::json j = nlohmann::json::parse(ReadFileToString("models/droop_rein.json"));
  j["observation"] = {{"sensor_angle_z", {{"value", 0.05}}}};
  for (auto& b : j["bodies"])
    if (b["name"] == "saddle") {
      b["mass"] = b["mass"].get<double>() * 1.35;
      b["cog"] = {b["cog"][0].get<double>() + 0.15, b["cog"][1].get<double>() + 0.1, b["cog"][2].get<double>() - 0.2};
    }
  const Diagnosis d = DiagnoseTestOf(j, "two_effects.json", 5);
  ASSERT_EQ(d.verdict, Verdict::kEffect) << VerdictSentence(d);
  ASSERT_GE(d.added.size(), 2u) << VerdictSentence(d);
  EXPECT_STREQ(EffectName(d.added[0].kind), "missing_mass");
  EXPECT_EQ(d.added[0].location, "on saddle");
  EXPECT_STREQ(EffectName(d.added[1].kind), "sensor_misalignment") << VerdictSentence(d);
  EXPECT_GT(d.added[1].share, 0.0);
  EXPECT_GE(d.added.back().reduction, 0.95);
}

// A large effect hiding a small one, both made here by editing the machine's description: a tool
// of 49.5 kg on one lateral spring along 98.5 degrees (284 Hz), which takes up 96 % of the gap,
// and the accelerometer turned by 1.4 degrees about an oblique axis, which leaves its misfit in
// the cross channels. Against the base fit's held-out misfit the misalignment would have to earn
// what the tool mode did; against the misfit the tool mode leaves, it counts. The tool's spring
// lies between the candidates' headings (90 and 120 degrees): the fitted heading takes it up.
TEST(TwoEffects, ASmallOneUnderALargeOneIsFoundOnWhatTheLargeOneLeaves) {
  nlohmann::json j = nlohmann::json::parse(ReadFileToString("models/droop_rein.json"));
  j["observation"] = {{"sensor_angle_x", {{"value", -0.0195}}},
                      {"sensor_angle_y", {{"value", -0.0139}}},
                      {"sensor_angle_z", {{"value", -0.003}}}};
  const double pi = 3.14159265358979323846, m = 49.5, w = 2 * pi * 283.6;
  const double k = m * w * w;
  AddToolAtP(&j, m, 98.5, k, 2 * 0.042 * std::sqrt(k * m));
  const Diagnosis d = DiagnoseTestOf(j, "tool_and_sensor.json", 7);
  ASSERT_EQ(d.verdict, Verdict::kEffect) << VerdictSentence(d);
  ASSERT_EQ(d.added.size(), 2u) << VerdictSentence(d);
  EXPECT_STREQ(EffectName(d.added[0].kind), "tool_mode");
  EXPECT_STREQ(EffectName(d.added[1].kind), "sensor_misalignment") << VerdictSentence(d);
  for (const ParameterEstimate& p : d.added[0].size)
    if (p.name == "m_tool") EXPECT_NEAR(p.value, m, 0.1 * m);
  EXPECT_GE(d.added.back().reduction, 0.95);
}

// A tool of 57.9 kg on one lateral spring along 1.3 degrees (76 Hz) and a coupling of beta and
// zeta (-0.125), on a machine whose joints are off the model's (eval11's trial 23). Against the
// base fit, the tool mode hides the coupling: beta-zeta removed 0.1 % of the gap there, the 60th
// of 69 candidates, and the next round, which tried only each kind's best place of the first
// (alpha-gamma), added a foundation and a missing mass instead. Every place is looked at again on
// what the tool mode leaves.
TEST(TwoEffects, ACouplingHiddenByAToolModeIsFoundAtItsPlaceInTheNextRound) {
  nlohmann::json j = ReferenceWithJoints(
      {{{3.0992e11, 5.973e7}, {6.8831e9, 2.8698e6}, {5.5134e8, 1.188e5}, {6.0794e8, 3.1107e5}, {1.0125e9, 1.1479e5}}});
  j["couplings"] = {{{"coefficient", {{"value", -0.1251}}}, {"dofs", {"beta", "zeta"}}}};
  AddToolAtP(&j, 57.9, 1.27, 1.3219e7, 3157.1);
  const Diagnosis d = DiagnoseTestOf(j, "tool_and_coupling.json", 178930406);
  ASSERT_EQ(d.verdict, Verdict::kEffect) << VerdictSentence(d);
  ASSERT_GE(d.added.size(), 2u) << VerdictSentence(d);
  EXPECT_STREQ(EffectName(d.added[0].kind), "tool_mode");
  EXPECT_STREQ(EffectName(d.added[1].kind), "joint_coupling") << VerdictSentence(d);
  EXPECT_EQ(d.added[1].location, "beta-zeta");
  const auto coupling = std::ranges::find(d.added[1].size, "kc_beta_zeta", &ParameterEstimate::name);
  ASSERT_NE(coupling, d.added[1].size.end()) << "the coupling's size is reported";
  EXPECT_NEAR(coupling->value, -0.1251, 0.2 * 0.1251);
  EXPECT_GE(d.added.back().reduction, 0.95);
}

// A tool of 7.9 kg on one lateral spring along 103.7 degrees (131 Hz) and the accelerometer turned
// by 0.58 degrees about an oblique axis, on a machine whose joints are off the model's (eval16's
// trial 279). The tool mode leaves a gap to the modal estimate (whose residues the tilt biases as
// it does the model's) below what one more parameter must earn on held-out lines, where the search
// for a second effect stopped before and named the tool mode alone; the tilt still earns its place
// there.
TEST(TwoEffects, ASecondIsSearchedWhereTheFirstLeavesLittleGapToTheModalEstimate) {
  nlohmann::json j = ReferenceWithJoints(
      {{{1.626e11, 4.847e7}, {1.715e10, 3.181e6}, {3.9e8, 9.344e4}, {1.186e9, 1.345e5}, {1.078e9, 9.376e4}}});
  j["observation"] = {{"sensor_angle_x", {{"value", 0.0016266}}},
                      {"sensor_angle_y", {{"value", 0.0095101}}},
                      {"sensor_angle_z", {{"value", -0.0029136}}}};
  AddToolAtP(&j, 7.891, 103.68, 5.3268e6, 453.84);
  const Diagnosis d = DiagnoseTestOf(j, "tool_and_tilt.json", 440293457);
  ASSERT_EQ(d.verdict, Verdict::kEffect) << VerdictSentence(d);
  ASSERT_GE(d.added.size(), 2u) << VerdictSentence(d);
  EXPECT_STREQ(EffectName(d.added[0].kind), "tool_mode");
  EXPECT_STREQ(EffectName(d.added[1].kind), "sensor_misalignment") << VerdictSentence(d);
  // The case this test is about: the gap left below the margin of one parameter, significance x
  // noise x 2 (a candidate's threshold is significance x noise x (1 + its extra parameters)).
  const EffectScore& second = d.added[1];
  EXPECT_LT(d.added[0].gap_after, 2 * second.threshold / (1 + second.extra_parameters));
}

// A small joint coupling (theta-gamma, 0.0464) on a machine whose joints are away from the model's
// start values, as the blind test draws them (eval6's trial 217, seed 3 of its virtual test). The
// modal estimate fits these data worse than the base model does (a gap of 0 against it), yet the
// coupling improves the held-out misfit twice over what it must: it is found, not stopped before
// its held-out test for removing "0 % of a gap of 0" (the verdict was "none").
TEST(SmallEffect, IsFoundWhereTheModalEstimateFitsNoBetterThanTheModel) {
  nlohmann::json j = ReferenceWithJoints(
      {{{1.3725e11, 4.136e7}, {9.318e9, 4.618e6}, {2.003e8, 1.1643e5}, {3.827e8, 1.1955e5}, {1.2693e9, 1.3235e5}}});
  j["couplings"] = {{{"coefficient", {{"value", 0.0464}}}, {"dofs", {"theta", "gamma"}}}};
  const Diagnosis d = DiagnoseTestOf(j, "small_coupling.json", 3);
  EXPECT_EQ(d.gap.total, 0.0) << "the case this test is about: the modal estimate is no reference here";
  ASSERT_EQ(d.verdict, Verdict::kEffect) << VerdictSentence(d);
  ASSERT_FALSE(d.added.empty());
  EXPECT_STREQ(EffectName(d.added[0].kind), "joint_coupling");
  EXPECT_EQ(d.added[0].location, "theta-gamma");
  for (const ParameterEstimate& p : d.added[0].size)
    if (p.name == "kc_theta_gamma") EXPECT_NEAR(p.value, 0.0464, 0.2 * 0.0464);
  EXPECT_NE(VerdictSentence(d).find("no better than the base model"), std::string::npos) << VerdictSentence(d);
}

// A heavy lump: 1877 kg (24 % of the saddle) 0.8 m above the saddle's centre of gravity, on a
// machine whose joints are off the model's (eval8's trial 58). Started at 5 and 15 % of its host
// only, the missing mass ended light and low (2650 kg at z = 2.9 m, 56 % of the gap), and the
// sliding block's extra rotation was named first.
TEST(HeavyLump, IsNamedAMissingMassAtItsPlace) {
  nlohmann::json j = ReferenceWithJoints(
      {{{3.152e11, 6.814e7}, {8.277e9, 2.848e6}, {2.426e8, 5.156e4}, {3.8e8, 1.427e5}, {7.771e8, 1.163e5}}});
  j["bodies"].push_back({{"name", "lump"},
                         {"carried_by", "saddle"},
                         {"mass", 1876.8},
                         {"cog", {2.1358, -0.4274, 6.1883}},
                         {"inertia", {{"xx", 0}, {"yy", 0}, {"zz", 0}, {"xy", 0}, {"xz", 0}, {"yz", 0}}}});
  const Diagnosis d = DiagnoseTestOf(j, "heavy_lump.json", 943674794);
  ASSERT_EQ(d.verdict, Verdict::kEffect) << VerdictSentence(d);
  ASSERT_FALSE(d.added.empty());
  EXPECT_STREQ(EffectName(d.added[0].kind), "missing_mass") << VerdictSentence(d);
  EXPECT_EQ(d.added[0].location, "on saddle");
  for (const ParameterEstimate& p : d.added[0].size) {
    if (p.name == "m_missing_mass_on_saddle") EXPECT_NEAR(p.value, 1876.8, 0.2 * 1876.8);
    if (p.name == "cog_z_missing_mass_on_saddle") EXPECT_NEAR(p.value, 6.19, 0.3);
  }
}

// An x sensor cut at 45 % of its peak on a machine whose joints are off the model's (eval8's trial
// 96): its channels are set aside, and the base fit on the others, which weighs the measured modes
// too, is pulled off the receptance's own optimum. Any one more parameter let the held-out fit
// reach that optimum: gravity stiffness, couplings, translations and a mass all gained about 2500
// against the 132 one parameter must earn. Counted against the model without the effect from
// where the candidate's fit moved the machine, they gain nothing of their own.
TEST(Disturbed, AGainThatEveryKindOfCandidateMakesIsNoEffect) {
  nlohmann::json j = ReferenceWithJoints(
      {{{3.125e11, 7.847e7}, {1.615e10, 3.753e6}, {5.659e8, 1.22e5}, {8.628e8, 2.292e5}, {6.548e8, 8.086e4}}});
  Diagnostics diagnostics;
  const ChainModel machine = ValueOrThrow(ParseChainModel(j.dump(), "trial_96.json", &diagnostics), diagnostics);
  HammerTestOptions o;
  o.seed = 210812916;
  o.disturbance.clip_channel = 0;
  o.disturbance.clip_level = 0.4477;
  const Diagnosis d = DiagnoseMeasurement(LoadChainModelOrThrow("models/droop_rein.json"),
                                          SimulateHammerTest(machine, o), {}, DiagnosisOptions{}, nullptr);
  ASSERT_FALSE(d.disturbances.empty());
  EXPECT_EQ(d.disturbances.back().kind, DisturbanceKind::kClipping);
  int judged = 0;
  for (const EffectScore& e : d.candidates)
    if (e.kind == EffectKind::kGravityStiffness || e.kind == EffectKind::kJointCoupling) {
      if (!std::isfinite(e.heldout_gain)) continue;
      ++judged;
      EXPECT_LT(e.heldout_gain, e.threshold) << EffectName(e.kind) << " " << e.location;
      EXPECT_FALSE(e.significant) << EffectName(e.kind) << " " << e.location;
    }
  EXPECT_GE(judged, 2);
}

// The plain machine, its joints off the model's (eval17's trial 118, no effect). The base fit,
// which weighs the measured modes too, sat off the receptance's own optimum farther than a few
// Levenberg-Marquardt steps on each held-out fold reach, and a foundation's rocking about y, in
// series with the gantry's rotation (the model without it leaves the gantry as stiff as it is
// beside the spring), earned 1.55 times its margin: the verdict was `effect`. Judged from the
// base model's receptance optimum too, no candidate earns its margin.
TEST(NoEffect, AGainTheBaseModelMakesFromItsReceptanceOptimumIsNoEffect) {
  const nlohmann::json j = ReferenceWithJoints({{{2.3087e11, 1.0545e8},
                                                 {1.8240e10, 2.6876e6},
                                                 {2.0003e8, 1.0193e5},
                                                 {1.1158e9, 2.1765e5},
                                                 {3.7630e8, 1.0807e5}}});
  const Diagnosis d = DiagnoseTestOf(j, "plain_machine.json", 682757628);
  EXPECT_EQ(d.verdict, Verdict::kNone) << VerdictSentence(d);
  for (const EffectScore& e : d.candidates) EXPECT_FALSE(e.significant) << EffectName(e.kind) << " " << e.location;
}

// A foundation rocking about a leaning line through (1.01, 1.51, 0) (eval10's trial 256, 1 %
// identifiable): below the fit's band (from 18.75 Hz) noise dominates, and at 13.1 Hz Hxx and
// Hxy stood out 11 times by chance; searched there on their own, they were named a forced line
// and the verdict was `disturbance`. Below the band only a harmonic's fundamental is looked for.
TEST(Disturbed, AChanceExcessBelowTheBandIsNoForcedLine) {
  nlohmann::json j = ReferenceWithJoints(
      {{{1.214e11, 4.927e7}, {1.293e10, 3.217e6}, {2.04e8, 5.392e4}, {1.195e9, 2.707e5}, {1.184e9, 1.326e5}}});
  j["dofs"].push_back({{"name", "rocking"},
                       {"kind", "rotation"},
                       {"moves", "gantry"},
                       {"axis", {-0.44814, 0.89397, 0.0}},
                       {"pivot", {1.0131, 1.5135, 0.0}},
                       {"stiffness", {{"start", 1.0743e12}, {"lower", 1.0743e10}, {"upper", 1.0743e14}}},
                       {"damping", {{"start", 7.5715e7}, {"lower", 7.5715e5}, {"upper", 7.5715e9}}}});
  const Diagnosis d = DiagnoseTestOf(j, "rocking_foundation.json", 4821673);
  for (const Disturbance& z : d.disturbances) ADD_FAILURE() << ToString(z.kind) << " at " << z.f_hz << " Hz";
  EXPECT_NE(d.verdict, Verdict::kDisturbance) << VerdictSentence(d);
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

// An overloaded x accelerometer (cut at 28 % of its peak) on the plain machine: a disturbance. Its
// channels are set aside, and the modes are estimated again without them; with the modes of its
// distorted peaks the fit's misfit read as a foundation (the verdict was "effect").
TEST(Disturbed, AClippedAxisIsADisturbanceAndNoEffectAppears) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  HammerTestOptions o;
  o.seed = 4;
  o.disturbance.clip_channel = 0;
  o.disturbance.clip_level = 0.28;
  const Diagnosis d = DiagnoseMeasurement(model, SimulateHammerTest(model, o), {}, DiagnosisOptions{}, nullptr);
  EXPECT_EQ(d.verdict, Verdict::kDisturbance) << VerdictSentence(d);
  ASSERT_EQ(d.disturbances.size(), 1u);
  EXPECT_EQ(d.disturbances[0].kind, DisturbanceKind::kClipping);
  EXPECT_EQ(d.disturbances[0].channels, (std::vector<std::string>{"Hxx", "Hxy"}));
  EXPECT_TRUE(d.added.empty());
}

// A rebound 17 ms after the blow (a third of it, in the third impact of each direction) that the
// force window, closing 6 ms after the trigger, cuts off: a disturbance along x and y at its
// delay, its ripple divided out, no effect. Left in, the ripple moves the fit.
TEST(Disturbed, AReboundTheForceWindowCutIsADoubleHitNotAnEffect) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  HammerTestOptions o;
  o.seed = 12;
  o.force_window_post_s = 0.006;
  o.disturbance.double_hit_average = 2;
  o.disturbance.double_hit_delay_s = 0.017;
  o.disturbance.double_hit_ratio = 0.3;
  const Diagnosis d = DiagnoseMeasurement(model, SimulateHammerTest(model, o), {}, DiagnosisOptions{}, nullptr);
  EXPECT_EQ(d.verdict, Verdict::kDisturbance) << VerdictSentence(d);
  ASSERT_EQ(d.disturbances.size(), 2u);
  for (int b = 0; b < 2; ++b) {
    const Disturbance& z = d.disturbances[static_cast<size_t>(b)];
    EXPECT_EQ(z.kind, DisturbanceKind::kDoubleHit);
    EXPECT_EQ(z.excitation, b);
    EXPECT_NEAR(z.delay_s, 0.017, 2e-4);
    // H1 = H (1 + a exp(-i w tau)) with a the rebound's share of that impact's force power
    // weighted over the averages: about 0.3 / 5 (the blows' peaks scatter by 10 %).
    EXPECT_NEAR(std::abs(z.ripple), 0.3 / o.averages, 0.25 * 0.3 / o.averages);
  }
  EXPECT_GT(d.disturbance_fit_shift, 1.0);
  EXPECT_TRUE(d.added.empty());
}

// An exponential window of tau 0.124 s left uncorrected (eval18's trial 68, joints off the
// model's): the receptance carries the factor ((i w + sigma) / (i w))^2 that no modes make, and
// the residuals against the modal estimate stand out at many lags; the strongest of them, in both
// halves of the band alike, was reported a double hit at 5.1 ms. Its ripple taken out, other lags
// stand out as strongly: no rebound, and the window's bias is named.
TEST(Disturbed, AnUncorrectedWindowIsNoDoubleHit) {
  const nlohmann::json j = ReferenceWithJoints(
      {{{4.006e11, 8.079e7}, {7.351e9, 2.632e6}, {1.566e8, 9.843e4}, {1.292e9, 1.825e5}, {4.74e8, 9.759e4}}});
  Diagnostics diagnostics;
  const ChainModel machine = ValueOrThrow(ParseChainModel(j.dump(), "window.json", &diagnostics), diagnostics);
  HammerTestOptions o;
  o.seed = 980316515;
  o.exp_window_tau_s = 0.124;
  o.exp_window_correction = false;
  const Diagnosis d = DiagnoseMeasurement(LoadChainModelOrThrow("models/droop_rein.json"),
                                          SimulateHammerTest(machine, o), {}, DiagnosisOptions{}, nullptr);
  for (const Disturbance& z : d.disturbances) EXPECT_NE(z.kind, DisturbanceKind::kDoubleHit) << z.f_hz << " Hz";
  ASSERT_EQ(d.verdict, Verdict::kEffect) << VerdictSentence(d);
  EXPECT_STREQ(EffectName(d.candidates[static_cast<size_t>(d.verdict_effect)].kind), "window_bias");
}

// A joint softer and more damped under a harder blow (zeta, k s^-1, b s^1): each blow meets its own
// linear machine, and the mode at 67 Hz moves by a few per cent between them. Not a structural
// effect the linear model lacks: a mode not linear in the force, its lines kept in the fit.
TEST(Disturbed, AnAmplitudeDependentJointIsNotAStructuralEffect) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  HammerTestOptions o;
  o.seed = 1;
  o.disturbance.amplitude_dof = model.FindDof("zeta");
  o.disturbance.amplitude_exponent = 1.0;
  const Diagnosis d = DiagnoseMeasurement(model, SimulateHammerTest(model, o), {}, DiagnosisOptions{}, nullptr);
  EXPECT_EQ(d.verdict, Verdict::kDisturbance) << VerdictSentence(d);
  ASSERT_FALSE(d.disturbances.empty());
  for (const Disturbance& z : d.disturbances) EXPECT_EQ(z.kind, DisturbanceKind::kAmplitudeDependence);
  EXPECT_NEAR(d.disturbances[0].f_hz, 67.0, 1.0);
  EXPECT_NE(VerdictSentence(d).find("not linear in the force"), std::string::npos) << VerdictSentence(d);
  EXPECT_TRUE(d.added.empty());
  // The report's account of the test: nothing of it set aside, so no shift of the fit to tell.
  DiagnoseRun run;
  run.model = &model, run.diagnosis = &d;
  const std::string text = DiagnosisText(run);
  EXPECT_NE(text.find("0. the test: not linear in the force"), std::string::npos) << text;
  EXPECT_EQ(text.find("it spoils are set aside"), std::string::npos) << text;
  EXPECT_EQ(text.find("the fit is"), std::string::npos) << text;
}

}  // namespace
}  // namespace identify
