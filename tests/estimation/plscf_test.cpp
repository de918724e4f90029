#include "identify/estimation/plscf.hpp"

#include <gtest/gtest.h>

#include "support/synthetic_frf.hpp"

namespace identify {
namespace {

// The pole of `order` nearest to s.
std::complex<double> Nearest(const PlscfOrder& order, std::complex<double> s) {
  std::complex<double> best = 0.0;
  for (Eigen::Index p = 0; p < order.s.size(); ++p)
    if (std::abs(order.s[p] - s) < std::abs(best - s)) best = order.s[p];
  return best;
}

// The z-domain model N(z)/D(z), z = exp(i w dt), is not the continuous-time rational model of the
// data: it approximates it, better with every order. On noise-free data the poles converge to the
// true ones (measured: worst relative error 1.7e-2 at order 8, 1.1e-5 at 12, 7.7e-8 at 20 with two
// references; 2e-1, 1e-3, 3.6e-5, 9e-8 at 8, 16, 20, 30 with one).
double WorstError(const PlscfOrder& order, const std::vector<testing::SyntheticMode>& modes) {
  double worst = 0.0;
  for (const auto& m : modes) {
    const auto s = testing::PoleOf(m);
    worst = std::max(worst, std::abs(Nearest(order, s) - s) / std::abs(s));
  }
  return worst;
}

TEST(Plscf, ConvergesToTheTruePolesOfNoiseFreeData) {
  const auto modes = testing::ReferenceMachineModes();
  const FrfData data = testing::MakePointFrf(modes, testing::AnalyserLines());
  const FrfMatrix H = BuildFrfMatrix(data, 0, 0);
  ASSERT_EQ(H.num_references(), 2);
  const auto orders = EstimatePolesPlscf(H, 30);
  ASSERT_EQ(orders.size(), 30u);
  EXPECT_EQ(orders[11].order, 12);
  EXPECT_LT(WorstError(orders[11], modes), 1e-4);
  EXPECT_LT(WorstError(orders[19], modes), 1e-6);
  EXPECT_LT(WorstError(orders[29], modes), 1e-7);
  // Participation vectors are unit vectors of length 2.
  EXPECT_EQ(orders[7].participation.rows(), 2);
  EXPECT_NEAR(orders[7].participation.col(0).norm(), 1.0, 1e-12);
  // Poles are listed by increasing Im s, all with Im s > 0.
  for (Eigen::Index p = 1; p < orders[11].s.size(); ++p) EXPECT_GE(orders[11].s[p].imag(), orders[11].s[p - 1].imag());
  EXPECT_GT(orders[11].s[0].imag(), 0.0);
}

TEST(Plscf, SingleReferenceCommonDenominator) {
  const auto modes = testing::ReferenceMachineModes();
  FrfData data = testing::MakePointFrf(modes, testing::AnalyserLines());
  for (auto& ch : data.channels) ch.response_dof = ch.excitation_dof = "", ch.response = ch.excitation = 0;
  const FrfMatrix H = BuildFrfMatrix(data, 0, 0);
  ASSERT_EQ(H.num_references(), 1);
  const auto orders = EstimatePolesPlscf(H, 30);
  EXPECT_LT(WorstError(orders[19], modes), 1e-4);
  EXPECT_LT(WorstError(orders[29], modes), 1e-6);
  EXPECT_EQ(PlscfSamplingTime(H), 1.0 / (2.0 * 500.0));
}

// The orders are solved in parallel, each in its own slot: the poles on two threads are those on
// one, bit for bit, and the progress callback is called once per order.
TEST(Plscf, TheOrdersOnTwoThreadsAreThoseOnOne) {
  const FrfData data = testing::MakePointFrf(testing::ReferenceMachineModes(), testing::AnalyserLines(), 0.02);
  const FrfMatrix H = BuildFrfMatrix(data, 0, 0);
  int calls = 0;
  const auto one = EstimatePolesPlscf(H, 24, {}, 1);
  const auto two = EstimatePolesPlscf(
      H, 24, [&] { ++calls; }, 2);
  EXPECT_EQ(calls, 24);
  ASSERT_EQ(one.size(), two.size());
  for (size_t k = 0; k < one.size(); ++k) {
    EXPECT_EQ(two[k].order, static_cast<int>(k) + 1);
    ASSERT_EQ(one[k].s.size(), two[k].s.size()) << "order " << k + 1;
    EXPECT_EQ(one[k].s, two[k].s) << "order " << k + 1;
    EXPECT_EQ(one[k].participation, two[k].participation) << "order " << k + 1;
  }
}

}  // namespace
}  // namespace identify
