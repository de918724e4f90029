// Fit data of known truth: the model's own observed receptance at the analyser's lines, with
// optional complex Gaussian noise of a given relative level, and its exact modes.
#pragma once

#include <random>

#include "identify/fit/fit_data.hpp"
#include "identify/fit/identification_problem.hpp"
#include "identify/modal/receptance.hpp"

namespace identify::testing {

inline FitData MakeSyntheticFitData(const ChainModel& truth, double relative_noise = 0.0, unsigned seed = 1,
                                    double f_lo = 15.0, double f_hi = 500.0) {
  const auto params = ListParameters(truth);
  const Mbk mbk = AssembleMbk(truth, params, StartValues(params));
  const ModalSolution sol = ComputePoles(mbk);
  FitData d;
  d.file = "synthetic";
  std::vector<double> f;
  for (double x = 0.625; x <= f_hi + 1e-9; x += 0.625)
    if (x >= f_lo - 1e-9) f.push_back(x);
  d.f_hz = Eigen::Map<Eigen::VectorXd>(f.data(), static_cast<Eigen::Index>(f.size()));
  d.omega = AngularFrequencies(d.f_hz);
  d.band_lo_hz = f.front();
  d.band_hi_hz = f.back();
  d.averages = 5;
  const ReceptanceMatrix H = ObservedReceptance(mbk, sol, d.omega, d.window_power);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const char* names[6] = {"Hxx", "Hyx", "Hzx", "Hxy", "Hyy", "Hzy"};
  const int resp[6] = {0, 1, 2, 0, 1, 2}, exc[6] = {0, 0, 0, 1, 1, 1};
  for (int c = 0; c < 6; ++c) {
    FitChannel ch;
    ch.name = names[c];
    ch.response = resp[c];
    ch.excitation = exc[c];
    ch.H = H.col(3 * resp[c] + exc[c]);
    // Noise proportional to the driving points' level, so that the small cross FRFs are noisier.
    const double level = std::sqrt(H.col(3 * exc[c] + exc[c]).abs2().mean());
    ch.sigma = Eigen::VectorXd::Constant(d.num_lines(), std::max(relative_noise, 1e-6) * level);
    for (int l = 0; l < d.num_lines(); ++l)
      ch.H[l] += relative_noise * level * std::complex<double>(n01(rng), n01(rng)) / std::sqrt(2.0);
    ch.coherence = Eigen::VectorXd::Ones(d.num_lines());
    d.channels.push_back(ch);
  }
  for (const ModeSummary& m : ModalTable(sol)) {
    if (m.overdamped || m.f_hz < f_lo || m.f_hz > f_hi) continue;
    MeasuredMode mm;
    mm.pole = sol.s[m.pole] - mbk.window_decay;
    mm.f_hz = NaturalFrequencyHz(mm.pole);
    mm.zeta = DampingRatio(mm.pole);
    const Eigen::Matrix3cd R = mbk.R_sensor.transpose().cast<std::complex<double>>() * Residue(sol, m.pole) *
                               mbk.D_blow.cast<std::complex<double>>();
    mm.residues.resize(6);
    for (int c = 0; c < 6; ++c) mm.residues[c] = R(resp[c], exc[c]);
    d.modes.push_back(mm);
  }
  return d;
}

}  // namespace identify::testing
