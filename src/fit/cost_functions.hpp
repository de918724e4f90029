// The identification problem's residuals as Ceres cost functions, in the manner of Ceres'
// examples: a functor-like class with Evaluate() that fills residuals and, when asked, the
// analytic Jacobian. One parameter block: the free parameters x (log p where positive). The
// modal and the receptance cost differ only in which residuals they fill: one class template,
// the part injected.
#pragma once

#include <ceres/ceres.h>

#include <memory>

#include "identify/fit/identification_problem.hpp"

namespace identify::internal {

/// The model evaluated at the x Ceres last asked for (poles, shapes, receptance), shared by the
/// cost functions of one problem: Ceres evaluates every residual block at the same x in turn,
/// and the eigensolution is the costliest part of each. One per Ceres problem, which Ceres
/// runs single-threaded here.
class SharedEvaluation {
 public:
  explicit SharedEvaluation(const IdentificationProblem* problem) : problem_(problem), ws_(problem->MakeWorkspace()) {}

  /// The workspace at x, or nullptr where the model cannot be evaluated there.
  const FitWorkspace* At(const Eigen::Map<const Eigen::VectorXd>& x) {
    if (!valid_ || x_.size() != x.size() || x_ != x) {
      x_ = x;
      ok_ = problem_->Evaluate(x, &ws_);
      valid_ = true;
    }
    return ok_ ? &ws_ : nullptr;
  }

 private:
  const IdentificationProblem* problem_;
  FitWorkspace ws_;
  Eigen::VectorXd x_;
  bool valid_ = false, ok_ = false;
};

/// One part of the residuals as a Ceres cost function: `Part` says how many residuals it has
/// (static int Count(problem)) and fills them, and their Jacobian if asked, at an evaluated
/// workspace (static void Fill(problem, ws, residuals, J)).
template <class Part>
class ResidualCost final : public ceres::CostFunction {
 public:
  /// A cost function of its own (the model evaluated for it alone).
  explicit ResidualCost(const IdentificationProblem* problem)
      : ResidualCost(problem, std::make_shared<SharedEvaluation>(problem)) {}
  ResidualCost(const IdentificationProblem* problem, std::shared_ptr<SharedEvaluation> evaluation)
      : problem_(problem), evaluation_(std::move(evaluation)) {
    set_num_residuals(Part::Count(*problem));
    mutable_parameter_block_sizes()->push_back(problem->num_free());
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Map<const Eigen::VectorXd> x(parameters[0], problem_->num_free());
    const FitWorkspace* ws = evaluation_->At(x);
    if (!ws) return false;  // Ceres shortens the step
    const bool want_jacobian = jacobians && jacobians[0];
    Eigen::MatrixXd J;
    Part::Fill(*problem_, *ws, residuals, want_jacobian ? &J : nullptr);
    if (want_jacobian)
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[0], num_residuals(),
                                                                                         problem_->num_free()) = J;
    return Eigen::Map<Eigen::VectorXd>(residuals, num_residuals()).allFinite();
  }

 private:
  const IdentificationProblem* problem_;
  std::shared_ptr<SharedEvaluation> evaluation_;
};

/// Frequencies, damping ratios and residues of the measured modes. The modes are paired anew at
/// every evaluation (the pairing that minimises these residuals), so that the residuals always
/// compare the same physical modes even where the model's modes cross or the eigen-solver lists
/// them in another order.
struct ModalPart {
  static int Count(const IdentificationProblem& problem) { return problem.num_modal_residuals(); }
  static void Fill(const IdentificationProblem& problem, const FitWorkspace& ws, double* r, Eigen::MatrixXd* J) {
    problem.ModalResiduals(ws, problem.PairModes(ws), r, J);
  }
};

/// The measured receptance of every channel at every fitted line, standardised by its noise.
struct ReceptancePart {
  static int Count(const IdentificationProblem& problem) { return problem.num_receptance_residuals(); }
  static void Fill(const IdentificationProblem& problem, const FitWorkspace& ws, double* r, Eigen::MatrixXd* J) {
    problem.ReceptanceResiduals(ws, r, J);
  }
};

using ModalCost = ResidualCost<ModalPart>;
using ReceptanceCost = ResidualCost<ReceptancePart>;

}  // namespace identify::internal
