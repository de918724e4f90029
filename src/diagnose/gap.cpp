// The gap of a fitted model against the modal estimate (AnalyseGap), and the two receptance
// differences that size an effect (ReceptanceDifference, IdentifiableDifference).
#include <fmt/format.h>
#include <algorithm>
#include <cmath>

#include "fit/local_solvers.hpp"
#include "identify/diagnose/diagnose.hpp"
#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/modal/receptance.hpp"
#include "identify/model/parameters.hpp"

namespace identify {

const char* ToString(ModeMatch m) {
  switch (m) {
    case ModeMatch::kMatched: return "matched";
    case ModeMatch::kMissing: return "missing";
    case ModeMatch::kExtra: return "extra";
  }
  return "?";
}

namespace {
// The lines both differences are taken on: 10-500 Hz at 0.625 Hz, the effects datasets' READMEs'.
Eigen::VectorXd DifferenceLinesHz() {
  std::vector<double> f;
  for (double x = 10.0; x <= 500.0 + 1e-9; x += 0.625) f.push_back(x);
  return Eigen::Map<Eigen::VectorXd>(f.data(), static_cast<Eigen::Index>(f.size()));
}
}  // namespace

double ReceptanceDifference(const ChainModel& reference, const ChainModel& other) {
  const Eigen::VectorXd omega = AngularFrequencies(DifferenceLinesHz());
  auto observed = [&](const ChainModel& m) {
    const auto params = ListParameters(m);
    const Mbk mbk = AssembleMbk(m, params, StartValues(params));
    return ObservedReceptance(mbk, ComputePoles(mbk), omega, 2);  // as an accelerance test sees it
  };
  const ReceptanceMatrix a = observed(reference), b = observed(other);
  double num = 0, den = 0;
  for (int exc = 0; exc < 2; ++exc)
    for (int resp = 0; resp < 3; ++resp) {
      const int col = 3 * resp + exc;
      num += (b.col(col) - a.col(col)).abs2().sum();
      den += a.col(col).abs2().sum();
    }
  return den > 0 ? std::sqrt(num / den) : 0.0;
}

double IdentifiableDifference(const ChainModel& model, const ChainModel& truth, int starts, int threads) {
  // The truth's noise-free observed receptances as fit data, every line with the same sigma (the
  // RMS of all of them), so that the fit's cost is the numerator of the normalised difference.
  FitData data;
  data.f_hz = DifferenceLinesHz();
  data.omega = AngularFrequencies(data.f_hz);
  data.band_lo_hz = data.f_hz[0];
  data.band_hi_hz = data.f_hz[data.f_hz.size() - 1];
  data.window_power = 2;
  const auto truth_params = ListParameters(truth);
  const Mbk mbk = AssembleMbk(truth, truth_params, StartValues(truth_params));
  const ReceptanceMatrix H = ObservedReceptance(mbk, ComputePoles(mbk), data.omega, data.window_power);
  const char* axes = "xyz";
  double den = 0;
  for (int exc = 0; exc < 2; ++exc)
    for (int resp = 0; resp < 3; ++resp) {
      FitChannel ch;
      ch.name = fmt::format("H{}{}", axes[resp], axes[exc]);
      ch.response = resp;
      ch.excitation = exc;
      ch.H = H.col(3 * resp + exc);
      den += ch.H.squaredNorm();
      data.channels.push_back(ch);
    }
  if (!(den > 0)) return 0.0;
  const double sigma = std::sqrt(den / static_cast<double>(6 * data.num_lines()));
  for (FitChannel& ch : data.channels) {
    ch.sigma = Eigen::VectorXd::Constant(data.num_lines(), sigma);
    ch.coherence = Eigen::VectorXd::Ones(data.num_lines());
  }
  // The truth's own modes in the band as the measured ones (spread 0.1 % in f, 1 % in zeta, about
  // what the estimator gives on good data), so that the search runs on them as on a measurement.
  {
    const IdentificationProblem tp(truth, data, kReceptanceOnly);
    FitWorkspace tw = tp.MakeWorkspace();
    if (tp.Evaluate(tp.StartX(), &tw))
      for (int j : tw.solution.modes) {
        const std::complex<double> pole = tp.ObservedPole(tw, j);
        const double f = NaturalFrequencyHz(pole);
        if (pole.imag() <= 0 || f < data.band_lo_hz || f > data.band_hi_hz) continue;
        MeasuredMode m;
        m.pole = pole;
        m.f_hz = f;
        m.zeta = DampingRatio(pole);
        m.f_hz_std = 1e-3 * f;
        m.zeta_std = 1e-2 * m.zeta;
        m.residues = tp.ModelResidues(tw, j);
        data.modes.push_back(m);
      }
  }
  // The model as the diagnosis fits it (machine parameters, then the blows' tilts): by the
  // multistart fit, as an effect can be taken up far from the start (two
  // modes' stiffnesses exchanged), and by Levenberg-Marquardt from the start (the truth less its
  // effect); the better.
  double best = ReceptanceDifference(model, truth);
  FitOptions options;
  options.starts = starts;
  options.threads = threads;
  if (starts > 0) {
    const FitResult r = Identify(model, data, options, nullptr);
    if (r.ok()) best = std::min(best, ReceptanceDifference(truth, r.fitted_model));
  }
  const ChainModel free_blows = WithFreeBlowDirections(model, data, options.blow_bound);
  FitData receptance_only = data;
  receptance_only.modes.clear();
  const IdentificationProblem p(free_blows, receptance_only, kReceptanceOnly);
  const internal::LocalResult local = internal::LevenbergMarquardt(p, p.StartX(), true, 100);
  FitWorkspace ws = p.MakeWorkspace();
  if (std::isfinite(local.cost) && p.Evaluate(local.x, &ws)) {
    Eigen::VectorXd res(p.num_receptance_residuals());
    p.ReceptanceResiduals(ws, res.data(), nullptr);
    best = std::min(best, std::sqrt(res.squaredNorm() * sigma * sigma / den));
  }
  return best;
}

namespace {

using cd = std::complex<double>;

// A measured mode is missing from the model when the paired model pole lies more than this far
// away in log-frequency (about 20 %): a pairing that far is the assignment's last resort.
constexpr double kMissingModeLogDistance = 0.2;
// Bands reach this many half-power bandwidths (f zeta) either side of a measured mode.
constexpr double kModeBandHalfWidths = 3.0;

// Per line and channel, the model's squared standardised residual minus the modal estimate's;
// fills the gap's chi^2 sums and channel names, and the estimate's standardised residuals laid
// out as the fit lays out its own (for their line correlation).
Eigen::MatrixXd ResidualExcess(const FitData& d, const Eigen::MatrixXcd& H, const ModalEstimate& estimate,
                               GapBreakdown* g, Eigen::VectorXd* reference_residuals) {
  const int L = d.num_lines(), C = d.num_channels();
  Eigen::MatrixXd excess = Eigen::MatrixXd::Zero(L, C);
  reference_residuals->resize(2 * L * C);
  for (int c = 0; c < C; ++c) {
    const FitChannel& ch = d.channels[static_cast<size_t>(c)];
    g->channel_names.push_back(ch.name);
    int e = -1;
    for (size_t k = 0; k < estimate.channel_names.size(); ++k)
      if (estimate.channel_names[k] == ch.name) e = static_cast<int>(k);
    const Eigen::VectorXcd ref = e >= 0 && estimate.ok() ? estimate.Synthesise(e, d.omega) : Eigen::VectorXcd(H.col(c));
    for (int l = 0; l < L; ++l) {
      const double m2 = ch.weight * std::norm((H(l, c) - ch.H[l]) / ch.sigma[l]);
      const cd rr = std::sqrt(ch.weight) * (ref[l] - ch.H[l]) / ch.sigma[l];
      (*reference_residuals)[2 * (c * L + l)] = rr.real();
      (*reference_residuals)[2 * (c * L + l) + 1] = rr.imag();
      const double r2 = std::norm(rr);
      excess(l, c) = m2 - r2;
      g->model_chi2 += m2;
      g->reference_chi2 += r2;
    }
  }
  g->residuals = 2 * L * C;
  return excess;
}

// Bands: around each measured mode (+-3 half-power bandwidths, split where two meet), and the
// stretches between them, in frequency order over the fitted band.
std::vector<GapBand> BandsAroundModes(const FitData& d) {
  std::vector<std::pair<double, int>> centres;
  for (size_t i = 0; i < d.modes.size(); ++i) centres.push_back({d.modes[i].f_hz, static_cast<int>(i)});
  std::sort(centres.begin(), centres.end());
  std::vector<GapBand> bands;
  double cursor = d.band_lo_hz;
  for (size_t k = 0; k < centres.size(); ++k) {
    const MeasuredMode& m = d.modes[static_cast<size_t>(centres[k].second)];
    double lo = m.f_hz * (1.0 - kModeBandHalfWidths * m.zeta), hi = m.f_hz * (1.0 + kModeBandHalfWidths * m.zeta);
    if (k > 0) lo = std::max(lo, 0.5 * (centres[k - 1].first + m.f_hz));
    if (k + 1 < centres.size()) {
      const MeasuredMode& next = d.modes[static_cast<size_t>(centres[k + 1].second)];
      hi = std::min(hi, 0.5 * (m.f_hz + next.f_hz));
    }
    lo = std::max(lo, cursor);
    if (lo > cursor + 1e-9)
      bands.push_back({cursor, lo, fmt::format("{:.1f}-{:.1f} Hz (between modes)", cursor, lo), -1, 0});
    bands.push_back({lo, hi, fmt::format("mode {} ({:.1f} Hz)", k + 1, m.f_hz), centres[k].second, 0});
    cursor = hi;
  }
  if (cursor < d.band_hi_hz)
    bands.push_back(
        {cursor, d.band_hi_hz,
         fmt::format("{:.1f}-{:.1f} Hz ({})", cursor, d.band_hi_hz, centres.empty() ? "band" : "above the modes"), -1,
         0});
  return bands;
}

// What the modal estimate's extra parameters take from the noise (GapBreakdown::noise_floor).
void NoiseFloor(const IdentificationProblem& problem, const ModalEstimate& estimate,
                const Eigen::VectorXd& reference_residuals, GapBreakdown* g) {
  const FitData& d = problem.data();
  // The estimate's real parameters: 2 per pole, and per channel 2 per residue and 2 residual terms.
  int estimated_channels = 0;
  for (const FitChannel& ch : d.channels)
    estimated_channels += std::find(estimate.channel_names.begin(), estimate.channel_names.end(), ch.name) !=
                          estimate.channel_names.end();
  const int m = estimate.ok() ? static_cast<int>(estimate.modes.size()) : 0;
  const int p_estimate = estimate.ok() ? 2 * m + estimated_channels * (2 * m + 2) : 0;
  const double s2 = g->reference_chi2 / std::max(1, g->residuals - p_estimate);
  // Smooth parameters fit the slow part of the noise: with noise correlated between lines, each
  // takes about s^2 times the noise's long-run variance ratio 1 + 2 sum Re rho_k (rho from the
  // estimate's residuals, the closest to pure noise), not s^2.
  g->noise_correlation_factor = 1.0;
  for (const cd& rho : LineCorrelation(d, reference_residuals)) g->noise_correlation_factor += 2.0 * rho.real();
  g->noise_correlation_factor = std::max(1.0, g->noise_correlation_factor);
  g->noise_floor = std::max(0, p_estimate - problem.num_free()) * s2 * g->noise_correlation_factor;
}

// The excess summed into the channels x bands map, normalised to shares of its positive part.
void ShareByChannelAndBand(const FitData& d, const Eigen::MatrixXd& excess, std::vector<GapBand> bands,
                           GapBreakdown* g) {
  const int C = d.num_channels();
  g->map = Eigen::MatrixXd::Zero(C, static_cast<Eigen::Index>(bands.size()));
  for (int l = 0; l < d.num_lines(); ++l) {
    size_t b = 0;
    while (b + 1 < bands.size() && d.f_hz[l] >= bands[b].f_hi_hz) ++b;
    for (int c = 0; c < C; ++c) g->map(c, static_cast<Eigen::Index>(b)) += excess(l, c);
  }
  const double positive = g->map.cwiseMax(0.0).sum();
  if (positive > 0)
    g->map = g->map.cwiseMax(0.0) / positive;
  else
    g->map.setZero();
  for (size_t b = 0; b < bands.size(); ++b) bands[b].share = g->map.col(static_cast<Eigen::Index>(b)).sum();
  for (int c = 0; c < C; ++c) g->channel_share.push_back(g->map.row(c).sum());
  g->bands = std::move(bands);
}

// Modes: each measured one matched or missing, with its errors, then the model's extra ones in
// the band, all by frequency.
std::vector<GapMode> ModeTable(const IdentificationProblem& problem, const FitWorkspace& ws,
                               const std::vector<GapBand>& bands) {
  const FitData& d = problem.data();
  const ModePairing pairing = problem.PairModes(ws);
  std::vector<bool> claimed(static_cast<size_t>(ws.solution.num_poles()), false);
  auto band_share = [&](int measured) {
    for (const auto& b : bands)
      if (b.mode == measured) return b.share;
    return 0.0;
  };
  std::vector<GapMode> modes;
  for (size_t i = 0; i < d.modes.size(); ++i) {
    GapMode gm;
    gm.measured = static_cast<int>(i);
    gm.f_measured = d.modes[i].f_hz;
    gm.zeta_measured = d.modes[i].zeta;
    gm.share = band_share(static_cast<int>(i));
    const int j = pairing.model_pole[i];
    const double f = j >= 0 ? NaturalFrequencyHz(problem.ObservedPole(ws, j)) : 0.0;
    if (j < 0 || std::abs(std::log(f / gm.f_measured)) > kMissingModeLogDistance) {
      gm.status = ModeMatch::kMissing;
    } else {
      gm.status = ModeMatch::kMatched;
      gm.model_pole = j;
      claimed[static_cast<size_t>(j)] = true;
      gm.f_model = f;
      gm.zeta_model = DampingRatio(problem.ObservedPole(ws, j));
      const Eigen::VectorXcd Rm = problem.ModelResidues(ws, j);
      gm.amplitude_error = Rm.norm() / std::max(d.modes[i].residues.norm(), 1e-300) - 1.0;
      gm.mac = pairing.mac[i];
    }
    modes.push_back(gm);
  }
  for (int j : ws.solution.modes) {
    if (claimed[static_cast<size_t>(j)] || ws.solution.s[j].imag() <= 0) continue;
    const double f = NaturalFrequencyHz(problem.ObservedPole(ws, j));
    if (f < d.band_lo_hz || f > d.band_hi_hz) continue;
    GapMode gm;
    gm.status = ModeMatch::kExtra;
    gm.model_pole = j;
    gm.f_model = f;
    gm.zeta_model = DampingRatio(problem.ObservedPole(ws, j));
    modes.push_back(gm);
  }
  std::sort(modes.begin(), modes.end(), [](const GapMode& a, const GapMode& b) {
    return (a.measured >= 0 ? a.f_measured : a.f_model) < (b.measured >= 0 ? b.f_measured : b.f_model);
  });
  return modes;
}

}  // namespace

GapBreakdown AnalyseGap(const IdentificationProblem& problem, const Eigen::VectorXd& x, const ModalEstimate& estimate) {
  GapBreakdown g;
  FitWorkspace ws = problem.MakeWorkspace();
  if (!problem.Evaluate(x, &ws)) return g;
  Eigen::VectorXd reference_residuals;
  const Eigen::MatrixXd excess =
      ResidualExcess(problem.data(), problem.ModelReceptance(ws), estimate, &g, &reference_residuals);
  NoiseFloor(problem, estimate, reference_residuals, &g);
  g.total = std::max(0.0, excess.sum() - g.noise_floor);
  ShareByChannelAndBand(problem.data(), excess, BandsAroundModes(problem.data()), &g);
  g.modes = ModeTable(problem, ws, g.bands);
  return g;
}

}  // namespace identify
