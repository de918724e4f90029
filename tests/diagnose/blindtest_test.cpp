// The blind test's withheld effects: deterministic per seed, of every class, and sized by the
// measure the effects datasets state.
#include "identify/diagnose/blindtest.hpp"

#include <gtest/gtest.h>

#include <cstdio>

#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

ChainModel DroopRein() { return LoadChainModelOrThrow("models/droop_rein.json"); }

TEST(BlindTest, ReceptanceDifferenceIsZeroForTheSameModelAndScalesWithCompliance) {
  const ChainModel m = DroopRein();
  EXPECT_EQ(ReceptanceDifference(m, m), 0.0);
  // K, B and M all halved: Z(s) halves, so H doubles at every line and |2H - H| / |H| = 1.
  ChainModel soft = m;
  for (auto& d : soft.dofs) {
    d.stiffness.start *= 0.5;
    d.damping.start *= 0.5;
  }
  for (auto& b : soft.bodies) {
    b.mass *= 0.5;
    b.inertia *= 0.5;
  }
  EXPECT_NEAR(ReceptanceDifference(m, soft), 1.0, 1e-9);  // |2H - H| / |H|
}

TEST(BlindTest, IdentifiableDifferenceIsWhatTheModelCannotTakeUp) {
  const ChainModel m = DroopRein();
  EXPECT_LT(IdentifiableDifference(m, m), 1e-9);
  // A joint 30 % stiffer is a large change of the receptance, and none the model's own
  // stiffness cannot make: its best fit takes it all up.
  ChainModel stiffer = m;
  stiffer.dofs[2].stiffness.start *= 1.3;
  EXPECT_GT(ReceptanceDifference(m, stiffer), 0.05);
  EXPECT_LT(IdentifiableDifference(m, stiffer), 1e-4);
  // A new compliant rotation adds a mode: part of it stays, and never more than the change.
  WithheldEffect extra;
  ASSERT_TRUE(DrawWithheldEffect(m, "extra_rotation", 3, &extra));
  EXPECT_GT(extra.identifiable_size, 1e-3) << extra.location;
  EXPECT_LE(extra.identifiable_size, extra.size + 1e-12);
}

// measurements/effects/gravity_stiffness_x1000: K = diag(k) + 1000 Kp changes the receptance by
// 7.8 % (its README), yet the joint stiffnesses take almost all of it up: what is left, 0.3 %, is
// a quarter of that of the faintest named dataset (window_bias, 1.3 %); on that dataset the
// diagnosis's Kp candidate takes 22 of the gap's 212 (noise about 4.4 per residual).
TEST(BlindTest, ThousandfoldGravityStiffnessIsTakenUpByTheJoints) {
  // The reference machine (droop_rein.json's start values are a user's guesses, not it): its k
  // and b fitted to the shipped droop_rein data.
  ChainModel m = LoadChainModelOrThrow("tests/simulate/data/droop_rein_calibration.json");
  for (auto& d : m.dofs)  // its k and b are fixed values there: free, as in a fit
    for (ParameterSpec* p : {&d.stiffness, &d.damping}) *p = {p->start, p->start / 100, p->start * 100, false};
  ChainModel kp = m;
  kp.gravity.include_stiffness = true;
  kp.gravity.stiffness_scale = {1000.0, 1000.0, 1000.0, true};
  EXPECT_NEAR(ReceptanceDifference(m, kp), 0.078, 0.003);  // 7.65 %: the k and b are fitted, not the README's machine
  const double identifiable = IdentifiableDifference(m, kp);
  std::printf("1000 Kp: identifiable %.3f %%\n", 100 * identifiable);
  EXPECT_GT(identifiable, 0.001);
  EXPECT_LT(identifiable, 0.005);
}

TEST(BlindTest, EveryClassDrawsAnEffectDeterministically) {
  const ChainModel m = DroopRein();
  for (EffectKind k : AllEffectKinds()) {
    WithheldEffect a, b, c;
    ASSERT_TRUE(DrawWithheldEffect(m, EffectName(k), 7, &a)) << EffectName(k);
    // (b and c without the identifiable size: a multistart fit each, minutes under the sanitizers)
    ASSERT_TRUE(DrawWithheldEffect(m, EffectName(k), 7, &b, false));
    ASSERT_TRUE(DrawWithheldEffect(m, EffectName(k), 8, &c, false));
    EXPECT_EQ(a.location, b.location);
    EXPECT_EQ(a.size, b.size);
    EXPECT_FALSE(a.values.empty() && k != EffectKind::kHystereticDamping) << EffectName(k);
    EXPECT_GT(a.size, 0.0) << EffectName(k);
    EXPECT_NE(a.size, c.size) << EffectName(k) << ": another seed, another effect";
    // The model's best fit starts where the size is measured: it can only take some of it up.
    EXPECT_LE(a.identifiable_size, a.size + 1e-12) << EffectName(k);
    EXPECT_GE(a.identifiable_size, 0.0) << EffectName(k);
    std::printf("%-20s %-28s size %6.2f %%, identifiable %6.3f %%\n", EffectName(k), a.location.c_str(), 100 * a.size,
                100 * a.identifiable_size);
  }
  WithheldEffect none;
  ASSERT_TRUE(DrawWithheldEffect(m, "none", 7, &none));
  EXPECT_EQ(none.size, 0.0);
  EXPECT_FALSE(DrawWithheldEffect(m, "no_such_effect", 7, &none));
}

TEST(BlindTest, SummaryCountsTheConfusionAndTheFalseAlarms) {
  BlindTestResult r;
  r.classes = {"foundation", "tool_mode", "none"};
  auto trial = [](const char* truth, double size, const char* verdict, const char* named) {
    BlindTrial t;
    t.withheld.truth = truth;
    t.withheld.size = size;
    t.withheld.identifiable_size = size / 10;
    t.verdict = verdict;
    t.named = named;
    t.correct = t.named == t.withheld.truth;
    return t;
  };
  r.trials = {trial("foundation", 0.3, "effect", "foundation"), trial("foundation", 0.01, "none", "none"),
              trial("tool_mode", 0.08, "effect", "foundation"), trial("none", 0, "none", "none"),
              trial("none", 0, "unexplained", "unexplained")};
  const BlindTestSummary s = SummariseBlindTest(r, 0.06, 0.01);
  EXPECT_EQ(s.effect_trials, 3);
  EXPECT_EQ(s.correct, 1);
  EXPECT_EQ(s.large_trials, 2);
  EXPECT_EQ(s.large_correct, 1);
  EXPECT_EQ(s.identifiable_trials, 1);  // identifiable 3 % (>= 1 %); 0.1 % and 0.8 % are not
  EXPECT_EQ(s.identifiable_correct, 1);
  ASSERT_EQ(s.identifiable_bins.size(), 6u);
  EXPECT_EQ(s.identifiable_bins[1].trials, 1);  // 0.1 % in 0.1-0.3 %
  EXPECT_EQ(s.identifiable_bins[2].trials, 1);  // 0.8 % in 0.3-1 %
  EXPECT_EQ(s.identifiable_bins[4].trials, 1);  // 3 % in 3-10 %
  EXPECT_EQ(s.identifiable_bins[4].correct, 1);
  EXPECT_EQ(s.none_trials, 2);
  EXPECT_EQ(s.false_alarms, 1);
  EXPECT_EQ(s.confusion(0, 0), 1);  // foundation named foundation
  EXPECT_EQ(s.confusion(0, 2), 1);  // foundation named none
  EXPECT_EQ(s.confusion(1, 0), 1);  // tool_mode named foundation
  EXPECT_EQ(s.confusion(2, 3), 1);  // none named unexplained
  EXPECT_EQ(s.confusion.sum(), 5);
  EXPECT_EQ(s.bins[0].trials, 1);  // 1 % in 0-2 %
  EXPECT_EQ(s.bins[0].detected, 0);
}

}  // namespace
}  // namespace identify
