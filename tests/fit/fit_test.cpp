#include "identify/fit/fit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

#include "support/synthetic_fit_data.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using testing::LogRelativeError;

// Correct digits of an estimate, in the manner of Ceres' NIST example: -log10 |rel error|.

TEST(Fit, RecoversKnownParametersFromExactData) {
  const ChainModel truth = testing::KnownTruth();
  const FitData data = testing::MakeSyntheticFitData(truth, 0.0);
  FitOptions options;
  options.starts = 8;
  const FitResult r = Identify(testing::DroopRein(), data, options, nullptr);
  ASSERT_TRUE(r.ok());
  const auto params = ListParameters(truth);
  const Eigen::VectorXd true_values = StartValues(params);
  for (size_t i = 0; i < params.size(); ++i)
    EXPECT_GT(LogRelativeError(r.values[static_cast<Eigen::Index>(i)], true_values[static_cast<Eigen::Index>(i)]), 5.0)
        << params[i].name << " " << r.values[static_cast<Eigen::Index>(i)];
  EXPECT_GE(r.starts_reached_best, 7);
  // The table's start column is the input model's, not where the last refinement began.
  const auto model_params = ListParameters(testing::DroopRein());
  for (const ParameterEstimate& e : r.parameters) {
    const int i = FindParameter(model_params, e.name);
    EXPECT_EQ(e.start, i >= 0 ? model_params[static_cast<size_t>(i)].spec.start : 0.0) << e.name;
  }
}

// Noise that is a moving average of white noise, z_l = e_l + a e_(l-1), has the closed-form
// correlation a / (1 + a^2) between neighbouring lines and none beyond; white noise has none.
TEST(Fit, LineCorrelationOfMovingAverageNoiseIsTheClosedForm) {
  const int L = 4000, C = 3;
  FitData data;
  data.f_hz = Eigen::VectorXd::LinSpaced(L, 1.0, 1.0 * L);
  data.channels.resize(C);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  for (const double a : {0.0, 0.6}) {
    Eigen::VectorXd r(2 * L * C);
    for (int c = 0; c < C; ++c) {
      std::complex<double> previous(n01(rng), n01(rng));
      for (int l = 0; l < L; ++l) {
        const std::complex<double> e(n01(rng), n01(rng));
        const std::complex<double> z = e + a * previous;
        previous = e;
        r[2 * (c * L + l)] = z.real();
        r[2 * (c * L + l) + 1] = z.imag();
      }
    }
    const std::vector<std::complex<double>> rho = LineCorrelation(data, r);
    if (a == 0.0) {
      EXPECT_TRUE(rho.empty()) << "white noise, |rho_1| = " << (rho.empty() ? 0.0 : std::abs(rho[0]));
    } else {
      ASSERT_EQ(rho.size(), 1u);  // one lag only: the next is within its estimation noise
      EXPECT_NEAR(rho[0].real(), a / (1 + a * a), 3.0 / std::sqrt(L * C));
      EXPECT_NEAR(rho[0].imag(), 0.0, 3.0 / std::sqrt(L * C));
    }
  }
}

TEST(Fit, WithoutMeasuredModesTheSearchUsesTheReceptance) {
  // A modal estimate that found nothing leaves the modal residuals empty: the fit must still
  // find the truth from the FRFs alone.
  const ChainModel truth = testing::KnownTruth();
  FitData data = testing::MakeSyntheticFitData(truth, 0.0);
  data.modes.clear();
  FitOptions options;
  options.starts = 4;
  const FitResult r = Identify(testing::DroopRein(), data, options, nullptr);
  ASSERT_TRUE(r.ok());
  const Eigen::VectorXd true_values = StartValues(ListParameters(truth));
  for (Eigen::Index i = 0; i < true_values.size(); ++i)
    EXPECT_GT(LogRelativeError(r.values[i], true_values[i]), 3.0) << i;
}

TEST(Fit, IntervalsCoverTheTruthWithNoise) {
  const ChainModel truth = testing::KnownTruth();
  const FitData data = testing::MakeSyntheticFitData(truth, 0.01, 7);
  FitOptions options;
  options.starts = 4;
  const FitResult r = Identify(testing::DroopRein(), data, options, nullptr);
  ASSERT_TRUE(r.ok());
  const auto params = ListParameters(truth);
  const Eigen::VectorXd tv = StartValues(params);
  int inside = 0;
  for (const auto& e : r.parameters) {
    const int i = FindParameter(params, e.name);
    if (i < 0) continue;  // the blows' tilts: the synthetic data have none, and no truth to cover
    inside += e.ci95_lo <= tv[i] && tv[i] <= e.ci95_hi;
    EXPECT_TRUE(e.identifiable) << e.name;
  }
  EXPECT_GE(inside, 8);  // 95 % intervals: 10 of 10 expected, 8 allows for chance
}

// NaN in the objective (here a measured value that is not a number, which the readers never
// let through) is reported, never hidden: no estimate, and a warning that says so.
TEST(Fit, ANonFiniteObjectiveIsReportedNotHidden) {
  FitData data = testing::MakeSyntheticFitData(testing::KnownTruth(), 0.0);
  data.channels[0].H[10] = std::complex<double>(std::numeric_limits<double>::quiet_NaN(), 0.0);
  FitOptions options;
  options.starts = 2;
  const FitResult r = Identify(testing::DroopRein(), data, options, nullptr);
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.converged());
  EXPECT_EQ(r.termination, FitTermination::kObjectiveNotFinite);
  bool warned = false;
  for (const auto& w : r.warnings)
    warned = warned || w.rfind("the objective is not a finite number at these parameters", 0) == 0;
  EXPECT_TRUE(warned) << ::testing::PrintToString(r.warnings);
}

// A budget too small to converge is said, with the budget. (Noisy data: exact data put the
// modal optimum, where the refinement starts, on the whole objective's.)
TEST(Fit, NoConvergenceWithinTheBudgetIsAWarning) {
  const FitData data = testing::MakeSyntheticFitData(testing::KnownTruth(), 0.01, 7);
  FitOptions options;
  options.starts = 1;
  options.simplex_max_evaluations = 2;
  options.refine_max_iterations = 1;
  const FitResult r = Identify(testing::DroopRein(), data, options, nullptr);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r.converged());
  EXPECT_EQ(r.termination, FitTermination::kIterationLimit);
  EXPECT_NE(r.BriefReport().find("Termination: NO_CONVERGENCE"), std::string::npos) << r.BriefReport();
  EXPECT_NE(std::find(r.warnings.begin(), r.warnings.end(),
                      "the refinement stopped before meeting its tolerance: Levenberg-Marquardt used its budget of 1 "
                      "iterations"),
            r.warnings.end())
      << ::testing::PrintToString(r.warnings);
}

// Why a fit stopped is one of FitTermination's: ok() for the three that leave an estimate and
// for an evaluation, converged() for convergence alone.
TEST(FitResult, OkAndConvergedFollowTheTermination) {
  FitResult r;
  EXPECT_FALSE(r.ok());  // nothing evaluated yet
  const std::vector<std::pair<FitTermination, std::pair<bool, bool>>> cases = {
      {FitTermination::kConverged, {true, true}},
      {FitTermination::kIterationLimit, {true, false}},
      {FitTermination::kSolverFailure, {true, false}},
      {FitTermination::kEvaluated, {true, false}},
      {FitTermination::kNoPhysicalStart, {false, false}},
      {FitTermination::kNotPhysical, {false, false}},
      {FitTermination::kObjectiveNotFinite, {false, false}},
  };
  for (const auto& [termination, expected] : cases) {
    r.termination = termination;
    EXPECT_EQ(r.ok(), expected.first) << ToString(termination);
    EXPECT_EQ(r.converged(), expected.second) << ToString(termination);
  }
  EXPECT_STREQ(ToString(FitTermination::kConverged), "CONVERGENCE");
  EXPECT_STREQ(ToString(FitTermination::kIterationLimit), "NO_CONVERGENCE");
}

// The brief report is one line, the full one a few, both plain text in the manner of Ceres'
// Solver::Summary; a fit without estimate says so and why it stopped.
TEST(FitResult, BriefAndFullReportsSayWhyTheFitStoppedAndWhatItFound) {
  const FitData data = testing::MakeSyntheticFitData(testing::KnownTruth(), 0.0);
  FitOptions options;
  options.starts = 2;
  const FitResult r = Identify(testing::DroopRein(), data, options, nullptr);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r.converged());
  EXPECT_EQ(r.termination, FitTermination::kConverged);
  const std::string brief = r.BriefReport();
  EXPECT_EQ(brief.find('\n'), std::string::npos) << brief;
  EXPECT_EQ(brief.rfind("identify fit: Objective: ", 0), 0u) << brief;
  EXPECT_NE(brief.find("Starts at best: " + std::to_string(r.starts_reached_best) + "/2"), std::string::npos) << brief;
  EXPECT_NE(brief.find("Termination: CONVERGENCE"), std::string::npos) << brief;
  const std::string full = r.FullReport();
  for (const std::string& row : {std::string("Free parameters"), std::string("Objective"), std::string("Misfit"),
                                 std::string("Identifiable parameters"), std::string("Starts at the best optimum"),
                                 std::string("Time"), std::string("Termination                   CONVERGENCE")})
    EXPECT_NE(full.find(row), std::string::npos) << row << " in\n" << full;

  FitData broken = data;
  broken.channels[0].H[10] = std::complex<double>(std::numeric_limits<double>::quiet_NaN(), 0.0);
  const FitResult none = Identify(testing::DroopRein(), broken, options, nullptr);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.BriefReport(), "identify fit: no estimate, Termination: OBJECTIVE_NOT_FINITE");
  EXPECT_NE(none.FullReport().find("Warning: the objective is not a finite number"), std::string::npos)
      << none.FullReport();
}

// An evaluation without optimisation is a result with an estimate that did not converge.
TEST(FitResult, EvaluateAtIsAnEvaluation) {
  const ChainModel model = testing::DroopRein();
  const FitData data = testing::MakeSyntheticFitData(testing::KnownTruth(), 0.0);
  const IdentificationProblem problem(model, data, ObjectiveWeightsOf(data));
  const FitResult r = EvaluateAt(problem, problem.StartX(), false, {});
  EXPECT_EQ(r.termination, FitTermination::kEvaluated);
  EXPECT_TRUE(r.ok());
  EXPECT_FALSE(r.converged());
}

}  // namespace
}  // namespace identify
