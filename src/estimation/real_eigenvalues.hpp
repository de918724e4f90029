// The eigenvalues of a real square matrix without its Schur form, for the pLSCF companion matrices
// (one per model order, the estimator's largest cost).
#pragma once

#include <Eigen/Core>

namespace identify::internal {

/// The eigenvalues of `A`, the same values, in the same order, as Eigen::EigenSolver<MatrixXd>(A,
/// false) computes: the same scaling, Hessenberg reduction, shifts, deflations and Francis steps
/// (Eigen/src/Eigenvalues/RealSchur.h), but no step transforms the columns right of the rows not
/// yet deflated, which the eigenvalues do not depend on (Eigen transforms the whole matrix, as the
/// Schur form needs), and the reflections are applied by plain loops with Eigen's operations in
/// Eigen's order: bit for bit the same values unless Eigen's kernels fuse multiply-adds (a build
/// for a machine with FMA), then the same to rounding. False (and `eigenvalues` empty) if the
/// iterations do not converge or an eigenvalue is not finite.
bool RealEigenvalues(const Eigen::MatrixXd& A, Eigen::VectorXcd* eigenvalues);

}  // namespace identify::internal
