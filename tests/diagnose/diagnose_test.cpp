// The diagnosis on the shipped datasets: the plain machine has nothing to diagnose; a dataset with
// an extra joint rotation is named, placed and its gap removed. (Every effects dataset is checked
// in tests/figures/diagnose_figures_test.cpp; these two keep the test run short.)
#include "identify/diagnose/diagnose.hpp"
#include "identify/report/diagnose_report.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/modal/receptance.hpp"
#include "identify/model/parameters.hpp"

#include "identify/diagnose/effects.hpp"
#include "identify/estimation/modal_estimation.hpp"
#include "identify/fit/fit_data.hpp"
#include "identify/fit/refine.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/model/model_io.hpp"
#include "support/synthetic_fit_data.hpp"
#include "support/test_models.hpp"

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
  EXPECT_EQ(d.verdict, Verdict::kNone) << VerdictSentence(d);
  EXPECT_EQ(d.verdict_effect, -1);
  ASSERT_FALSE(d.gap.bands.empty());
  double share = 0;
  for (const auto& b : d.gap.bands) share += b.share;
  EXPECT_NEAR(share, 1.0, 1e-9);
}

// The whole way (base fit, gap, candidate refits, held-out scores, verdict) with one kind of
// candidate, a few starts: the end-to-end diagnosis the sanitizer run keeps (the two tests beside
// it try every kind and are labelled long).
TEST(Diagnose, OnTheReferenceMachineNoToolModeCandidateCounts) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  Diagnostics diagnostics;
  auto read = ReadFrfFile("measurements/droop_rein/frf.csv", &diagnostics);
  const FrfData measured = ToReceptance(ValueOrThrow(std::move(read), diagnostics));
  DiagnosisOptions options;
  options.fit.starts = 4;
  options.kinds = {EffectKind::kToolMode};
  const Diagnosis d = DiagnoseMeasurement(model, measured, {}, options, nullptr);
  EXPECT_EQ(d.verdict, Verdict::kNone) << VerdictSentence(d);
  ASSERT_FALSE(d.candidates.empty());
  for (const EffectScore& e : d.candidates) {
    SCOPED_TRACE(e.location);
    EXPECT_EQ(e.kind, EffectKind::kToolMode);
    EXPECT_TRUE(e.ok);
    EXPECT_FALSE(e.significant);
    EXPECT_GT(e.extra_parameters, 0);
    // Each candidate is measured against the base fit's gap, its reduction is that gap's.
    EXPECT_EQ(e.gap_before, d.gap.total);
    EXPECT_NEAR(e.reduction, (e.gap_before - e.gap_after) / e.gap_before, 1e-12);
    // Below the reduction that can count, the held-out refits are spared.
    if (e.reduction < options.min_reduction) EXPECT_TRUE(std::isnan(e.heldout_gain));
  }
  EXPECT_TRUE(d.added.empty());
  EXPECT_TRUE(d.disturbances.empty());
  // The JSON scripts read: nothing added, every candidate ranked, no disturbance.
  FitData data;
  DiagnoseRun run{"models/droop_rein.json", "frf.csv", "identify diagnose", &model, &measured, &data, nullptr, &d};
  const nlohmann::json j = DiagnosisJson(run);
  EXPECT_EQ(j["verdict"], "none");
  ASSERT_TRUE(j["effects"].is_array());
  EXPECT_TRUE(j["effects"].empty());
  EXPECT_EQ(j["candidates"].size(), d.candidates.size());
  EXPECT_TRUE(j["candidates"][0].contains("equivalent"));
  ASSERT_TRUE(j["disturbances"].is_array());
  EXPECT_TRUE(j["disturbances"].empty());
  EXPECT_EQ(j["disturbance_fit_shift"], 0.0);
}

TEST(Diagnose, ExtraSaddleRotationIsNamedPlacedAndRemovesTheGap) {
  const Diagnosis d = DiagnoseFile("measurements/effects/extra_rotation/frf.csv");
  ASSERT_EQ(d.verdict, Verdict::kEffect) << VerdictSentence(d);
  ASSERT_EQ(d.verdict_effect, 0);
  const EffectScore& e = d.candidates.front();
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
  // Its fitted pivot: the README's K = (1.85, 0, 5.5), within the printed intervals.
  int placed = 0;
  for (const auto& p : e.size)
    if (p.name == "pivot_y_saddle_rx" || p.name == "pivot_z_saddle_rx") {
      const double truth = p.name == "pivot_y_saddle_rx" ? 0.0 : 5.5;
      EXPECT_LT(p.ci95_lo, truth) << p.name;
      EXPECT_GT(p.ci95_hi, truth) << p.name;
      ++placed;
    }
  EXPECT_EQ(placed, 2);
}

// An extra rotation whose line misses its body's joint: the candidate's pivot, started at the
// joint, is fitted to where the truth's is (within its interval), and its stiffness with it.
TEST(Diagnose, AnExtraRotationOffItsJointIsPlacedByItsFittedPivot) {
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(testing::DroopRein(), {}, EffectKind::kExtraRotation, "saddle about x at K", &c));
  ChainModel truth = c.model;
  CompliantDof& w = truth.dofs.back();
  const Eigen::Vector3d K = w.pivot, off(0.0, 0.3, -0.4);
  for (int a : {1, 2}) {
    ASSERT_FALSE(w.pivot_spec[a].fixed);
    ASSERT_GT(K[a] + off[a], w.pivot_spec[a].lower);
    ASSERT_LT(K[a] + off[a], w.pivot_spec[a].upper);
    w.pivot_spec[a].start = w.pivot[a] = K[a] + off[a];
  }
  const FitData data = testing::MakeSyntheticFitData(truth, 0.01, 5);
  const auto params = ListParameters(c.model);
  const Eigen::VectorXd start = StartValues(params);  // the machine at the truth, the pivot at K
  const FitResult r = RefineFit(c.model, data, start, {});
  ASSERT_TRUE(r.ok());
  const Eigen::VectorXd tv = StartValues(ListParameters(truth));
  int checked = 0;
  for (const auto& p : r.parameters) {
    const int i = FindParameter(params, p.name);  // -1: a blow's tilt
    if (i >= 0 && (p.name.rfind("pivot_", 0) == 0 || p.name == "k_saddle_rx")) {
      EXPECT_LT(p.ci95_lo, tv[i]) << p.name;
      EXPECT_GT(p.ci95_hi, tv[i]) << p.name;
      EXPECT_GT(testing::LogRelativeError(p.value, tv[i]), 1.3) << p.name;  // within 5 %
      ++checked;
    }
  }
  EXPECT_EQ(checked, 3);  // pivot_y, pivot_z, k
}

// The gap's noise floor scales with the noise's long-run variance: with moving-average noise
// e_l + theta e_(l-1) between lines, rho_1 = theta / (1 + theta^2) and the factor is 1 + 2 rho_1.
TEST(Diagnose, NoiseFloorFactorIsTheLongRunVarianceOfMovingAverageNoise) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  FitData data;
  const int L = 4000;
  data.f_hz = Eigen::VectorXd::LinSpaced(L, 20.0, 400.0);
  data.omega = AngularFrequencies(data.f_hz);
  data.band_lo_hz = 20.0;
  data.band_hi_hz = 400.0;
  const auto params = ListParameters(model);
  const Mbk mbk = AssembleMbk(model, params, StartValues(params));
  const ReceptanceMatrix H = ObservedReceptance(mbk, ComputePoles(mbk), data.omega, data.window_power);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, std::sqrt(0.5));
  const double theta = 0.6, sigma = 1e-9;
  for (int exc = 0; exc < 2; ++exc)
    for (int resp = 0; resp < 3; ++resp) {
      FitChannel ch;
      ch.name = std::string("H") + "xyz"[resp] + "xyz"[exc];
      ch.response = resp;
      ch.excitation = exc;
      ch.sigma = Eigen::VectorXd::Constant(L, sigma);
      ch.coherence = Eigen::VectorXd::Ones(L);
      ch.H = H.col(3 * resp + exc);
      std::complex<double> previous(n(rng), n(rng));
      for (int l = 0; l < L; ++l) {
        const std::complex<double> e(n(rng), n(rng));
        ch.H[l] += sigma * (e + theta * previous) / std::sqrt(1 + theta * theta);
        previous = e;
      }
      data.channels.push_back(ch);
    }
  // Without a modal estimate the reference is the model itself, and its residuals are the noise.
  const IdentificationProblem p(model, data, ObjectiveWeights{0.0, 0.0, 1.0, 0.0});
  const GapBreakdown g = AnalyseGap(p, p.StartX(), ModalEstimate{});
  const double rho1 = theta / (1 + theta * theta);
  EXPECT_NEAR(g.noise_correlation_factor, 1 + 2 * rho1, 0.06);
  EXPECT_EQ(g.total, 0.0);
}

// The outcomes' names are those of the JSON document.
TEST(Diagnose, OutcomesHaveTheirDocumentNames) {
  EXPECT_STREQ(ToString(Verdict::kEffect), "effect");
  EXPECT_STREQ(ToString(Verdict::kNone), "none");
  EXPECT_STREQ(ToString(Verdict::kUnexplained), "unexplained");
  EXPECT_STREQ(ToString(ModeMatch::kMatched), "matched");
  EXPECT_STREQ(ToString(ModeMatch::kMissing), "missing");
  EXPECT_STREQ(ToString(ModeMatch::kExtra), "extra");
}

}  // namespace
}  // namespace identify
