// The fit's two Ceres cost functions probed with ceres::GradientChecker: their analytic
// Jacobians, copied row-major into Ceres' buffer, against Ridders' extrapolated differences of
// the same cost functions, at a few points of a small chain.
#include "fit/cost_functions.hpp"

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "support/synthetic_chain.hpp"
#include "support/synthetic_fit_data.hpp"

namespace identify {
namespace {

// Three bodies on rotations about x, y and z with offset pivots, seen by an accelerometer
// turned about all three axes (known angles, not fitted). A rotation never moves P along its own
// axis, so without the turn some channel would hardly depend on some DOF (entries near zero,
// whose relative error is rounding); turned, every channel mixes x, y and z.
ChainModel ProbedChain() {
  ChainModel m = testing::MakeSerialChain(3);
  m.observation.active = true;
  m.observation.sensor_angle_x = {0.4, 0.4, 0.4, true};
  m.observation.sensor_angle_y = {-0.3, -0.3, -0.3, true};
  m.observation.sensor_angle_z = {0.5, 0.5, 0.5, true};
  return m;
}

// Data of a machine 20 % stiffer and 20 % less damped than the model's start, with 1 % noise:
// residuals far from zero, as at the start of a fit. The band starts at 40 Hz, below the modes
// (about 95 Hz and up) but not so far that damping stops mattering (quasi-static lines, where
// dH/db is 1e-9 of the column's largest entry); every fourth line keeps a few thousand residuals.
FitData ProbedData() {
  ChainModel truth = ProbedChain();
  for (auto& d : truth.dofs) {
    d.stiffness.start *= 1.2;
    d.damping.start *= 0.8;
  }
  const FitData all = testing::MakeSyntheticFitData(truth, 0.01, 3, 40.0, 1000.0);
  std::vector<int> lines;
  for (int l = 0; l < all.num_lines(); l += 4) lines.push_back(l);
  return SelectLines(all, lines, true);
}

// The points in x (log k, log b): the start, and two others within the bounds (which allow a
// factor 100 either way), one stiffer and less damped, one softer and more damped.
std::vector<Eigen::VectorXd> ProbePoints(const IdentificationProblem& problem) {
  const Eigen::VectorXd x0 = problem.StartX();
  Eigen::VectorXd shift_a(x0.size()), shift_b(x0.size());
  for (Eigen::Index q = 0; q < x0.size(); ++q) {
    const bool stiffness = q % 2 == 0;  // k_q0, b_q0, k_q1, ...
    shift_a[q] = stiffness ? 0.3 + 0.05 * static_cast<double>(q) : -0.4;
    shift_b[q] = stiffness ? -0.25 : 0.5 - 0.05 * static_cast<double>(q);
  }
  const Eigen::VectorXd xa = x0 + shift_a, xb = x0 + shift_b;
  return {x0, xa, xb};
}

// Ridders starts at 1e-4 |x| (|x| = log k or log b, 11 .. 22: a step of 0.1 to 0.2 % in the
// parameter) and halves it. Larger (Ceres' default 1e-2 |x|) and the receptance bends within the
// step near a resonance of 3 % damping, or the modal cost's pairing of two modes 10 % apart
// changes, and the extrapolation stops on a poor estimate; smaller and rounding in the
// differences grows as 1 / step.
ceres::NumericDiffOptions RiddersOptions() {
  ceres::NumericDiffOptions o;
  o.ridders_relative_initial_step_size = 1e-4;
  return o;
}

// The checker compares each entry by itself, |a - n| / max(|a|, |n|). Its differences carry a
// rounding floor of about 1e-11 absolute, and some entries are physically small against their
// column (frequency against damping, which moves |s| at second order only; a receptance entry
// passing through zero between lines): 1e-6 .. 1e-5 of them, relative errors up to about 2e-5
// where the analytic Jacobian is right. 1e-4 lies above that floor, and far below the errors of
// a wrong Jacobian: of order 1 for a missing chain-rule factor dp/dx = p, a sign, a row-major
// copy of a column-major matrix or the residue derivative of another mode, and 1e-2 for the
// 1 % error the last test plants.
constexpr double kRelativePrecision = 1e-4;

// The entries the checker flags, from its log (the log lists every entry).
std::string BadEntries(const std::string& log) {
  std::string out;
  size_t start = 0;
  int shown = 0;
  while (start < log.size() && shown < 20) {
    const size_t end = std::min(log.find('\n', start), log.size());
    const std::string line = log.substr(start, end - start);
    if (line.find("worse than") != std::string::npos || line.find("Detected") != std::string::npos) {
      out += line + "\n";
      ++shown;
    }
    start = end + 1;
  }
  return out;
}

// One parameter block, Euclidean (x is already log k, log b): no manifold.
const std::vector<const ceres::Manifold*>* const kEuclidean = nullptr;

void ExpectJacobianMatches(const ceres::CostFunction& cost, const Eigen::VectorXd& x, const std::string& what) {
  const ceres::GradientChecker checker(&cost, kEuclidean, RiddersOptions());
  ceres::GradientChecker::ProbeResults results;
  const double* blocks[] = {x.data()};
  const bool ok = checker.Probe(blocks, kRelativePrecision, &results);
  EXPECT_TRUE(ok) << what << ": worst relative error " << results.maximum_relative_error << "\n"
                  << BadEntries(results.error_log);
  EXPECT_TRUE(results.return_value) << what;
  ASSERT_EQ(results.jacobians.size(), 1u);
  EXPECT_EQ(results.jacobians[0].rows(), cost.num_residuals());
  EXPECT_EQ(results.jacobians[0].cols(), x.size());
  EXPECT_GT(results.jacobians[0].cwiseAbs().maxCoeff(), 0.0) << what;  // not trivially zero
}

TEST(CostFunctions, ModalCostJacobianPassesTheGradientChecker) {
  const ChainModel model = ProbedChain();
  const FitData data = ProbedData();
  ASSERT_EQ(data.modes.size(), 3u) << "every mode of the chain in the band";
  const IdentificationProblem problem(model, data, {});
  ASSERT_EQ(problem.num_free(), 6);
  const internal::ModalCost cost(&problem);
  ASSERT_EQ(cost.num_residuals(), 3 * (2 + 2 * 6));
  const auto points = ProbePoints(problem);
  for (size_t i = 0; i < points.size(); ++i)
    ExpectJacobianMatches(cost, points[i], "modal cost at point " + std::to_string(i));
}

TEST(CostFunctions, ReceptanceCostJacobianPassesTheGradientChecker) {
  const ChainModel model = ProbedChain();
  const FitData data = ProbedData();
  const IdentificationProblem problem(model, data, {});
  const internal::ReceptanceCost cost(&problem);
  ASSERT_EQ(cost.num_residuals(), 2 * data.num_lines() * 6);
  const auto points = ProbePoints(problem);
  for (size_t i = 0; i < points.size(); ++i)
    ExpectJacobianMatches(cost, points[i], "receptance cost at point " + std::to_string(i));
}

// The check has teeth at this precision: the receptance cost with its Jacobian 1 % off in one
// column (as a dp/dx factor wrong by 1 % would make it) fails.
class OnePercentOffInOneColumn final : public ceres::CostFunction {
 public:
  explicit OnePercentOffInOneColumn(const ceres::CostFunction* inner, int column) : inner_(inner), column_(column) {
    set_num_residuals(inner->num_residuals());
    *mutable_parameter_block_sizes() = inner->parameter_block_sizes();
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!inner_->Evaluate(parameters, residuals, jacobians)) return false;
    if (jacobians && jacobians[0]) {
      const int cols = parameter_block_sizes()[0];
      for (int r = 0; r < num_residuals(); ++r) jacobians[0][r * cols + column_] *= 1.01;
    }
    return true;
  }

 private:
  const ceres::CostFunction* inner_;
  int column_;
};

TEST(CostFunctions, TheCheckerRejectsAJacobianOnePercentOff) {
  const ChainModel model = ProbedChain();
  const IdentificationProblem problem(model, ProbedData(), {});
  const internal::ReceptanceCost cost(&problem);
  const OnePercentOffInOneColumn wrong(&cost, 3);
  const ceres::GradientChecker checker(&wrong, kEuclidean, RiddersOptions());
  ceres::GradientChecker::ProbeResults results;
  const Eigen::VectorXd x = problem.StartX();
  const double* blocks[] = {x.data()};
  EXPECT_FALSE(checker.Probe(blocks, kRelativePrecision, &results));
  EXPECT_NEAR(results.maximum_relative_error, 0.01 / 1.01, 1e-4);  // |1.01 J - J| / |1.01 J|
}

}  // namespace
}  // namespace identify
