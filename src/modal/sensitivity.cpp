#include "identify/modal/sensitivity.hpp"

namespace identify {
namespace {
using cd = std::complex<double>;

}  // namespace

Eigen::MatrixXcd PoleDerivatives(const Mbk& mbk, const ModalSolution& sol, const std::vector<MbkDerivative>& dZ) {
  const int P = static_cast<int>(dZ.size());
  Eigen::MatrixXcd ds = Eigen::MatrixXcd::Zero(sol.num_poles(), P);
  for (int p = 0; p < P; ++p) {
    const MbkDerivative& d = dZ[static_cast<size_t>(p)];
    if (d.zero) continue;
    for (int j = 0; j < sol.num_poles(); ++j) {
      cd form = 0;  // U_j^T dZ(s_j) U_j
      for (const auto& e : d.entries)
        form +=
            sol.U(e.row, j) * (cd(e.dk, e.dk_loss) + sol.s[j] * e.db + sol.s[j] * sol.s[j] * e.dm) * sol.U(e.col, j);
      ds(j, p) = -form / sol.a[j];
    }
  }
  return ds;
}

std::vector<Eigen::Matrix3cd> ResidueDerivatives(const Mbk& mbk, const ModalSolution& sol,
                                                 const std::vector<MbkDerivative>& dZ, int j) {
  const int P = static_cast<int>(dZ.size());
  std::vector<Eigen::Matrix3cd> out(static_cast<size_t>(P), Eigen::Matrix3cd::Zero());
  const Eigen::VectorXcd uj = sol.U.col(j);
  const Eigen::Vector3cd psi = sol.psi.col(j);
  const cd sj = sol.s[j], aj = sol.a[j];
  const Eigen::VectorXcd Muj = mbk.M.cast<cd>() * uj, Buj = mbk.B.cast<cd>() * uj;
  // 1 / (a_k (s_j - s_k)) for k != j (0 for k = j or a repeated pole, where it is undefined).
  Eigen::VectorXcd inv_gap(sol.num_poles());
  for (int k = 0; k < sol.num_poles(); ++k) {
    const cd gap = sj - sol.s[k];
    inv_gap[k] = (k == j || std::abs(gap) <= 1e-12 * std::abs(sj)) ? cd(0) : 1.0 / (sol.a[k] * gap);
  }
  for (int p = 0; p < P; ++p) {
    const MbkDerivative& d = dZ[static_cast<size_t>(p)];
    if (d.zero) continue;
    // w = dZ(s_j) u_j; then U_k^T w for every k at once.
    Eigen::VectorXcd w = Eigen::VectorXcd::Zero(uj.size());
    cd zdAz = 0;  // z^T dA z = 2 s u^T dM u + u^T dB u
    for (const auto& e : d.entries) {
      w[e.row] += (cd(e.dk, e.dk_loss) + sj * e.db + sj * sj * e.dm) * uj[e.col];
      zdAz += uj[e.row] * (e.db + 2.0 * sj * e.dm) * uj[e.col];
    }
    const Eigen::VectorXcd forms = sol.U.transpose() * w;
    const Eigen::VectorXcd c = -(forms.array() * inv_gap.array()).matrix();
    const Eigen::VectorXcd du = sol.U * c;
    const cd dsj = -forms[j] / aj;
    // a_j = z^T A z with z = [s u; u], A = [[0, M], [M, B]]; with the u_j component of dz left
    // out, da = 2 z^T A dz + z^T dA z, dz = [ds u + s du; du], dA = [0 dM; dM dB].
    const cd zAdz =
        sj * cd(Muj.transpose() * du) + cd(Muj.transpose() * (dsj * uj + sj * du)) + cd(Buj.transpose() * du);
    const cd da = 2.0 * zAdz + zdAz;
    Eigen::Vector3cd dpsi = mbk.G.cast<cd>() * du;
    if (d.dG.size()) dpsi += d.dG.cast<cd>() * uj;  // psi = G u: a moved pivot moves G too
    out[static_cast<size_t>(p)] =
        (dpsi * psi.transpose() + psi * dpsi.transpose()) / aj - psi * psi.transpose() * da / (aj * aj);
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
    const Eigen::MatrixXcd dB = dZ[p].dB.cast<cd>(), dM = dZ[p].dM.cast<cd>();
    for (Eigen::Index l = 0; l < s.size(); ++l) {
      const Eigen::MatrixXcd& Xl = X[static_cast<size_t>(l)];
      Eigen::Matrix3cd dH = -Xl.transpose() * (dK + s[l] * dB + s[l] * s[l] * dM) * Xl;
      if (dZ[p].dG.size()) {  // H = G X: d(G Z^-1 G^T) also holds dG X + (dG X)^T
        const Eigen::Matrix3cd dGX = dZ[p].dG.cast<cd>() * Xl;
        dH += dGX + dGX.transpose();
      }
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) out[p](l, 3 * a + b) = dH(a, b);
    }
  }
  return out;
}

}  // namespace identify
