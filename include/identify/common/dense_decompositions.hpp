// Eigen's dense decompositions as the project uses them, instantiated once, in
// src/common/dense_decompositions_*.cpp, instead of in every unit that uses one: an eigensolver
// or an SVD costs 5 to 15 s of compile time in each unit that instantiates it. Include this
// header, not <Eigen/SVD>, <Eigen/Eigenvalues>, <Eigen/LU>, <Eigen/QR> or <Eigen/Cholesky>;
// a decomposition of another matrix type still works, it is only compiled where it is used.
//
// A compute() that is a member template is declared for a plain matrix argument, the way the
// project calls it (a decomposition of an expression instantiates its own compute in that unit).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

// The list is kept once, as a macro applied to `extern template` here and to `template` in the
// units that instantiate them, so the two cannot drift apart. Only the members that do the work
// are named (compute and what only it calls), not whole classes: the rest (solve, accessors) is
// small and compiled where it is used.
#define IDENTIFY_EIGEN_SOLVERS(X)                                                                                    \
  X Eigen::EigenSolver<Eigen::MatrixXd>& Eigen::EigenSolver<Eigen::MatrixXd>::compute<Eigen::MatrixXd>(              \
      const Eigen::EigenBase<Eigen::MatrixXd>&, bool);                                                               \
  X void Eigen::EigenSolver<Eigen::MatrixXd>::doComputeEigenvectors();                                               \
  X Eigen::ComplexEigenSolver<Eigen::MatrixXcd>&                                                                     \
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd>::compute<Eigen::MatrixXcd>(const Eigen::EigenBase<Eigen::MatrixXcd>&,  \
                                                                         bool);                                      \
  X Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>&                                                                  \
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>::compute<Eigen::MatrixXd>(const Eigen::EigenBase<Eigen::MatrixXd>&, \
                                                                           int);

#define IDENTIFY_EIGEN_SVDS(X)                                                                               \
  X Eigen::JacobiSVD<Eigen::MatrixXd>& Eigen::JacobiSVD<Eigen::MatrixXd>::compute(const Eigen::MatrixXd&,    \
                                                                                  unsigned int);             \
  X Eigen::JacobiSVD<Eigen::MatrixXcd>& Eigen::JacobiSVD<Eigen::MatrixXcd>::compute(const Eigen::MatrixXcd&, \
                                                                                    unsigned int);

#define IDENTIFY_EIGEN_FACTORISATIONS(X)                                                  \
  X void Eigen::PartialPivLU<Eigen::MatrixXd>::compute();                                 \
  X void Eigen::PartialPivLU<Eigen::MatrixXcd>::compute();                                \
  X void Eigen::HouseholderQR<Eigen::MatrixXd>::computeInPlace();                         \
  X void Eigen::ColPivHouseholderQR<Eigen::MatrixXd>::computeInPlace();                   \
  X Eigen::LLT<Eigen::MatrixXd>& Eigen::LLT<Eigen::MatrixXd>::compute<Eigen::MatrixXd>(   \
      const Eigen::EigenBase<Eigen::MatrixXd>&);                                          \
  X Eigen::LDLT<Eigen::MatrixXd>& Eigen::LDLT<Eigen::MatrixXd>::compute<Eigen::MatrixXd>( \
      const Eigen::EigenBase<Eigen::MatrixXd>&);

#ifndef IDENTIFY_INSTANTIATE_DENSE_DECOMPOSITIONS
IDENTIFY_EIGEN_SOLVERS(extern template)
IDENTIFY_EIGEN_SVDS(extern template)
IDENTIFY_EIGEN_FACTORISATIONS(extern template)
#endif
