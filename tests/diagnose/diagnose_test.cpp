// The diagnosis on the shipped datasets: the plain machine has nothing to diagnose; a dataset with
// an extra joint rotation is named, placed and its gap removed. (Every effects dataset is checked
// by the command line in the notes; these two keep the test run short.)
#include "identify/diagnose/diagnose.hpp"

#include <gtest/gtest.h>

#include "identify/fit/fit_data.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/measurement/modal_estimation.hpp"
#include "identify/model/model_io.hpp"

namespace identify {
namespace {

Diagnosis DiagnoseFile(const std::string& frf) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  Diagnostics d;
  auto read = ReadFrfFile(frf, &d);
  const FrfData measured = ToReceptance(ValueOrThrow(std::move(read), d));
  DiagnosisOptions options;
  options.fit.starts = 16;
  return DiagnoseMeasurement(model, measured, {}, options, nullptr);
}

TEST(Diagnose, ReferenceMachineHasNothingToDiagnose) {
  const Diagnosis d = DiagnoseFile("measurements/droop_rein/frf.csv");
  EXPECT_EQ(d.verdict, "none") << d.sentence;
  EXPECT_EQ(d.verdict_effect, -1);
  ASSERT_FALSE(d.gap.bands.empty());
  double share = 0;
  for (const auto& b : d.gap.bands) share += b.share;
  EXPECT_NEAR(share, 1.0, 1e-9);
}

TEST(Diagnose, ExtraSaddleRotationIsNamedPlacedAndRemovesTheGap) {
  const Diagnosis d = DiagnoseFile("measurements/effects/extra_rotation/frf.csv");
  ASSERT_EQ(d.verdict, "effect") << d.sentence;
  ASSERT_EQ(d.verdict_effect, 0);
  const EffectScore& e = d.effects.front();
  EXPECT_STREQ(EffectName(e.kind), "extra_rotation");
  EXPECT_EQ(e.location, "saddle about x at K");
  EXPECT_GE(e.reduction, 0.7);
  EXPECT_TRUE(e.significant);
  // Its size: the README's k = 3.3e9 N m/rad, within the printed interval.
  ASSERT_FALSE(e.size.empty());
  bool found = false;
  for (const auto& p : e.size)
    if (p.name.rfind("k_", 0) == 0) {
      found = true;
      EXPECT_LT(p.ci95_lo, 3.3e9 * 1.02);
      EXPECT_GT(p.ci95_hi, 3.3e9 * 0.98);
    }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace identify
