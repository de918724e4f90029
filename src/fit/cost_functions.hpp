// The identification problem's residuals as Ceres cost functions, in the manner of Ceres'
// examples: a functor-like class with Evaluate() that fills residuals and, when asked, the
// analytic Jacobian. One parameter block: the free parameters x (log p where positive).
#pragma once

#include <ceres/ceres.h>

#include <memory>

#include "identify/fit/identification_problem.hpp"

namespace identify::internal {

/// Frequencies, damping ratios and residues of the measured modes. The modes are paired anew at
/// every evaluation (the pairing that minimises these residuals), so that the residuals always
/// compare the same physical modes even where the model's modes cross or the eigen-solver lists
/// them in another order.
class ModalCost final : public ceres::CostFunction {
 public:
  explicit ModalCost(const IdentificationProblem* problem) : problem_(problem), ws_(problem->MakeWorkspace()) {
    set_num_residuals(problem->num_modal_residuals());
    mutable_parameter_block_sizes()->push_back(problem->num_free());
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Map<const Eigen::VectorXd> x(parameters[0], problem_->num_free());
    if (!problem_->Evaluate(x, &ws_)) return false;  // Ceres shortens the step
    Eigen::MatrixXd J;
    problem_->ModalResiduals(ws_, problem_->PairModes(ws_), residuals, jacobians && jacobians[0] ? &J : nullptr);
    if (jacobians && jacobians[0])
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[0], num_residuals(), problem_->num_free()) = J;
    return Eigen::Map<Eigen::VectorXd>(residuals, num_residuals()).allFinite();
  }

 private:
  const IdentificationProblem* problem_;
  mutable FitWorkspace ws_;  // one cost function per thread: Ceres runs single-threaded here
};

/// The measured receptance of every channel at every fitted line, standardised by its noise.
class ReceptanceCost final : public ceres::CostFunction {
 public:
  explicit ReceptanceCost(const IdentificationProblem* problem) : problem_(problem), ws_(problem->MakeWorkspace()) {
    set_num_residuals(problem->num_receptance_residuals());
    mutable_parameter_block_sizes()->push_back(problem->num_free());
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Map<const Eigen::VectorXd> x(parameters[0], problem_->num_free());
    if (!problem_->Evaluate(x, &ws_)) return false;
    Eigen::MatrixXd J;
    problem_->ReceptanceResiduals(ws_, residuals, jacobians && jacobians[0] ? &J : nullptr);
    if (jacobians && jacobians[0])
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[0], num_residuals(), problem_->num_free()) = J;
    return Eigen::Map<Eigen::VectorXd>(residuals, num_residuals()).allFinite();
  }

 private:
  const IdentificationProblem* problem_;
  mutable FitWorkspace ws_;
};

}  // namespace identify::internal
