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

TEST(BlindTest, EveryClassDrawsAnEffectDeterministically) {
  const ChainModel m = DroopRein();
  for (EffectKind k : AllEffectKinds()) {
    WithheldEffect a, b, c;
    ASSERT_TRUE(DrawWithheldEffect(m, EffectName(k), 7, &a)) << EffectName(k);
    ASSERT_TRUE(DrawWithheldEffect(m, EffectName(k), 7, &b));
    ASSERT_TRUE(DrawWithheldEffect(m, EffectName(k), 8, &c));
    EXPECT_EQ(a.location, b.location);
    EXPECT_EQ(a.size, b.size);
    EXPECT_FALSE(a.values.empty() && k != EffectKind::kHystereticDamping) << EffectName(k);
    EXPECT_GT(a.size, 0.0) << EffectName(k);
    EXPECT_NE(a.size, c.size) << EffectName(k) << ": another seed, another effect";
    std::printf("%-20s %-28s size %6.2f %%\n", EffectName(k), a.location.c_str(), 100 * a.size);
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
    t.verdict = verdict;
    t.named = named;
    t.correct = t.named == t.withheld.truth;
    return t;
  };
  r.trials = {trial("foundation", 0.3, "effect", "foundation"), trial("foundation", 0.01, "none", "none"),
              trial("tool_mode", 0.08, "effect", "foundation"), trial("none", 0, "none", "none"),
              trial("none", 0, "unexplained", "unexplained")};
  const BlindTestSummary s = SummariseBlindTest(r, 0.06);
  EXPECT_EQ(s.effect_trials, 3);
  EXPECT_EQ(s.correct, 1);
  EXPECT_EQ(s.large_trials, 2);
  EXPECT_EQ(s.large_correct, 1);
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
