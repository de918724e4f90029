#include "identify/stability/stability.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Cholesky>

#include "identify/model/parameters.hpp"
#include "support/cli_files.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

// A 100 kg body on a translation along x at 40 Hz, 3 % damping (and optionally one along y at 55 Hz).
ChainModel Translations(bool with_y) {
  const double m = 100, wx = 2 * M_PI * 40, wy = 2 * M_PI * 55;
  // json::array: a one-element brace list would be the element itself with clang (CWG 2137).
  nlohmann::json dofs = nlohmann::json::array(
      {testing::Translation("x", {1, 0, 0}, testing::Range(m * wx * wx), testing::Range(2 * 0.03 * m * wx))});
  if (with_y)
    dofs.push_back(
        testing::Translation("y", {0, 1, 0}, testing::Range(m * wy * wy), testing::Range(2 * 0.03 * m * wy)));
  return testing::ParseOk(testing::OneBodyModel(dofs).dump());
}

StabilityOptions Slotting(int teeth, double lo, double hi, int points) {
  StabilityOptions o;
  o.cut = {teeth, 7e8, 0.3, 0, 180};
  o.rpm = SpeedGrid(lo, hi, points);
  return o;
}

TEST(ModelStability, OfAOneDofModelBottomsOutAtTheClosedForm) {
  // The model's route (assembly, poles, modal receptance at P) to the 1-DOF closed form
  // a_min = 8 k zeta (1 + zeta) / (N Kt Kr) of zero_order_test.
  const ChainModel model = Translations(false);
  const StabilityResult r = ModelStability(model, Slotting(3, 100, 3000, 500));
  const double k = 100 * std::pow(2 * M_PI * 40, 2);
  EXPECT_NEAR(r.min_depth_m / (8 * k * 0.03 * 1.03 / (3 * 7e8 * 0.3)) - 1, 0, 1e-6);
  EXPECT_TRUE(r.depth_lo_m.empty());
  EXPECT_NE(r.band_method.find("no covariance"), std::string::npos);
}

TEST(ModelStability, BySemiDiscretizationAgreesWithTheZeroOrderSolutionOnATwoDofModel) {
  const ChainModel model = Translations(true);
  StabilityOptions o = Slotting(4, 300, 1500, 40);
  const StabilityResult zoa = ModelStability(model, o);
  o.method = StabilityMethod::kSemiDiscretization;
  const StabilityResult sd = ModelStability(model, o);
  for (size_t i = 0; i < o.rpm.size(); ++i)
    EXPECT_NEAR(sd.boundary.depth_m[i] / zoa.boundary.depth_m[i] - 1, 0, 0.05) << o.rpm[i] << " rpm";
}

/// A covariance of the model's k_x and b_x: relative standard deviations 2 % and 5 %, correlation 0.3.
FittedCovariance CovarianceOf(const ChainModel& model, double scale = 1.0) {
  const auto params = ListParameters(model);
  const Eigen::VectorXd v = StartValues(params);
  const double sk = 0.02 * v[FindParameter(params, "k_x")], sb = 0.05 * v[FindParameter(params, "b_x")];
  FittedCovariance covariance;
  covariance.names = {"k_x", "b_x"};
  covariance.matrix.resize(2, 2);
  covariance.matrix << sk * sk, 0.3 * sk * sb, 0.3 * sk * sb, sb * sb;
  covariance.matrix *= scale;
  return covariance;
}

TEST(ModelStability, BandFromTheCovarianceHoldsTheDepthAndScalesWithTheStandardDeviation) {
  const StabilityOptions o = Slotting(3, 200, 2000, 100);
  const StabilityResult r = ModelStability(Translations(false), o, CovarianceOf(Translations(false)));
  const StabilityResult r4 = ModelStability(Translations(false), o, CovarianceOf(Translations(false), 4.0));
  ASSERT_EQ(r.depth_lo_m.size(), o.rpm.size());
  EXPECT_EQ(r.band_parameters, 2);
  EXPECT_NE(r.band_method.find("linearisation"), std::string::npos);
  // Linear in the standard deviation, except at the few speeds where the lowest lobe changes
  // within the difference step (the minimum over lobes has a kink there): 95 % of the speeds.
  int finite = 0, linear = 0;
  for (size_t i = 0; i < o.rpm.size(); ++i) {
    if (!std::isfinite(r.boundary.depth_m[i])) continue;
    ++finite;
    EXPECT_LT(r.depth_lo_m[i], r.boundary.depth_m[i]) << o.rpm[i];
    EXPECT_GT(r.depth_hi_m[i], r.boundary.depth_m[i]) << o.rpm[i];
    const double half = r.depth_hi_m[i] - r.boundary.depth_m[i], half4 = r4.depth_hi_m[i] - r4.boundary.depth_m[i];
    linear += std::abs(half4 / half - 2.0) < 0.2;
  }
  std::printf("band linear in the standard deviation at %d of %d speeds\n", linear, finite);
  EXPECT_GE(linear, 0.95 * finite);
}

TEST(ModelStability, BandAgreesWithSamplingTheCovarianceAtTheLowestSpeedOfTheLobes) {
  // 400 draws of (k_x, b_x) from the covariance: the 2.5 and 97.5 % quantiles of the critical depth
  // at the speed of the lowest boundary match the linearised band within 15 % of its width.
  const ChainModel model = Translations(false);
  const FittedCovariance covariance = CovarianceOf(model);
  StabilityOptions o = Slotting(3, 200, 2000, 100);
  const StabilityResult r = ModelStability(model, o, covariance);
  size_t at = 0;
  for (size_t i = 0; i < o.rpm.size(); ++i)
    if (r.boundary.depth_m[i] < r.boundary.depth_m[at]) at = i;
  o.rpm = {o.rpm[at]};
  o.band = false;
  const auto params = ListParameters(model);
  const Eigen::VectorXd v = StartValues(params);
  const Eigen::Matrix2d L = covariance.matrix.llt().matrixL();
  std::mt19937 rng(7);
  std::normal_distribution<double> z;
  std::vector<double> depths;
  for (int s = 0; s < 400; ++s) {
    Eigen::VectorXd w = v;
    const Eigen::Vector2d d = L * Eigen::Vector2d(z(rng), z(rng));
    w[FindParameter(params, "k_x")] += d[0];
    w[FindParameter(params, "b_x")] += d[1];
    depths.push_back(ModelStability(WithParameterValues(model, params, w), o).boundary.depth_m[0]);
  }
  std::sort(depths.begin(), depths.end());
  const double lo = depths[10], hi = depths[389], width = r.depth_hi_m[at] - r.depth_lo_m[at];
  std::printf("at %.0f rpm: band [%.5f, %.5f] mm, sampled quantiles [%.5f, %.5f] mm\n", r.boundary.rpm[at],
              1e3 * r.depth_lo_m[at], 1e3 * r.depth_hi_m[at], 1e3 * lo, 1e3 * hi);
  EXPECT_NEAR(lo, r.depth_lo_m[at], 0.15 * width);
  EXPECT_NEAR(hi, r.depth_hi_m[at], 0.15 * width);
}

TEST(ModelStability, OfTheShippedMachineHasFiniteLobesByBothMethods) {
  const ChainModel model = testing::DroopRein();
  StabilityOptions o = Slotting(4, 500, 6000, 30);
  const StabilityResult zoa = ModelStability(model, o);
  o.method = StabilityMethod::kSemiDiscretization;
  const StabilityResult sd = ModelStability(model, o);
  for (size_t i = 0; i < o.rpm.size(); ++i) {
    EXPECT_TRUE(std::isfinite(zoa.boundary.depth_m[i]) && zoa.boundary.depth_m[i] > 0) << o.rpm[i];
    EXPECT_NEAR(sd.boundary.depth_m[i] / zoa.boundary.depth_m[i] - 1, 0, 0.05) << o.rpm[i] << " rpm";
  }
}

TEST(ModelStability, OfACausalHystereticJointIsSolvedLineByLine) {
  ChainModel model = Translations(false);
  model.dofs[0].damping_model = DampingModel::kHysteretic;
  model.dofs[0].damping = {0, 0, 0, true};  // the loss factor is the joint's only damping
  model.dofs[0].loss_factor = {0.06, 0.06, 0.06, true};
  model.dofs[0].reference_hz = 40;
  const StabilityResult r = ModelStability(model, Slotting(3, 100, 3000, 200));
  // Close to the frequency-independent hysteretic figure: min Re G = -1 / (2 k eta) at
  // w^2 = w_n^2 (1 + eta), a_min = 4 k eta / (N Kt Kr) (the causal joint's storage stiffness
  // differs from k by a fraction of eta near w_ref).
  const double k = 100 * std::pow(2 * M_PI * 40, 2);
  EXPECT_NEAR(r.min_depth_m / (4 * k * 0.06 / (3 * 7e8 * 0.3)), 1.0, 0.05);
}

}  // namespace
}  // namespace identify
