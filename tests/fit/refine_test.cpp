#include "identify/fit/refine.hpp"

#include <gtest/gtest.h>

#include "identify/model/parameters.hpp"
#include "support/synthetic_fit_data.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using testing::LogRelativeError;

TEST(RefineFit, FromNearTheOptimumItReachesTheTruthOfExactData) {
  const ChainModel truth = testing::KnownTruth();
  const FitData data = testing::MakeSyntheticFitData(truth, 0.0);
  const auto params = ListParameters(truth);
  const Eigen::VectorXd tv = StartValues(params);
  Eigen::VectorXd start = tv;
  for (Eigen::Index q = 0; q < start.size(); ++q) start[q] *= q % 2 ? 1.08 : 0.93;  // a few per cent off
  const FitResult r = RefineFit(testing::DroopRein(), data, start, {});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.converged());
  for (Eigen::Index q = 0; q < tv.size(); ++q)
    EXPECT_GT(LogRelativeError(r.values[q], tv[q]), 5.0) << params[static_cast<size_t>(q)].name;
  EXPECT_EQ(r.starts_total, 1);
  EXPECT_EQ(r.starts_reached_best, 1);
  for (const auto& p : r.parameters) EXPECT_TRUE(p.identifiable) << p.name;
}

TEST(RefineFit, WithoutCovarianceTheIntervalsAreUnknown) {
  const ChainModel truth = testing::KnownTruth();
  const FitData data = testing::MakeSyntheticFitData(truth, 0.01, 3);
  RefineOptions o;
  o.with_covariance = false;
  o.max_iterations = 5;
  const FitResult r = RefineFit(testing::DroopRein(), data, StartValues(ListParameters(truth)), {}, o);
  ASSERT_TRUE(r.ok());
  for (const auto& p : r.parameters) {
    EXPECT_TRUE(std::isnan(p.std_x)) << p.name;
    EXPECT_FALSE(p.identifiable) << p.name;
  }
  EXPECT_GT(r.misfit_total, 0.0);
}

TEST(RefineFit, StartValuesAreClampedToTheBounds) {
  const ChainModel model = testing::DroopRein();
  const FitData data = testing::MakeSyntheticFitData(testing::KnownTruth(), 0.0);
  const auto params = ListParameters(model);
  Eigen::VectorXd v = StartValues(params);
  v[0] = params[0].spec.upper * 1e3;  // k_theta far above its bound
  RefineOptions o;
  o.max_iterations = 1;
  const FitResult r = RefineFit(model, data, v, {}, o);
  ASSERT_TRUE(r.ok());
  EXPECT_LE(r.values[0], params[0].spec.upper * (1 + 1e-12));
}

}  // namespace
}  // namespace identify
