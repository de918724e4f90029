// `identify export --format modal`: the poles and the 3 x 3 residue matrices at the measurement
// point, what chatter-stability and tap-test tools take. Convention (exp(+i w t), machine frame,
// receptance in m/N):
//
//   H(w) = sum over the listed poles j of [ R_j / (i w - s_j) + conj(R_j) / (i w - conj(s_j)) ]
//          for an oscillatory pole (Im s_j > 0, its conjugate implied), R_j / (i w - s_j) for a
//          real (overdamped) pole;  R_j = psi_j psi_j^T / a_j  [m/N * rad/s] (modal/poles.hpp).
//
// A model with hysteretic joints has no conjugate symmetry: all its poles are listed and the sum
// holds for w > 0 without the conj terms (the file says which, in `pairs`).
// Per oscillatory pole also the effective modal stiffness seen along each axis a at P,
// k_a = w_n^2 / (-2 w_d Im R_aa) [N/m] (exact for proportional damping: H_aa = 1 / (k_a (1 -
// (w/w_n)^2 + 2 i zeta w/w_n)) near the mode), the number tap-test tools report.
//
// CSV (identify-modal-csv/1): `# key: value` header lines (format, model, parameters, units,
// convention), then the row
//   mode,f_hz,zeta,s_re,s_im,kind,k_x,k_y,k_z,Rxx_re,Rxx_im,Rxy_re,...,Rzz_im
// (kind: pair | real | single; R in row-major a b order; k_* empty for non-pairs).
// JSON (identify-modal/1): {"format", "model", "point", "convention", "pairs", "poles": [{"mode",
//   "f_hz", "zeta", "s": {"re", "im"}, "kind", "modal_stiffness_n_per_m": {"x", "y", "z"},
//   "residue": {"re": [[3x3]], "im": [[3x3]]}}]}.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/model/chain_model.hpp"

namespace identify {

inline constexpr const char* kModalFormat = "identify-modal/1";
inline constexpr const char* kModalCsvFormat = "identify-modal-csv/1";

enum class PoleKind { kPair, kReal, kSingle };

struct ExportedPole {
  int mode = 0;            ///< 1-based, in the order of the modal table
  std::complex<double> s;  ///< [rad/s]
  PoleKind kind = PoleKind::kPair;
  Eigen::Matrix3cd residue;                                   ///< R_j [m/N rad/s], machine frame
  Eigen::Vector3d modal_stiffness = Eigen::Vector3d::Zero();  ///< k_x, k_y, k_z [N/m] (pairs)
};

/// The poles as listed in the export. Precondition: solution.ok().
std::vector<ExportedPole> ExportedPoles(const ModalSolution& solution);

/// H(w) from exported poles (lines x 9, column 3 a + b), by the convention above.
Eigen::ArrayXXcd ReceptanceFromPoles(const std::vector<ExportedPole>& poles, const Eigen::VectorXd& omega);

std::string FormatModalCsv(const ChainModel& model, const std::vector<ExportedPole>& poles);
nlohmann::json ModalToJson(const ChainModel& model, const std::vector<ExportedPole>& poles);

}  // namespace identify
