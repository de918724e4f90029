#include "identify/stability/tip_receptance.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "identify/modal/receptance.hpp"

namespace identify {
namespace {

std::vector<Eigen::Matrix2cd> XyBlocks(const ReceptanceMatrix& H) {
  std::vector<Eigen::Matrix2cd> G(static_cast<size_t>(H.rows()));
  for (Eigen::Index l = 0; l < H.rows(); ++l)
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) G[static_cast<size_t>(l)](a, b) = H(l, ReceptanceColumn(a, b));
  return G;
}

}  // namespace

Eigen::Matrix2cd TipReceptance::At(double w) const {
  if (evaluate) return evaluate(w);
  const double* begin = omega.data();
  const double* end = begin + omega.size();
  const double* it = std::upper_bound(begin, end, w);
  if (it == begin) return G.front();
  if (it == end) return G.back();
  const size_t hi = static_cast<size_t>(it - begin), lo = hi - 1;
  const double t = (w - omega[static_cast<Eigen::Index>(lo)]) /
                   (omega[static_cast<Eigen::Index>(hi)] - omega[static_cast<Eigen::Index>(lo)]);
  return (1 - t) * G[lo] + t * G[hi];
}

std::vector<Eigen::Matrix2cd> ModelTipReceptance(const Mbk& mbk, const ModalSolution& solution,
                                                 const Eigen::VectorXd& omega) {
  const bool modal = solution.ok() && !solution.frequency_dependent && !mbk.frequency_dependent();
  return XyBlocks(modal ? ModalReceptance(solution, omega) : DirectReceptance(mbk, omega));
}

Eigen::VectorXd ChatterFrequencyGrid(const ModalSolution& solution, double f_max_hz, int max_points) {
  double f_lo = INFINITY, f_hi = 0, zeta_min = 0.05;
  for (int j : solution.modes) {
    const std::complex<double> s = solution.s[j];
    if (!(s.imag() > 0)) continue;
    const double f = NaturalFrequencyHz(s);
    f_lo = std::min(f_lo, f), f_hi = std::max(f_hi, f);
    zeta_min = std::min(zeta_min, std::max(1e-4, DampingRatio(s)));
  }
  if (!(f_hi > 0)) f_lo = 1.0, f_hi = 1000.0;
  f_lo *= 0.5, f_hi *= 2.0;
  if (f_max_hz > 0) f_hi = std::min(f_hi, f_max_hz), f_lo = std::min(f_lo, 0.5 * f_hi);
  // 12 lines in the half-power band 2 zeta f: a ratio of 1 + zeta / 6 between neighbours.
  const double ratio = 1.0 + zeta_min / 6.0;
  const int n = std::clamp(static_cast<int>(std::ceil(std::log(f_hi / f_lo) / std::log(ratio))) + 1, 200, max_points);
  Eigen::VectorXd omega(n);
  for (int i = 0; i < n; ++i) omega[i] = 2 * std::numbers::pi * f_lo * std::pow(f_hi / f_lo, double(i) / (n - 1));
  return omega;
}

TipReceptance ModelTipReceptanceOn(const Mbk& mbk, const ModalSolution& solution, const Eigen::VectorXd& omega) {
  TipReceptance t;
  t.omega = omega;
  t.G = ModelTipReceptance(mbk, solution, omega);
  t.source = "model";
  t.evaluate = [mbk, solution](double w) {
    return ModelTipReceptance(mbk, solution, Eigen::VectorXd::Constant(1, w))[0];
  };
  return t;
}

TipReceptance MeasuredTipReceptance(const FrfData& data) {
  const FrfData r = ToReceptance(data);
  const char* names[2][2] = {{"Hxx", "Hxy"}, {"Hyx", "Hyy"}};
  int index[2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      index[a][b] = r.FindChannel("xy"[a], "xy"[b]);
      if (index[a][b] < 0) index[a][b] = r.FindChannel(names[a][b]);
      if (index[a][b] < 0)
        throw InputError(data.file, 0, "--frf",
                         fmt::format("the measurement has no channel {} (the stability analysis needs Hxx, Hxy, Hyx "
                                     "and Hyy at the tool tip)",
                                     names[a][b]));
    }
  TipReceptance t;
  t.source = data.file;
  std::vector<double> omega;
  for (int l = 0; l < r.num_lines(); ++l) {
    bool coherent = true;
    Eigen::Matrix2cd G;
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        const FrfChannel& ch = r.channels[static_cast<size_t>(index[a][b])];
        G(a, b) = ch.values[l];
        if (a == b && ch.coherence.size() == r.num_lines() && !(ch.coherence[l] >= kMinCoherence)) coherent = false;
      }
    if (!coherent) continue;
    omega.push_back(2 * std::numbers::pi * r.freq_hz[l]);
    t.G.push_back(G);
  }
  t.omega = Eigen::Map<const Eigen::VectorXd>(omega.data(), static_cast<Eigen::Index>(omega.size()));
  return t;
}

}  // namespace identify
