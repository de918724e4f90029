// The pairing of measured modes (rows) with model modes (columns): a minimum-cost assignment,
// checked on small cases worked by hand and against every permutation on random matrices.
#include "fit/assignment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <set>

namespace identify {
namespace {

using internal::MinimumCostAssignment;

// Sum of the assigned costs (unassigned rows cost nothing).
double AssignedCost(const Eigen::MatrixXd& cost, const std::vector<int>& assign) {
  double total = 0.0;
  for (size_t i = 0; i < assign.size(); ++i)
    if (assign[i] >= 0) total += cost(static_cast<Eigen::Index>(i), assign[i]);
  return total;
}

// The least total over all ways to give min(rows, cols) rows distinct columns: every
// permutation of the matrix squared up with zero-cost dummies (n <= 7).
double LeastCostByEnumeration(const Eigen::MatrixXd& cost) {
  const Eigen::Index n = std::max(cost.rows(), cost.cols());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  a.topLeftCorner(cost.rows(), cost.cols()) = cost;
  std::vector<int> perm(static_cast<size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double total = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) total += a(i, perm[static_cast<size_t>(i)]);
    best = std::min(best, total);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

TEST(MinimumCostAssignment, SolvesASmallSquareCaseWorkedByHand) {
  Eigen::MatrixXd cost(3, 3);
  cost << 4, 1, 3,  //
      2, 0, 5,      //
      3, 2, 2;
  // The six permutations cost 4+0+2, 4+5+2, 1+2+2, 1+5+3, 3+2+2 and 3+0+3: only (1, 0, 2) costs 5.
  EXPECT_EQ(MinimumCostAssignment(cost), (std::vector<int>{1, 0, 2}));
}

// Two close modes: pairing the first measured mode with its nearest model mode (cost 1) leaves
// the second with a poor one (100); the crosswise pairing costs 2 + 2.
TEST(MinimumCostAssignment, PrefersTheBestTotalToTheBestFirstPair) {
  Eigen::MatrixXd cost(2, 2);
  cost << 1, 2,  //
      2, 100;
  EXPECT_EQ(MinimumCostAssignment(cost), (std::vector<int>{1, 0}));
}

TEST(MinimumCostAssignment, FewerRowsThanColumnsGivesEveryRowItsOwnColumn) {
  Eigen::MatrixXd cost(2, 3);
  cost << 5, 1, 9,  //
      1, 7, 9;
  EXPECT_EQ(MinimumCostAssignment(cost), (std::vector<int>{1, 0}));
}

// More measured modes than model modes: the rows that would cost most stay unpaired (-1).
TEST(MinimumCostAssignment, MoreRowsThanColumnsLeavesTheCostliestRowsUnpaired) {
  Eigen::MatrixXd cost(3, 2);
  cost << 1, 9,  //
      9, 1,      //
      0.5, 0.6;
  // Row 2 to column 0 and row 1 to column 1 cost 1.5; the next best, rows 0 and 2, 1 + 0.6.
  EXPECT_EQ(MinimumCostAssignment(cost), (std::vector<int>{-1, 1, 0}));
}

TEST(MinimumCostAssignment, AnEmptySideLeavesEveryRowUnpaired) {
  EXPECT_TRUE(MinimumCostAssignment(Eigen::MatrixXd(0, 4)).empty());
  EXPECT_EQ(MinimumCostAssignment(Eigen::MatrixXd(3, 0)), (std::vector<int>{-1, -1, -1}));
}

// Random costs of either sign, square and rectangular: the assignment pairs min(rows, cols)
// rows with distinct columns, and no permutation costs less.
TEST(MinimumCostAssignment, NoPermutationCostsLessOnRandomMatrices) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-5.0, 20.0);
  std::uniform_int_distribution<int> size(1, 6);
  for (int trial = 0; trial < 200; ++trial) {
    const int rows = size(rng), cols = size(rng);
    Eigen::MatrixXd cost(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) cost(i, j) = u(rng);
    const std::vector<int> assign = MinimumCostAssignment(cost);
    ASSERT_EQ(assign.size(), static_cast<size_t>(rows));
    std::set<int> used;
    for (int j : assign) {
      if (j < 0) continue;
      ASSERT_LT(j, cols);
      EXPECT_TRUE(used.insert(j).second) << "column " << j << " given twice, trial " << trial;
    }
    EXPECT_EQ(static_cast<int>(used.size()), std::min(rows, cols)) << "trial " << trial;
    EXPECT_NEAR(AssignedCost(cost, assign), LeastCostByEnumeration(cost), 1e-12 * 20 * 6) << "trial " << trial << "\n"
                                                                                          << cost;
  }
}

// Adding a constant to one row (a measured mode's whole row of costs) changes every complete
// assignment's total by the same amount, so it cannot change the pairing.
TEST(MinimumCostAssignment, AConstantAddedToARowLeavesThePairingAsItIs) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::MatrixXd cost(5, 5);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) cost(i, j) = u(rng);
  const std::vector<int> before = MinimumCostAssignment(cost);
  cost.row(2).array() += 1e3;
  EXPECT_EQ(MinimumCostAssignment(cost), before);
}

// A row whose every cost overflowed (a measured mode with zero residues) or is NaN gets no
// column, and the others keep their best pairing; it does not hang the search.
TEST(MinimumCostAssignment, APairThatCostsInfOrNanIsNeverMade) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  Eigen::MatrixXd cost(3, 3);
  cost << 1, 5, 9, inf, inf, inf, 7, nan, 2;
  EXPECT_EQ(MinimumCostAssignment(cost), (std::vector<int>{0, -1, 2}));
  Eigen::MatrixXd all_nan = Eigen::MatrixXd::Constant(2, 2, nan);
  EXPECT_EQ(MinimumCostAssignment(all_nan), (std::vector<int>{-1, -1}));
}

}  // namespace
}  // namespace identify
