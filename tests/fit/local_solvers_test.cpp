// The local solvers on degenerate problems: nothing to fit is an answer, not a Ceres abort.
#include "fit/local_solvers.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "support/synthetic_fit_data.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

TEST(LevenbergMarquardt, NoMeasuredModesAndNoReceptanceTermReturnsTheStart) {
  const ChainModel m = testing::DroopRein();
  FitData d = testing::MakeSyntheticFitData(m, 0.0);
  d.modes.clear();  // no modal estimate: no modal residuals
  const IdentificationProblem p(m, d, {});
  ASSERT_EQ(p.num_modal_residuals(), 0);
  const internal::LocalResult r = internal::LevenbergMarquardt(p, p.StartX(), false, 20);
  EXPECT_TRUE(std::isfinite(r.cost));
  EXPECT_EQ(r.x, p.StartX());
  EXPECT_NE(r.message.find("no residual"), std::string::npos) << r.message;
  // With the receptance, the same problem is solved normally.
  const internal::LocalResult s = internal::LevenbergMarquardt(p, p.StartX(), true, 5);
  EXPECT_TRUE(std::isfinite(s.cost));
}

}  // namespace
}  // namespace identify
