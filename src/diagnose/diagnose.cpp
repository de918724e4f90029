#include "identify/diagnose/diagnose.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <mutex>
#include <numbers>

#include "fit/local_solvers.hpp"
#include "identify/common/diagnostics.hpp"
#include "identify/common/parallel.hpp"
#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/modal/receptance.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;


// Standardised receptance misfit of a problem at x (sum of squares), or +inf.
double ReceptanceChi2(const IdentificationProblem& p, const Eigen::VectorXd& x) {
  FitWorkspace ws = p.MakeWorkspace();
  if (!p.Evaluate(x, &ws)) return std::numeric_limits<double>::infinity();
  Eigen::VectorXd r(p.num_receptance_residuals());
  p.ReceptanceResiduals(ws, r.data(), nullptr);
  return r.squaredNorm();
}

// The two folds of the held-out test: blocks of 8 lines (5 Hz at 0.625 Hz) alternating.
std::pair<std::vector<int>, std::vector<int>> Folds(int lines) {
  std::vector<int> a, b;
  for (int l = 0; l < lines; ++l) ((l / 8) % 2 == 0 ? a : b).push_back(l);
  return {a, b};
}

// Held-out misfit of `model` (start values: where to start): fitted on one fold, predicting the
// other, both ways, on the receptance alone. Returns the sum, and the number of residuals.
double HeldOut(const ChainModel& model, const FitData& data, int* residuals) {
  const auto [fa, fb] = Folds(data.num_lines());
  const FitData A = SelectLines(data, fa, false), B = SelectLines(data, fb, false);
  const ObjectiveWeights w{0.0, 0.0, 1.0, 0.0};
  double total = 0;
  int n = 0;
  for (int k = 0; k < 2; ++k) {
    const FitData& fit = k == 0 ? A : B;
    const FitData& other = k == 0 ? B : A;
    const IdentificationProblem pf(model, fit, w), po(model, other, w);
    const internal::LocalResult r = internal::LevenbergMarquardt(pf, pf.StartX(), true, 20);
    total += ReceptanceChi2(po, std::isfinite(r.cost) ? r.x : pf.StartX());
    n += po.num_receptance_residuals();
  }
  if (residuals) *residuals = n;
  return total;
}

// Frequencies where the data want modes the model does not give: measured modes it misses or
// matches badly, and the middle of the bands with the largest gap.
EffectHints Hints(const GapBreakdown& gap, const FitData& data) {
  EffectHints h;
  h.band_lo_hz = data.band_lo_hz;
  h.band_hi_hz = data.band_hi_hz;
  h.header_window_decay = data.header_window_decay;
  for (const auto& m : gap.modes)
    if (m.status == "missing" || (m.status == "matched" && (m.mac < 0.9 || std::abs(m.amplitude_error) > 0.3)))
      h.frequencies_hz.push_back(m.f_measured);
  std::vector<GapBand> bands = gap.bands;
  std::sort(bands.begin(), bands.end(), [](const GapBand& a, const GapBand& b) { return a.share > b.share; });
  for (size_t i = 0; i < bands.size() && i < 2; ++i)
    if (bands[i].share > 0.1) h.frequencies_hz.push_back(0.5 * (bands[i].f_lo_hz + bands[i].f_hi_hz));
  return h;
}

struct Refit {
  Eigen::VectorXd x;
  double cost = std::numeric_limits<double>::infinity();
};

// Refits a candidate from the current fit: every start set of its new parameters, Levenberg-
// Marquardt on the whole objective; the best.
Refit RefitCandidate(const EffectCandidate& c, const FitData& data) {
  const IdentificationProblem p(c.model, data, ObjectiveWeightsOf(data));
  std::vector<Eigen::VectorXd> starts;
  if (c.start_sets.empty()) starts.push_back(p.StartX());
  for (const auto& set : c.start_sets) {
    Eigen::VectorXd v = StartValues(p.parameters());
    for (const auto& [name, value] : set) {
      const int i = FindParameter(p.parameters(), name);
      if (i >= 0) v[i] = value;
    }
    starts.push_back(p.XOf(v).cwiseMax(p.LowerX()).cwiseMin(p.UpperX()));
  }
  // Some iterations from every start set tell which leads where; the best one is finished. Too
  // few mislead: a missing mass that ends light and far off at a bound can then still look
  // better than the start that ends near the truth.
  Refit best;
  for (const Eigen::VectorXd& x0 : starts) {
    const internal::LocalResult r = internal::LevenbergMarquardt(p, x0, true, starts.size() > 1 ? 20 : 50);
    if (r.cost < best.cost) best = {r.x, r.cost};
  }
  if (starts.size() > 1 && std::isfinite(best.cost)) {
    const internal::LocalResult r = internal::LevenbergMarquardt(p, best.x, true, 50);
    if (r.cost <= best.cost) best = {r.x, r.cost};
  }
  return best;
}

EffectScore Score(const EffectCandidate& c, const FitData& data, const ModalEstimate& estimate, const GapBreakdown& gap0,
                  double heldout_base, double noise, const DiagnosisOptions& options) {
  EffectScore s;
  s.kind = c.kind;
  s.location = c.location;
  s.extra_parameters = c.extra_parameters;
  s.gap_before = gap0.total;
  const Refit r = RefitCandidate(c, data);
  if (!std::isfinite(r.cost)) return s;
  const IdentificationProblem p(c.model, data, ObjectiveWeightsOf(data));
  s.ok = true;
  s.x = r.x;
  s.fitted = WithParameterValues(c.model, p.parameters(), p.Values(r.x));
  s.new_parameters = c.new_parameters;
  s.gap_after = AnalyseGap(p, r.x, estimate).total;
  s.reduction = gap0.total > 0 ? (gap0.total - s.gap_after) / gap0.total : 0.0;
  s.threshold = options.significance * noise * (1.0 + std::max(0, c.extra_parameters));
  s.information = s.gap_after + std::log(std::max(2, gap0.residuals)) * noise * std::max(0, c.extra_parameters);
  s.evidence = c.evidence;
  if (c.evidence != "header" && s.reduction < options.min_reduction) {
    // It cannot count whatever its held-out misfit; the two held-out fits (most of a
    // candidate's cost) are spared.
    s.heldout = s.heldout_gain = std::numeric_limits<double>::quiet_NaN();
    s.score = -std::numeric_limits<double>::infinity();
    return s;
  }
  s.heldout = HeldOut(s.fitted, data, nullptr);
  s.heldout_gain = heldout_base - s.heldout;
  s.score = s.heldout_gain - s.threshold;
  if (c.evidence == "header") {
    // Declared by the measurement itself: present unless the data contradict it (the model with
    // it predicts the held-out lines clearly worse).
    s.significant = s.heldout_gain > -s.threshold;
  } else {
    s.significant = s.heldout_gain > s.threshold && s.reduction >= options.min_reduction;
  }
  return s;
}

// The effect's own parameters with their 95 % intervals (the covariance of the whole refit).
// And how much of the receptance it changes that the model without it could not (base: the
// fitted model without it).
void FillSize(const ChainModel& base, const FitData& data, const DiagnosisOptions& options, EffectScore* s) {
  s->identifiable_size = IdentifiableDifference(base, s->fitted);
  const IdentificationProblem p(s->fitted, data, ObjectiveWeightsOf(data));
  const FitResult at = EvaluateAt(p, p.StartX(), true, options.fit);
  s->size.clear();
  for (const auto& e : at.parameters)
    if (std::find(s->new_parameters.begin(), s->new_parameters.end(), e.name) != s->new_parameters.end()) s->size.push_back(e);
}

// Effects the measurement's header declares (and the data do not contradict) first: they are
// facts of the test, and others are looked for on top of them; then the significant effects
// the FRFs show, the best explanation (least information criterion) first; then the rest.
bool Better(const EffectScore& a, const EffectScore& b) {
  if (a.ok != b.ok) return a.ok;
  if (a.significant != b.significant) return a.significant;
  const bool ha = a.evidence == "header", hb = b.evidence == "header";
  if (a.significant && ha != hb) return ha;
  if (a.significant && a.information != b.information) return a.information < b.information;
  if (a.score != b.score) return a.score > b.score;
  return a.reduction > b.reduction;  // the ones not scored on held-out lines, by gap removed
}

}  // namespace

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

double IdentifiableDifference(const ChainModel& model, const ChainModel& truth, int starts) {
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
    const IdentificationProblem tp(truth, data, ObjectiveWeights{0.0, 0.0, 1.0, 0.0});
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
  options.threads = 1;
  const FitResult r = Identify(model, data, options, nullptr);
  if (r.ok) best = std::min(best, ReceptanceDifference(truth, r.fitted_model));
  const ChainModel free_blows = WithFreeBlowDirections(model, data, options.blow_bound);
  FitData receptance_only = data;
  receptance_only.modes.clear();
  const IdentificationProblem p(free_blows, receptance_only, ObjectiveWeights{0.0, 0.0, 1.0, 0.0});
  const internal::LocalResult local = internal::LevenbergMarquardt(p, p.StartX(), true, 100);
  FitWorkspace ws = p.MakeWorkspace();
  if (std::isfinite(local.cost) && p.Evaluate(local.x, &ws)) {
    Eigen::VectorXd res(p.num_receptance_residuals());
    p.ReceptanceResiduals(ws, res.data(), nullptr);
    best = std::min(best, std::sqrt(res.squaredNorm() * sigma * sigma / den));
  }
  return best;
}

GapBreakdown AnalyseGap(const IdentificationProblem& problem, const Eigen::VectorXd& x, const ModalEstimate& estimate) {
  const FitData& d = problem.data();
  GapBreakdown g;
  FitWorkspace ws = problem.MakeWorkspace();
  if (!problem.Evaluate(x, &ws)) return g;
  const Eigen::MatrixXcd H = problem.ModelReceptance(ws);
  const int L = d.num_lines(), C = d.num_channels();
  // Per line and channel: the model's squared standardised residual minus the modal estimate's.
  Eigen::MatrixXd excess = Eigen::MatrixXd::Zero(L, C);
  Eigen::VectorXd reference_residuals(2 * L * C);  // the estimate's, standardised, as the fit lays them out
  for (int c = 0; c < C; ++c) {
    const FitChannel& ch = d.channels[static_cast<size_t>(c)];
    g.channel_names.push_back(ch.name);
    int e = -1;
    for (size_t k = 0; k < estimate.channel_names.size(); ++k)
      if (estimate.channel_names[k] == ch.name) e = static_cast<int>(k);
    const Eigen::VectorXcd ref = e >= 0 && estimate.ok() ? estimate.Synthesise(e, d.omega) : Eigen::VectorXcd(H.col(c));
    for (int l = 0; l < L; ++l) {
      const double m2 = ch.weight * std::norm((H(l, c) - ch.H[l]) / ch.sigma[l]);
      const cd rr = std::sqrt(ch.weight) * (ref[l] - ch.H[l]) / ch.sigma[l];
      reference_residuals[2 * (c * L + l)] = rr.real();
      reference_residuals[2 * (c * L + l) + 1] = rr.imag();
      const double r2 = std::norm(rr);
      excess(l, c) = m2 - r2;
      g.model_chi2 += m2;
      g.reference_chi2 += r2;
    }
  }
  g.residuals = 2 * L * C;

  // Bands: around each measured mode (+-3 half-power bandwidths, split where two meet), and the
  // stretches between them.
  std::vector<std::pair<double, int>> centres;
  for (size_t i = 0; i < d.modes.size(); ++i) centres.push_back({d.modes[i].f_hz, static_cast<int>(i)});
  std::sort(centres.begin(), centres.end());
  std::vector<GapBand> bands;
  double cursor = d.band_lo_hz;
  for (size_t k = 0; k < centres.size(); ++k) {
    const MeasuredMode& m = d.modes[static_cast<size_t>(centres[k].second)];
    double lo = m.f_hz * (1.0 - 3.0 * m.zeta), hi = m.f_hz * (1.0 + 3.0 * m.zeta);
    if (k > 0) lo = std::max(lo, 0.5 * (centres[k - 1].first + m.f_hz));
    if (k + 1 < centres.size()) {
      const MeasuredMode& next = d.modes[static_cast<size_t>(centres[k + 1].second)];
      hi = std::min(hi, 0.5 * (m.f_hz + next.f_hz));
    }
    lo = std::max(lo, cursor);
    if (lo > cursor + 1e-9) bands.push_back({cursor, lo, fmt::format("{:.1f}-{:.1f} Hz (between modes)", cursor, lo), -1, 0});
    bands.push_back({lo, hi, fmt::format("mode {} ({:.1f} Hz)", k + 1, m.f_hz), centres[k].second, 0});
    cursor = hi;
  }
  if (cursor < d.band_hi_hz) bands.push_back({cursor, d.band_hi_hz, fmt::format("{:.1f}-{:.1f} Hz ({})", cursor, d.band_hi_hz,
                                                                                 centres.empty() ? "band" : "above the modes"), -1, 0});
  g.map = Eigen::MatrixXd::Zero(C, static_cast<Eigen::Index>(bands.size()));
  for (int l = 0; l < L; ++l) {
    size_t b = 0;
    while (b + 1 < bands.size() && d.f_hz[l] >= bands[b].f_hi_hz) ++b;
    for (int c = 0; c < C; ++c) g.map(c, static_cast<Eigen::Index>(b)) += excess(l, c);
  }
  // The estimate's real parameters: 2 per pole, and per channel 2 per residue and 2 residual terms.
  int estimated_channels = 0;
  for (const FitChannel& ch : d.channels)
    estimated_channels += std::find(estimate.channel_names.begin(), estimate.channel_names.end(), ch.name) !=
                          estimate.channel_names.end();
  const int m = estimate.ok() ? static_cast<int>(estimate.modes.size()) : 0;
  const int p_estimate = estimate.ok() ? 2 * m + estimated_channels * (2 * m + 2) : 0;
  const double s2 = g.reference_chi2 / std::max(1, g.residuals - p_estimate);
  // Smooth parameters fit the slow part of the noise: with noise correlated between lines, each
  // takes about s^2 times the noise's long-run variance ratio 1 + 2 sum Re rho_k (rho from the
  // estimate's residuals, the closest to pure noise), not s^2.
  g.noise_correlation_factor = 1.0;
  for (const cd& rho : LineCorrelation(d, reference_residuals)) g.noise_correlation_factor += 2.0 * rho.real();
  g.noise_correlation_factor = std::max(1.0, g.noise_correlation_factor);
  g.noise_floor = std::max(0, p_estimate - problem.num_free()) * s2 * g.noise_correlation_factor;
  g.total = std::max(0.0, excess.sum() - g.noise_floor);
  const double positive = g.map.cwiseMax(0.0).sum();
  if (positive > 0) g.map = g.map.cwiseMax(0.0) / positive;
  else g.map.setZero();
  for (size_t b = 0; b < bands.size(); ++b) bands[b].share = g.map.col(static_cast<Eigen::Index>(b)).sum();
  for (int c = 0; c < C; ++c) g.channel_share.push_back(g.map.row(c).sum());
  g.bands = bands;

  // Modes: matched, missing or extra, with their errors.
  const ModePairing pairing = problem.PairModes(ws);
  std::vector<bool> claimed(static_cast<size_t>(ws.solution.num_poles()), false);
  auto band_share = [&](int measured) {
    for (const auto& b : g.bands)
      if (b.mode == measured) return b.share;
    return 0.0;
  };
  for (size_t i = 0; i < d.modes.size(); ++i) {
    GapMode gm;
    gm.measured = static_cast<int>(i);
    gm.f_measured = d.modes[i].f_hz;
    gm.zeta_measured = d.modes[i].zeta;
    gm.share = band_share(static_cast<int>(i));
    const int j = pairing.model_pole[i];
    const double f = j >= 0 ? NaturalFrequencyHz(problem.ObservedPole(ws, j)) : 0.0;
    if (j < 0 || std::abs(std::log(f / gm.f_measured)) > 0.2) {
      gm.status = "missing";
    } else {
      gm.status = "matched";
      gm.model_pole = j;
      claimed[static_cast<size_t>(j)] = true;
      gm.f_model = f;
      gm.zeta_model = DampingRatio(problem.ObservedPole(ws, j));
      const Eigen::VectorXcd Rm = problem.ModelResidues(ws, j);
      gm.amplitude_error = Rm.norm() / std::max(d.modes[i].residues.norm(), 1e-300) - 1.0;
      gm.mac = pairing.mac[i];
    }
    g.modes.push_back(gm);
  }
  for (int j : ws.solution.modes) {
    if (claimed[static_cast<size_t>(j)] || ws.solution.s[j].imag() <= 0) continue;
    const double f = NaturalFrequencyHz(problem.ObservedPole(ws, j));
    if (f < d.band_lo_hz || f > d.band_hi_hz) continue;
    GapMode gm;
    gm.status = "extra";
    gm.model_pole = j;
    gm.f_model = f;
    gm.zeta_model = DampingRatio(problem.ObservedPole(ws, j));
    g.modes.push_back(gm);
  }
  std::sort(g.modes.begin(), g.modes.end(), [](const GapMode& a, const GapMode& b) {
    return (a.measured >= 0 ? a.f_measured : a.f_model) < (b.measured >= 0 ? b.f_measured : b.f_model);
  });
  return g;
}

Diagnosis Diagnose(const ChainModel& model, const FitData& data, const ModalEstimate& estimate,
                   const DiagnosisOptions& options, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  Diagnosis out;
  out.base = Identify(model, data, options.fit, progress);
  if (!out.base.ok) {
    out.verdict = "unexplained";
    out.sentence = "the model could not be fitted at all, so no effect can be tested";
    return out;
  }
  const ChainModel fitted = out.base.fitted_model;
  const IdentificationProblem p0(fitted, data, ObjectiveWeightsOf(data));
  out.gap = AnalyseGap(p0, p0.StartX(), estimate);
  int heldout_residuals = 0;
  out.heldout_base = HeldOut(fitted, data, &heldout_residuals);
  // Noise scale of the held-out misfit: its mean square per residual.
  const double noise = out.heldout_base / std::max(1, heldout_residuals);

  const EffectHints hints = Hints(out.gap, data);
  std::vector<EffectCandidate> candidates = EnumerateEffects(fitted, hints, options.kinds);
  if (progress) progress->Start("effects", static_cast<int>(candidates.size()));
  std::vector<EffectScore> scores(candidates.size());
  ParallelFor(static_cast<int>(candidates.size()), options.threads, [&](int i) {
    scores[static_cast<size_t>(i)] =
        Score(candidates[static_cast<size_t>(i)], data, estimate, out.gap, out.heldout_base, noise, options);
    if (progress) progress->Step();
  });
  if (progress) progress->Finish();

  // Foundation: mounts are added one at a time to the best single mount while the score rises.
  int best_mount = -1;
  for (size_t i = 0; i < scores.size(); ++i)
    if (scores[i].kind == EffectKind::kFoundation && scores[i].ok &&
        (best_mount < 0 || Better(scores[i], scores[static_cast<size_t>(best_mount)])))
      best_mount = static_cast<int>(i);
  // Only a mount that removes a real part of the gap is worth growing.
  if (best_mount >= 0 && scores[static_cast<size_t>(best_mount)].reduction >= options.min_reduction) {
    EffectScore current = scores[static_cast<size_t>(best_mount)];
    std::string mounts = current.location.substr(7);
    for (int round = 0; round < 2; ++round) {
      std::vector<std::string> options_left;
      for (const char* m : {"tx", "ty", "tz", "rx", "ry", "rz"})
        if (mounts.find(m) == std::string::npos) options_left.push_back(mounts + "+" + m);
      std::vector<EffectScore> trial(options_left.size());
      ParallelFor(static_cast<int>(options_left.size()), options.threads, [&](int i) {
        EffectCandidate c;
        if (MakeEffect(fitted, hints, EffectKind::kFoundation, "mounts " + options_left[static_cast<size_t>(i)], &c))
          trial[static_cast<size_t>(i)] = Score(c, data, estimate, out.gap, out.heldout_base, noise, options);
      });
      int pick = -1;
      for (size_t i = 0; i < trial.size(); ++i)
        if (trial[i].ok && trial[i].score > current.score && (pick < 0 || trial[i].score > trial[static_cast<size_t>(pick)].score))
          pick = static_cast<int>(i);
      if (pick < 0) break;
      current = trial[static_cast<size_t>(pick)];
      mounts = current.location.substr(7);
    }
    scores[static_cast<size_t>(best_mount)] = current;
  }
  std::sort(scores.begin(), scores.end(), Better);
  out.effects = scores;
  ParallelFor(std::min<int>(3, static_cast<int>(out.effects.size())), options.threads,
              [&](int i) { FillSize(fitted, data, options, &out.effects[static_cast<size_t>(i)]); });

  // The best two: the strongest other candidates, added on top of the best one.
  const EffectScore* best = out.effects.empty() ? nullptr : &out.effects.front();
  ChainModel accepted = fitted;
  if (best && best->significant) {
    accepted = best->fitted;
    const IdentificationProblem pb(best->fitted, data, ObjectiveWeightsOf(data));
    const GapBreakdown gap1 = AnalyseGap(pb, pb.StartX(), estimate);
    const double heldout1 = best->heldout;
    std::vector<std::pair<EffectKind, std::string>> seconds;
    for (size_t i = 1; i < out.effects.size() && static_cast<int>(seconds.size()) < options.second_candidates; ++i)
      if (out.effects[i].ok && out.effects[i].heldout_gain > 0 &&
          !(out.effects[i].kind == best->kind && out.effects[i].location == best->location))
        seconds.push_back({out.effects[i].kind, out.effects[i].location});
    std::vector<EffectScore> second(seconds.size());
    const EffectHints hints1 = Hints(gap1, data);
    ParallelFor(static_cast<int>(seconds.size()), options.threads, [&](int i) {
      EffectCandidate c;
      if (!MakeEffect(best->fitted, hints1, seconds[static_cast<size_t>(i)].first, seconds[static_cast<size_t>(i)].second, &c))
        return;
      EffectScore s = Score(c, data, estimate, out.gap, heldout1, noise, options);
      s.gap_before = out.gap.total;
      second[static_cast<size_t>(i)] = s;
    });
    for (auto& s : second)
      if (s.ok && s.significant && (!out.best_two || s.score > out.best_two->score)) out.best_two = s;
    if (out.best_two) FillSize(fitted, data, options, &*out.best_two);
    if (out.best_two) accepted = out.best_two->fitted;
  }
  const IdentificationProblem pa(accepted, data, ObjectiveWeightsOf(data));
  out.gap_after = AnalyseGap(pa, pa.StartX(), estimate);

  // Verdict.
  const double one_parameter = options.significance * noise * 2.0;
  const bool gap_significant =
      out.gap.total > options.gap_fraction * out.gap.reference_chi2 && out.gap.total > one_parameter;
  auto top_band = [](const GapBreakdown& g) {
    const GapBand* top = nullptr;
    for (const auto& b : g.bands)
      if (!top || b.share > top->share) top = &b;
    return top ? fmt::format("{} ({:.0f} % of it)", top->label, 100 * top->share) : std::string("-");
  };
  const EffectScore* header = nullptr;
  for (const auto& e : out.effects)
    if (e.ok && e.significant && e.evidence == "header") header = &e;
  if (best && best->significant && best->evidence != "header" && best->reduction >= 0.5) {
    out.verdict = "effect";
    out.verdict_effect = 0;
    out.sentence = fmt::format(
        "{} ({}) explains the gap: adding it removes {:.0f} % of it and improves the held-out misfit by {:.3g} "
        "(needs {:.3g} to count)",
        EffectName(best->kind), best->location, 100 * best->reduction, best->heldout_gain, best->threshold);
    if (out.best_two)
      out.sentence += fmt::format("; with {} ({}) as well, {:.0f} % of the gap is removed", EffectName(out.best_two->kind),
                                  out.best_two->location, 100 * out.best_two->reduction);
  } else if (header) {
    out.verdict = "effect";
    out.verdict_effect = static_cast<int>(header - out.effects.data());
    out.sentence = fmt::format(
        "{} ({}): the measurement's header declares it, and the data agree (held-out misfit {:+.3g} with it); the FRFs "
        "alone can hardly tell it from joint damping, which absorbs it in a model without it; it removes {:.0f} % of "
        "the gap",
        EffectName(header->kind), header->location, -header->heldout_gain, 100 * header->reduction);
    if (out.best_two && header == best)
      out.sentence += fmt::format("; with {} ({}) as well, {:.0f} % of the gap is removed", EffectName(out.best_two->kind),
                                  out.best_two->location, 100 * out.best_two->reduction);
  } else if (gap_significant || (best && best->significant)) {
    out.verdict = "unexplained";
    out.sentence = fmt::format("a significant gap remains that no candidate explains{}; it lies mostly in {}",
                               best && best->significant
                                   ? fmt::format(" (the best, {} at {}, removes only {:.0f} %)", EffectName(best->kind),
                                                 best->location, 100 * best->reduction)
                                   : "",
                               top_band(out.gap_after));
  } else {
    out.verdict = "none";
    out.sentence = fmt::format(
        "no candidate improves the held-out misfit beyond what noise explains: the model is as good as the data "
        "(gap {:.3g}, {:.1f} % of the modal estimate's misfit)",
        out.gap.total, out.gap.reference_chi2 > 0 ? 100 * out.gap.total / out.gap.reference_chi2 : 0.0);
    if (!estimate.ok())
      out.sentence = "the modal estimate found no mode in the band (" + estimate.message +
                     "), so the gap could not be measured against it and no candidate was scored: the diagnosis is "
                     "empty, not a proof that the model is as good as the data";
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

Diagnosis DiagnoseMeasurement(const ChainModel& model, const FrfData& measured, const FitDataOptions& data_options,
                              const DiagnosisOptions& options, Progress* progress, FitData* data_out,
                              ModalEstimate* estimate_out) {
  Diagnostics diagnostics;
  auto prepared = PrepareFitData(measured, model, data_options, &diagnostics);
  FitData data = ValueOrThrow(std::move(prepared), diagnostics);
  ModalEstimate estimate = EstimateAndAttachModes(measured, &data, progress);
  Diagnosis d = Diagnose(model, data, estimate, options, progress);
  if (data_out) *data_out = std::move(data);
  if (estimate_out) *estimate_out = std::move(estimate);
  return d;
}

}  // namespace identify
