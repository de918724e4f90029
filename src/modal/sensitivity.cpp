#include "identify/modal/sensitivity.hpp"

namespace identify {
namespace {
using cd = std::complex<double>;

// U_k^T dZ(s) U_j for one parameter.
cd FormDz(const MbkDerivative& d, cd s, const Eigen::VectorXcd& uk, const Eigen::VectorXcd& uj) {
  const Eigen::MatrixXcd dZ = d.dK.cast<cd>() + cd(0, 1) * d.dK_loss.cast<cd>() + s * d.dB.cast<cd>();
  return uk.transpose() * (dZ * uj);
}
}  // namespace

Eigen::MatrixXcd PoleDerivatives(const Mbk& mbk, const ModalSolution& sol, const std::vector<MbkDerivative>& dZ) {
  const int P = static_cast<int>(dZ.size());
  Eigen::MatrixXcd ds = Eigen::MatrixXcd::Zero(sol.num_poles(), P);
  for (int j = 0; j < sol.num_poles(); ++j)
    for (int p = 0; p < P; ++p)
      if (!dZ[static_cast<size_t>(p)].zero)
        ds(j, p) = -FormDz(dZ[static_cast<size_t>(p)], sol.s[j], sol.U.col(j), sol.U.col(j)) / sol.a[j];
  return ds;
}

std::vector<Eigen::Matrix3cd> ResidueDerivatives(const Mbk& mbk, const ModalSolution& sol,
                                                 const std::vector<MbkDerivative>& dZ, int j) {
  const int P = static_cast<int>(dZ.size());
  std::vector<Eigen::Matrix3cd> out(static_cast<size_t>(P), Eigen::Matrix3cd::Zero());
  const Eigen::VectorXcd uj = sol.U.col(j);
  const Eigen::Vector3cd psi = sol.psi.col(j);
  const cd sj = sol.s[j], aj = sol.a[j];
  const Eigen::MatrixXcd Gc = mbk.G.cast<cd>();
  for (int p = 0; p < P; ++p) {
    const MbkDerivative& d = dZ[static_cast<size_t>(p)];
    if (d.zero) continue;
    Eigen::VectorXcd du = Eigen::VectorXcd::Zero(uj.size());
    for (int k = 0; k < sol.num_poles(); ++k) {
      if (k == j) continue;
      const cd gap = sj - sol.s[k];
      if (std::abs(gap) <= 1e-12 * std::abs(sj)) continue;  // repeated pole: derivative undefined
      du -= FormDz(d, sj, sol.U.col(k), uj) / (sol.a[k] * gap) * sol.U.col(k);
    }
    // a_j = z^T A z with z = [s U; U]; with the U_j component of dz left out,
    // da = 2 z^T A dz + z^T dA z, and dA = [0 0; 0 dB] since M is constant; dz includes ds.
    const cd dsj = -FormDz(d, sj, uj, uj) / aj;
    const Eigen::MatrixXcd Mc = mbk.M.cast<cd>(), Bc = mbk.B.cast<cd>();
    // z = [s u; u], dz = [ds u + s du; du];  A = [[0, M], [M, B]]
    const cd zAdz = sj * cd(uj.transpose() * (Mc * du)) + cd(uj.transpose() * (Mc * (dsj * uj + sj * du))) +
                    cd(uj.transpose() * (Bc * du));
    const cd zdAz = uj.transpose() * (d.dB.cast<cd>() * uj);
    const cd da = 2.0 * zAdz + zdAz;
    const Eigen::Vector3cd dpsi = Gc * du;
    out[static_cast<size_t>(p)] = (dpsi * psi.transpose() + psi * dpsi.transpose()) / aj - psi * psi.transpose() * da / (aj * aj);
  }
  return out;
}

std::vector<ReceptanceMatrix> ReceptanceDerivatives(const Mbk& mbk, const ModalSolution& sol,
                                                    const std::vector<MbkDerivative>& dZ, const Eigen::VectorXcd& s) {
  const std::vector<Eigen::MatrixXcd> X = DofTransfer(sol, s);
  std::vector<ReceptanceMatrix> out(dZ.size(), ReceptanceMatrix::Zero(s.size(), 9));
  for (size_t p = 0; p < dZ.size(); ++p) {
    if (dZ[p].zero) continue;
    const Eigen::MatrixXcd dK = dZ[p].dK.cast<cd>() + cd(0, 1) * dZ[p].dK_loss.cast<cd>();
    const Eigen::MatrixXcd dB = dZ[p].dB.cast<cd>();
    for (Eigen::Index l = 0; l < s.size(); ++l) {
      const Eigen::MatrixXcd& Xl = X[static_cast<size_t>(l)];
      const Eigen::Matrix3cd dH = -Xl.transpose() * (dK + s[l] * dB) * Xl;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) out[p](l, 3 * a + b) = dH(a, b);
    }
  }
  return out;
}

}  // namespace identify
