#include "identify/modal/receptance.hpp"

#include <algorithm>
#include <cassert>
#include <numbers>
#include "identify/common/dense_decompositions.hpp"

namespace identify {
namespace {
using cd = std::complex<double>;

// The six distinct entries of a symmetric 3 x 3 matrix, and where they go.
constexpr int kSymA[6] = {0, 0, 0, 1, 1, 2};
constexpr int kSymB[6] = {0, 1, 2, 1, 2, 2};

// A conjugate pair (p, conj p) with residues (R, conj R) contributes the real rational term
//   R/(s - p) + conj R/(s - conj p) = (A s + C) / (s^2 - 2 Re(p) s + |p|^2),
//   A = 2 Re R, C = -2 Re(R conj p),
// which halves the work; other poles (real, or of a complex-stiffness system) enter singly.
struct PairTerm {
  double two_re_p, abs2_p, A[6], C[6];
};
struct SingleTerm {
  double pr, pi, Rr[6], Ri[6];
};
struct ModalTerms {
  std::vector<PairTerm> pairs;
  std::vector<SingleTerm> singles;
};

ModalTerms TermsOf(const ModalSolution& solution) {
  ModalTerms terms;
  std::vector<bool> used(static_cast<size_t>(solution.num_poles()), false);
  for (int j = 0; j < solution.num_poles(); ++j) {
    if (used[static_cast<size_t>(j)]) continue;
    used[static_cast<size_t>(j)] = true;
    const cd p = solution.s[j];
    const Eigen::Vector3cd psi = solution.psi.col(j);
    cd R[6];
    for (int e = 0; e < 6; ++e) R[e] = psi[kSymA[e]] * psi[kSymB[e]] / solution.a[j];
    int partner = -1;
    if (!solution.hysteretic && p.imag() != 0.0)
      for (int k = j + 1; k < solution.num_poles(); ++k)
        if (!used[static_cast<size_t>(k)] && solution.s[k] == std::conj(p)) partner = k;
    if (partner >= 0) {
      used[static_cast<size_t>(partner)] = true;
      PairTerm t{2.0 * p.real(), std::norm(p), {}, {}};
      for (int e = 0; e < 6; ++e) {
        t.A[e] = 2.0 * R[e].real();
        t.C[e] = -2.0 * (R[e] * std::conj(p)).real();
      }
      terms.pairs.push_back(t);
    } else {
      SingleTerm t{p.real(), p.imag(), {}, {}};
      for (int e = 0; e < 6; ++e) t.Rr[e] = R[e].real(), t.Ri[e] = R[e].imag();
      terms.singles.push_back(t);
    }
  }
  return terms;
}

// Lines per block: few enough for the accumulators to stay in L1.
constexpr Eigen::Index kBlock = 64;

// The six entries' sums over the terms on one block of nb lines s = xr + i xi, into hr, hi. The
// loops over lines are written on plain arrays so that they vectorise; per term, 1/D at every line
// first (one division per line), then the six entries.
void SumTermsOfBlock(const ModalTerms& terms, const double* xr, const double* xi, Eigen::Index nb,
                     double (&hr)[6][kBlock], double (&hi)[6][kBlock]) {
  for (int e = 0; e < 6; ++e)
    for (Eigen::Index l = 0; l < nb; ++l) hr[e][l] = hi[e][l] = 0.0;
  alignas(64) double ir[kBlock], ii[kBlock];
  for (const PairTerm& t : terms.pairs) {
    for (Eigen::Index l = 0; l < nb; ++l) {
      const double sr = xr[l], si = xi[l];
      const double dr = sr * sr - si * si - t.two_re_p * sr + t.abs2_p;  // D(s)
      const double di = 2.0 * sr * si - t.two_re_p * si;
      const double inv = 1.0 / (dr * dr + di * di);
      ir[l] = dr * inv;
      ii[l] = -di * inv;
    }
    for (int e = 0; e < 6; ++e) {
      const double A = t.A[e], Cc = t.C[e];
      double* __restrict hre = hr[e];
      double* __restrict hie = hi[e];
      for (Eigen::Index l = 0; l < nb; ++l) {
        const double nr = A * xr[l] + Cc, ni = A * xi[l];  // A s + C
        hre[l] += nr * ir[l] - ni * ii[l];
        hie[l] += nr * ii[l] + ni * ir[l];
      }
    }
  }
  for (const SingleTerm& t : terms.singles) {
    for (Eigen::Index l = 0; l < nb; ++l) {
      const double dr = xr[l] - t.pr, di = xi[l] - t.pi;
      const double inv = 1.0 / (dr * dr + di * di);
      ir[l] = dr * inv;
      ii[l] = -di * inv;  // 1 / (s - p)
    }
    for (int e = 0; e < 6; ++e) {
      const double Rr = t.Rr[e], Ri = t.Ri[e];
      double* __restrict hre = hr[e];
      double* __restrict hie = hi[e];
      for (Eigen::Index l = 0; l < nb; ++l) {
        hre[l] += Rr * ir[l] - Ri * ii[l];
        hie[l] += Rr * ii[l] + Ri * ir[l];
      }
    }
  }
}

}  // namespace

Eigen::VectorXd AngularFrequencies(const Eigen::VectorXd& f_hz) { return 2.0 * std::numbers::pi * f_hz; }

void ModalTransfer(const ModalSolution& solution, const Eigen::VectorXcd& s, ReceptanceMatrix* H) {
  assert(solution.ok() && !solution.frequency_dependent);
  const Eigen::Index L = s.size();
  H->resize(L, 9);
  const ModalTerms terms = TermsOf(solution);
  alignas(64) double hr[6][kBlock], hi[6][kBlock], xr[kBlock], xi[kBlock];
  for (Eigen::Index l0 = 0; l0 < L; l0 += kBlock) {
    const Eigen::Index nb = std::min(kBlock, L - l0);
    for (Eigen::Index l = 0; l < nb; ++l) xr[l] = s[l0 + l].real(), xi[l] = s[l0 + l].imag();
    SumTermsOfBlock(terms, xr, xi, nb, hr, hi);
    for (int e = 0; e < 6; ++e) {
      const int a = kSymA[e], b = kSymB[e];
      for (Eigen::Index l = 0; l < nb; ++l) {
        (*H)(l0 + l, 3 * a + b) = cd(hr[e][l], hi[e][l]);
        if (a != b) (*H)(l0 + l, 3 * b + a) = cd(hr[e][l], hi[e][l]);
      }
    }
  }
}

ReceptanceMatrix ModalReceptance(const ModalSolution& solution, const Eigen::VectorXd& omega) {
  ReceptanceMatrix H;
  ModalTransfer(solution, (cd(0, 1) * omega.cast<cd>()).eval(), &H);
  return H;
}

ReceptanceMatrix DirectTransfer(const Mbk& mbk, const Eigen::VectorXcd& s) {
  const int n = mbk.num_dofs();
  ReceptanceMatrix H(s.size(), 9);
  const Eigen::MatrixXcd M = mbk.M.cast<cd>(), B = mbk.B.cast<cd>();
  const Eigen::MatrixXcd K = mbk.K.cast<cd>() + cd(0, 1) * mbk.K_loss.cast<cd>();
  const Eigen::MatrixXcd Gt = mbk.G.transpose().cast<cd>();
  Eigen::MatrixXcd Z(n, n);
  for (Eigen::Index l = 0; l < s.size(); ++l) {
    Z = s[l] * s[l] * M + s[l] * B + (mbk.frequency_dependent() ? mbk.StiffnessAt(s[l]) : K);
    const Eigen::MatrixXcd X = Z.partialPivLu().solve(Gt);
    const Eigen::Matrix3cd Hl = mbk.G.cast<cd>() * X;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) H(l, 3 * a + b) = Hl(a, b);
  }
  return H;
}

ReceptanceMatrix DirectReceptance(const Mbk& mbk, const Eigen::VectorXd& omega) {
  return DirectTransfer(mbk, (cd(0, 1) * omega.cast<cd>()).eval());
}

ReceptanceMatrix ObservedReceptance(const Mbk& mbk, const ModalSolution& solution, const Eigen::VectorXd& omega,
                                    int window_power) {
  const Eigen::VectorXcd s = (cd(0, 1) * omega.cast<cd>()).array() + mbk.window_decay;
  ReceptanceMatrix H;
  if (solution.ok() && !mbk.frequency_dependent())
    ModalTransfer(solution, s, &H);
  else
    H = DirectTransfer(mbk, s);
  if (mbk.window_decay != 0.0 && window_power > 0)
    for (Eigen::Index l = 0; l < omega.size(); ++l) H.row(l) *= std::pow(s[l] / cd(0, omega[l]), window_power);
  if (!mbk.R_sensor.isIdentity(0.0) || !mbk.D_blow.isIdentity(0.0)) {
    // Measured along sensor axis a (R.col(a) . u) for the force D.col(b) of the blows nominally
    // along b: H_obs = R^T H D.
    ReceptanceMatrix Ho = ReceptanceMatrix::Zero(H.rows(), 9);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        for (int c = 0; c < 3; ++c)
          for (int m = 0; m < 3; ++m)
            if (const double w = mbk.R_sensor(c, a) * mbk.D_blow(m, b); w != 0.0)
              Ho.col(3 * a + b) += w * H.col(3 * c + m);
    H = Ho;
  }
  return H;
}

std::vector<Eigen::MatrixXcd> DofTransfer(const ModalSolution& solution, const Eigen::VectorXcd& s) {
  const Eigen::Index n = solution.U.rows();
  std::vector<Eigen::MatrixXcd> X(static_cast<size_t>(s.size()), Eigen::MatrixXcd::Zero(n, 3));
  for (int j = 0; j < solution.num_poles(); ++j) {
    const Eigen::MatrixXcd UPsi = solution.U.col(j) * solution.psi.col(j).transpose() / solution.a[j];
    for (Eigen::Index l = 0; l < s.size(); ++l) X[static_cast<size_t>(l)] += UPsi / (s[l] - solution.s[j]);
  }
  return X;
}

}  // namespace identify
