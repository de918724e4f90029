// The acceptance figures of the main job, each against a truth the fit does not see:
//  - known truth: a virtual hammer test (the tool's time-domain test, noise of the shipped
//    droop_rein data) of the reference machine; the fit from the shipped model's start values
//    recovers every stiffness within 2 % and every damping within 10 %;
//  - coverage: over 50 noise seeds the true value lies inside the printed 95 % interval in at
//    least 90 % of the cases (all parameters together; each one is printed);
//  - start independence: on measurements/droop_rein/frf.csv, at least 95 % of 64 starts spread
//    over the whole box (two decades either side of the start values) reach the same optimum.
// Minutes, not seconds: its own test program, label "figures" (ctest -L figures / -LE figures).
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <cmath>

#include "identify/fit/fit.hpp"
#include "identify/fit/refine.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/model/model_io.hpp"
#include "support/test_models.hpp"
#include "support/virtual_test_fit.hpp"

namespace identify {
namespace {

// The reference machine: k and b fitted to shared/data/droop_rein/frf.csv (the calibration of
// the virtual hammer test's noise); its values are not the shipped model's start values.
ChainModel ReferenceMachine() {
  return LoadChainModelOrThrow(testing::SourcePath("tests/simulate/data/droop_rein_calibration.json"));
}

Eigen::VectorXd TrueFreeValues(const ChainModel& truth, const FitResult& r) {
  const auto params = ListParameters(truth);
  const Eigen::VectorXd all = StartValues(params);
  Eigen::VectorXd out(static_cast<Eigen::Index>(r.parameters.size()));
  for (size_t i = 0; i < r.parameters.size(); ++i) {
    out[static_cast<Eigen::Index>(i)] = std::numeric_limits<double>::quiet_NaN();
    for (size_t j = 0; j < params.size(); ++j)
      if (params[j].name == r.parameters[i].name) out[static_cast<Eigen::Index>(i)] = all[static_cast<Eigen::Index>(j)];
  }
  return out;
}

// k_ and b_: the machine's parameters, which have a truth.
bool IsMachineParameter(const ParameterEstimate& e) { return e.name.rfind("k_", 0) == 0 || e.name.rfind("b_", 0) == 0; }

TEST(Figures, AVirtualHammerTestGivesBackTheTruth) {
  const ChainModel truth = ReferenceMachine(), model = testing::DroopRein();
  HammerTestOptions test;
  test.seed = 1;
  const FitData data = testing::VirtualTestFitData(truth, model, test);
  FitOptions options;  // the command's defaults
  const FitResult r = Identify(model, data, options, nullptr);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.converged());
  const Eigen::VectorXd tv = TrueFreeValues(truth, r);
  for (size_t i = 0; i < r.parameters.size(); ++i) {
    const ParameterEstimate& e = r.parameters[i];
    if (!IsMachineParameter(e)) continue;  // the blows' mean tilts are the test's, random per seed
    const double err = e.value / tv[static_cast<Eigen::Index>(i)] - 1.0;
    std::printf("%-8s true %.4g  fitted %.4g  error %+.2f %%  95%% [%.4g, %.4g]\n", e.name.c_str(),
                tv[static_cast<Eigen::Index>(i)], e.value, 100 * err, e.ci95_lo, e.ci95_hi);
    EXPECT_LT(std::abs(err), e.name.rfind("k_", 0) == 0 ? 0.02 : 0.10) << e.name;
  }
}

// Per parameter the test prints the share inside and the mean and spread of (estimate - truth)
// / printed sigma (0 and 1 for unbiased, honest intervals). The intervals cover the truth because
// the fit accounts for
//  - the blows' mean tilt (blow_<b>_<c>, fitted): the H1 average of five blows keeps it, and it
//    mixes the other column of H into each channel, a systematic error the per-line sigma does
//    not describe;
//  - the noise's correlation between neighbouring lines (FitResult::noise_line_correlation),
//    which widens the covariance.
// The shortfall from the nominal 95 % is the exponential-window correction's (the force noise
// and the hammer's scatter matter little); the weights of the modal terms do not change it.
TEST(Figures, The95PercentIntervalsCoverTheTruthOver50Seeds) {
  const ChainModel truth = ReferenceMachine(), model = testing::DroopRein();
  constexpr int kSeeds = 50;
  FitOptions options;
  // Fewer starts than the command's 64 (the multistart as it is, from the model's start vector
  // and a design over the box): what is measured here is the intervals, not the search, and the
  // search reaches the same optimum from 8 (the start-independence figure is the search's test).
  options.starts = 8;
  options.threads = 1;  // ctest runs two programs at once on this 2-core machine
  std::vector<int> inside;
  std::vector<double> z1, z2;  // sums of standardised errors and of their squares, per parameter
  std::vector<std::string> names;
  int fits = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    HammerTestOptions test;
    test.seed = static_cast<std::uint64_t>(seed);
    const FitData data = testing::VirtualTestFitData(truth, model, test);
    const FitResult r = Identify(model, data, options, nullptr);
    ASSERT_TRUE(r.ok()) << "seed " << seed;
    const Eigen::VectorXd tv = TrueFreeValues(truth, r);
    size_t m = 0;  // index among the machine's parameters
    for (size_t i = 0; i < r.parameters.size(); ++i) {
      const ParameterEstimate& e = r.parameters[i];
      if (!IsMachineParameter(e)) continue;
      const double t = tv[static_cast<Eigen::Index>(i)];
      if (names.size() <= m) names.push_back(e.name), inside.push_back(0), z1.push_back(0.0), z2.push_back(0.0);
      inside[m] += e.ci95_lo <= t && t <= e.ci95_hi;
      const double z = (std::log(e.value) - std::log(t)) / e.std_x;
      z1[m] += z;
      z2[m] += z * z;
      ++m;
    }
    ++fits;
  }
  int all = 0;
  for (size_t i = 0; i < inside.size(); ++i) {
    all += inside[i];
    // RMS of (estimate - truth) / printed standard deviation: 1 if the intervals are honest.
    // and the mean: a bias shows in it, a too narrow interval in the spread about it.
    const double mean = z1[i] / fits;
    std::printf("%-8s inside %2d / %d  (%.0f %%)  rms z %.2f  mean z %+.2f  sd z %.2f\n", names[i].c_str(), inside[i],
                fits, 100.0 * inside[i] / fits, std::sqrt(z2[i] / fits), mean,
                std::sqrt(std::max(0.0, z2[i] / fits - mean * mean)));
  }
  const int cases = fits * static_cast<int>(inside.size());
  std::printf("overall  inside %d / %d  (%.1f %%)\n", all, cases, 100.0 * all / cases);
  EXPECT_GE(all, 0.9 * cases);
}

TEST(Figures, StartsOverTheWholeBoxReachTheSameOptimumOnTheShippedData) {
  const ChainModel model = testing::DroopRein();
  Diagnostics d;
  const FrfData measured = ToReceptance(*ReadFrfFile(testing::SourcePath("measurements/droop_rein/frf.csv"), &d));
  FitData fd = *PrepareFitData(measured, model, {}, &d);
  ModalEstimationOptions eo;
  eo.band_lo_hz = fd.band_lo_hz;
  eo.band_hi_hz = fd.band_hi_hz;
  const ModalEstimate estimate = EstimateModes(measured, eo);
  ASSERT_TRUE(estimate.ok());
  AttachMeasuredModes(estimate, &fd);
  FitOptions options;
  options.starts = 64;
  options.start_spread_decades = 2.0;  // the model's bounds are start / 100 .. start x 100
  const FitResult r = Identify(model, fd, options, nullptr);
  ASSERT_TRUE(r.ok());
  std::printf("starts reaching the best: %d of %d (the fit's count)\n", r.starts_reached_best, r.starts_total);
  EXPECT_GE(r.starts_reached_best, 0.95 * 64);
  // Independently of the fit's bookkeeping: refine every distinct end point of a start on the
  // whole objective and compare its objective with the best (within 1 %).
  std::vector<Eigen::VectorXd> ends;
  std::vector<double> end_objective;
  int reached = 0;
  for (const Eigen::VectorXd& v : r.start_values) {
    double obj = std::numeric_limits<double>::infinity();
    for (size_t e = 0; e < ends.size(); ++e)
      if (v.size() == ends[e].size() && ((v.array() / ends[e].array()).log().abs() < 0.02).all())
        obj = end_objective[e];
    if (!std::isfinite(obj) && v.size() > 0) {
      const FitResult rf = RefineFit(model, fd, v, options, RefineOptions{200, false});
      obj = rf.ok() ? rf.objective : obj;
      ends.push_back(v);
      end_objective.push_back(obj);
    }
    reached += obj <= r.objective * 1.01;
  }
  std::printf(
      "starts whose end point refines to within 1 %% of the best objective: %d of %zu (%zu distinct end points)\n",
      reached, r.start_values.size(), ends.size());
  EXPECT_GE(reached, 0.95 * 64);
}

}  // namespace
}  // namespace identify
