#include "identify/export/modal_export.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "identify/export/export_metadata.hpp"

namespace identify {
namespace {
using cd = std::complex<double>;
const char* kConvention =
    "H(w) = sum_j R_j/(i w - s_j) + conj(R_j)/(i w - conj(s_j)) for kind pair, R_j/(i w - s_j) for kind real or "
    "single; exp(+i w t); receptance in m/N; machine frame; R in m/N rad/s";
const char* KindName(PoleKind k) { return k == PoleKind::kPair ? "pair" : k == PoleKind::kReal ? "real" : "single"; }
}  // namespace

std::vector<ExportedPole> ExportedPoles(const ModalSolution& sol) {
  std::vector<ExportedPole> out;
  std::vector<int> order = sol.modes;
  // A causal hysteretic system is real in time, so its modes pair with their conjugates as a
  // viscous one's do (a truncation: no finite sum of poles is its receptance); the
  // frequency-independent k (1 + i eta) has no conjugate pairs.
  const bool singles = sol.hysteretic && !sol.frequency_dependent;
  if (singles) {  // every pole, Im s > 0 ones first (those are the modes)
    for (int j = 0; j < sol.num_poles(); ++j)
      if (std::find(order.begin(), order.end(), j) == order.end()) order.push_back(j);
  }
  int mode = 1;
  for (int j : order) {
    ExportedPole p;
    p.mode = mode++;
    p.s = sol.s[j];
    p.residue = Residue(sol, j);
    p.kind = singles ? PoleKind::kSingle : p.s.imag() > 0 ? PoleKind::kPair : PoleKind::kReal;
    if (p.kind == PoleKind::kPair) {
      const double wn = std::abs(p.s), wd = p.s.imag();
      for (int a = 0; a < 3; ++a) {
        const double im = p.residue(a, a).imag();
        p.modal_stiffness[a] = im < 0 ? wn * wn / (-2.0 * wd * im) : 0.0;
      }
    }
    out.push_back(p);
  }
  return out;
}

Eigen::ArrayXXcd ReceptanceFromPoles(const std::vector<ExportedPole>& poles, const Eigen::VectorXd& omega) {
  Eigen::ArrayXXcd H = Eigen::ArrayXXcd::Zero(omega.size(), 9);
  for (Eigen::Index l = 0; l < omega.size(); ++l) {
    const cd iw(0, omega[l]);
    for (const auto& p : poles)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          cd h = p.residue(a, b) / (iw - p.s);
          if (p.kind == PoleKind::kPair) h += std::conj(p.residue(a, b)) / (iw - std::conj(p.s));
          H(l, 3 * a + b) += h;
        }
  }
  return H;
}

std::string FormatModalCsv(const ChainModel& model, const std::vector<ExportedPole>& poles) {
  std::string s = fmt::format("# format: {}\n", kModalCsvFormat);
  for (const auto& line : ModelMetadataLines(model)) s += "# " + line + "\n";
  const NamedPoint& P = model.point(model.measurement_point);
  s += fmt::format("# point: {} ({:.6g}, {:.6g}, {:.6g}) m\n", P.name, P.position.x(), P.position.y(), P.position.z());
  s += fmt::format("# convention: {}\n", kConvention);
  s += "# units: f_hz Hz, zeta -, s rad/s, k_x k_y k_z N/m (effective modal stiffness w_n^2/(-2 w_d Im R_aa)), "
       "R m/N rad/s\n";
  s += "mode,f_hz,zeta,s_re,s_im,kind,k_x,k_y,k_z";
  for (const char* ab : {"xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"})
    s += fmt::format(",R{0}_re,R{0}_im", ab);
  s += "\n";
  for (const auto& p : poles) {
    s += fmt::format("{},{:.17g},{:.17g},{:.17g},{:.17g},{}", p.mode, NaturalFrequencyHz(p.s), DampingRatio(p.s),
                     p.s.real(), p.s.imag(), KindName(p.kind));
    for (int a = 0; a < 3; ++a)
      s += p.kind == PoleKind::kPair ? fmt::format(",{:.17g}", p.modal_stiffness[a]) : std::string(",");
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) s += fmt::format(",{:.17g},{:.17g}", p.residue(a, b).real(), p.residue(a, b).imag());
    s += "\n";
  }
  return s;
}

nlohmann::json ModalToJson(const ChainModel& model, const std::vector<ExportedPole>& poles) {
  nlohmann::json j;
  j["format"] = kModalFormat;
  j["model"] = ModelMetadataJson(model);
  const NamedPoint& P = model.point(model.measurement_point);
  j["point"] = {{"name", P.name}, {"position_m", {P.position.x(), P.position.y(), P.position.z()}}};
  j["convention"] = kConvention;
  j["units"] = {{"f_hz", "Hz"}, {"s", "rad/s"}, {"residue", "m/N rad/s"}, {"modal_stiffness", "N/m"}};
  j["pairs"] = poles.empty() || poles.front().kind != PoleKind::kSingle;
  j["poles"] = nlohmann::json::array();
  for (const auto& p : poles) {
    nlohmann::json re = nlohmann::json::array(), im = nlohmann::json::array();
    for (int a = 0; a < 3; ++a) {
      re.push_back({p.residue(a, 0).real(), p.residue(a, 1).real(), p.residue(a, 2).real()});
      im.push_back({p.residue(a, 0).imag(), p.residue(a, 1).imag(), p.residue(a, 2).imag()});
    }
    nlohmann::json jp{{"mode", p.mode},
                      {"f_hz", NaturalFrequencyHz(p.s)},
                      {"zeta", DampingRatio(p.s)},
                      {"s", {{"re", p.s.real()}, {"im", p.s.imag()}}},
                      {"kind", KindName(p.kind)},
                      {"residue", {{"re", re}, {"im", im}}}};
    if (p.kind == PoleKind::kPair)
      jp["modal_stiffness_n_per_m"] = {
          {"x", p.modal_stiffness.x()}, {"y", p.modal_stiffness.y()}, {"z", p.modal_stiffness.z()}};
    j["poles"].push_back(jp);
  }
  return j;
}

}  // namespace identify
