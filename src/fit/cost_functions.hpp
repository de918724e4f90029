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

/// One part of the residuals as a Ceres cost function: `Part` says how many residuals it has
/// (static int Count(problem)) and fills them, and their Jacobian if asked, at an evaluated
/// workspace (static void Fill(problem, ws, residuals, J)). Each cost function owns a workspace:
/// one per thread, since Ceres runs single-threaded here.
template <class Part>
class ResidualCost final : public ceres::CostFunction {
 public:
  explicit ResidualCost(const IdentificationProblem* problem) : problem_(problem), ws_(problem->MakeWorkspace()) {
    set_num_residuals(Part::Count(*problem));
    mutable_parameter_block_sizes()->push_back(problem->num_free());
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Map<const Eigen::VectorXd> x(parameters[0], problem_->num_free());
    if (!problem_->Evaluate(x, &ws_)) return false;  // Ceres shortens the step
    const bool want_jacobian = jacobians && jacobians[0];
    Eigen::MatrixXd J;
    Part::Fill(*problem_, ws_, residuals, want_jacobian ? &J : nullptr);
    if (want_jacobian)
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[0], num_residuals(),
                                                                                         problem_->num_free()) = J;
    return Eigen::Map<Eigen::VectorXd>(residuals, num_residuals()).allFinite();
  }

 private:
  const IdentificationProblem* problem_;
  mutable FitWorkspace ws_;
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
