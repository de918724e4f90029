#include "identify/diagnose/diagnose.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <chrono>
#include <cmath>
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

// A matched mode is matched badly below this MAC or beyond this relative residue error: the
// data want something there the model lacks.
constexpr double kPoorMac = 0.9;
constexpr double kPoorAmplitude = 0.3;
// A band holding more than this share of the gap is where a new mode is looked for.
constexpr double kHintBandShare = 0.1;

// Frequencies where the data want modes the model does not give: measured modes it misses or
// matches badly, and the middle of the bands with the largest gap.
EffectHints Hints(const GapBreakdown& gap, const FitData& data) {
  EffectHints h;
  h.band_lo_hz = data.band_lo_hz;
  h.band_hi_hz = data.band_hi_hz;
  h.header_window_decay = data.header_window_decay;
  for (const auto& m : gap.modes)
    if (m.status == ModeMatch::kMissing ||
        (m.status == ModeMatch::kMatched && (m.mac < kPoorMac || std::abs(m.amplitude_error) > kPoorAmplitude)))
      h.frequencies_hz.push_back(m.f_measured);
  std::vector<GapBand> bands = gap.bands;
  std::sort(bands.begin(), bands.end(), [](const GapBand& a, const GapBand& b) { return a.share > b.share; });
  for (size_t i = 0; i < bands.size() && i < 2; ++i)
    if (bands[i].share > kHintBandShare) h.frequencies_hz.push_back(0.5 * (bands[i].f_lo_hz + bands[i].f_hi_hz));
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

EffectScore Score(const EffectCandidate& c, const FitData& data, const ModalEstimate& estimate,
                  const GapBreakdown& gap0, double heldout_base, double noise, const DiagnosisOptions& options) {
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
  s.mounts = c.mounts;
  if (c.evidence != Evidence::kHeader && s.reduction < options.min_reduction) {
    // It cannot count whatever its held-out misfit; the two held-out fits (most of a
    // candidate's cost) are spared.
    s.heldout = s.heldout_gain = std::numeric_limits<double>::quiet_NaN();
    s.score = -std::numeric_limits<double>::infinity();
    return s;
  }
  s.heldout = HeldOut(s.fitted, data, nullptr);
  s.heldout_gain = heldout_base - s.heldout;
  s.score = s.heldout_gain - s.threshold;
  if (c.evidence == Evidence::kHeader) {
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
    if (std::find(s->new_parameters.begin(), s->new_parameters.end(), e.name) != s->new_parameters.end())
      s->size.push_back(e);
}

// Effects the measurement's header declares (and the data do not contradict) first: they are
// facts of the test, and others are looked for on top of them; then the significant effects
// the FRFs show, the best explanation (least information criterion) first; then the rest.
bool Better(const EffectScore& a, const EffectScore& b) {
  if (a.ok != b.ok) return a.ok;
  if (a.significant != b.significant) return a.significant;
  const bool ha = a.evidence == Evidence::kHeader, hb = b.evidence == Evidence::kHeader;
  if (a.significant && ha != hb) return ha;
  if (a.significant && a.information != b.information) return a.information < b.information;
  if (a.score != b.score) return a.score > b.score;
  return a.reduction > b.reduction;  // the ones not scored on held-out lines, by gap removed
}

// What every candidate is scored against: the base fit, its gap and its held-out misfit.
struct Baseline {
  ChainModel fitted;
  GapBreakdown gap;
  double heldout = 0;
  double noise = 0;  // the held-out misfit's mean square per residual: its noise scale
};

Baseline MeasureBaseline(const ChainModel& fitted, const FitData& data, const ModalEstimate& estimate) {
  Baseline b;
  b.fitted = fitted;
  const IdentificationProblem p0(fitted, data, ObjectiveWeightsOf(data));
  b.gap = AnalyseGap(p0, p0.StartX(), estimate);
  int heldout_residuals = 0;
  b.heldout = HeldOut(fitted, data, &heldout_residuals);
  b.noise = b.heldout / std::max(1, heldout_residuals);
  return b;
}

std::vector<EffectScore> ScoreCandidates(const std::vector<EffectCandidate>& candidates, const FitData& data,
                                         const ModalEstimate& estimate, const Baseline& base,
                                         const DiagnosisOptions& options, Progress* progress) {
  if (progress) progress->Start("effects", static_cast<int>(candidates.size()));
  std::vector<EffectScore> scores(candidates.size());
  ParallelFor(static_cast<int>(candidates.size()), options.threads, [&](int i) {
    scores[static_cast<size_t>(i)] =
        Score(candidates[static_cast<size_t>(i)], data, estimate, base.gap, base.heldout, base.noise, options);
    if (progress) progress->Step();
  });
  if (progress) progress->Finish();
  return scores;
}

// Foundation mounts grown one at a time from `current` while the score rises.
EffectScore GrowFoundation(EffectScore current, const Baseline& base, const EffectHints& hints, const FitData& data,
                           const ModalEstimate& estimate, const DiagnosisOptions& options) {
  constexpr int kMountsAdded = 2;  // three mounts at the most: more fit the noise of a few modes
  for (int round = 0; round < kMountsAdded; ++round) {
    std::vector<std::string> grown;
    for (const char* m : {"tx", "ty", "tz", "rx", "ry", "rz"})
      if (current.mounts.find(m) == std::string::npos) grown.push_back(current.mounts + "+" + m);
    std::vector<EffectScore> trial(grown.size());
    ParallelFor(static_cast<int>(grown.size()), options.threads, [&](int i) {
      EffectCandidate c;
      if (MakeFoundation(base.fitted, hints, grown[static_cast<size_t>(i)], &c))
        trial[static_cast<size_t>(i)] = Score(c, data, estimate, base.gap, base.heldout, base.noise, options);
    });
    int pick = -1;
    for (size_t i = 0; i < trial.size(); ++i)
      if (trial[i].ok && trial[i].score > current.score &&
          (pick < 0 || trial[i].score > trial[static_cast<size_t>(pick)].score))
        pick = static_cast<int>(i);
    if (pick < 0) break;
    current = trial[static_cast<size_t>(pick)];
  }
  return current;
}

// The best single foundation mount, if it removes a real part of the gap, grown in place.
void GrowBestFoundation(const Baseline& base, const EffectHints& hints, const FitData& data,
                        const ModalEstimate& estimate, const DiagnosisOptions& options,
                        std::vector<EffectScore>* scores) {
  int best_mount = -1;
  for (size_t i = 0; i < scores->size(); ++i)
    if ((*scores)[i].kind == EffectKind::kFoundation && (*scores)[i].ok &&
        (best_mount < 0 || Better((*scores)[i], (*scores)[static_cast<size_t>(best_mount)])))
      best_mount = static_cast<int>(i);
  if (best_mount < 0) return;
  EffectScore& best = (*scores)[static_cast<size_t>(best_mount)];
  if (best.reduction >= options.min_reduction) best = GrowFoundation(best, base, hints, data, estimate, options);
}

// The strongest other candidates added on top of the best one; the best significant pair.
std::optional<EffectScore> BestSecondEffect(const std::vector<EffectScore>& effects, const Baseline& base,
                                            const FitData& data, const ModalEstimate& estimate,
                                            const DiagnosisOptions& options) {
  const EffectScore& best = effects.front();
  const IdentificationProblem pb(best.fitted, data, ObjectiveWeightsOf(data));
  const EffectHints hints1 = Hints(AnalyseGap(pb, pb.StartX(), estimate), data);
  std::vector<const EffectScore*> seconds;
  for (size_t i = 1; i < effects.size() && static_cast<int>(seconds.size()) < options.second_candidates; ++i)
    if (effects[i].ok && effects[i].heldout_gain > 0 &&
        !(effects[i].kind == best.kind && effects[i].location == best.location))
      seconds.push_back(&effects[i]);
  std::vector<EffectScore> second(seconds.size());
  ParallelFor(static_cast<int>(seconds.size()), options.threads, [&](int i) {
    const EffectScore& e = *seconds[static_cast<size_t>(i)];
    EffectCandidate c;
    const bool made = e.kind == EffectKind::kFoundation ? MakeFoundation(best.fitted, hints1, e.mounts, &c)
                                                        : MakeEffect(best.fitted, hints1, e.kind, e.location, &c);
    if (!made) return;
    EffectScore s = Score(c, data, estimate, base.gap, best.heldout, base.noise, options);
    s.gap_before = base.gap.total;
    second[static_cast<size_t>(i)] = s;
  });
  std::optional<EffectScore> pair;
  for (auto& s : second)
    if (s.ok && s.significant && (!pair || s.score > pair->score)) pair = s;
  if (pair) FillSize(base.fitted, data, options, &*pair);
  return pair;
}

// The verdict and the effect it names: an effect the FRFs show that removes at least half the
// gap; else one the header declares; else whether the gap is significant at all.
void Judge(const Baseline& base, const DiagnosisOptions& options, Diagnosis* out) {
  constexpr double kExplainsGap = 0.5;  // share of the gap an effect must remove to explain it
  const EffectScore* best = out->effects.empty() ? nullptr : &out->effects.front();
  const double one_parameter = options.significance * base.noise * 2.0;
  const bool gap_significant =
      out->gap.total > options.gap_fraction * out->gap.reference_chi2 && out->gap.total > one_parameter;
  const EffectScore* header = nullptr;
  for (const auto& e : out->effects)
    if (e.ok && e.significant && e.evidence == Evidence::kHeader) header = &e;
  if (best && best->significant && best->evidence != Evidence::kHeader && best->reduction >= kExplainsGap) {
    out->verdict = Verdict::kEffect;
    out->verdict_effect = 0;
  } else if (header) {
    out->verdict = Verdict::kEffect;
    out->verdict_effect = static_cast<int>(header - out->effects.data());
  } else if (gap_significant || (best && best->significant)) {
    out->verdict = Verdict::kUnexplained;
  } else {
    out->verdict = Verdict::kNone;
  }
}

}  // namespace

const char* ToString(Verdict v) {
  switch (v) {
    case Verdict::kEffect: return "effect";
    case Verdict::kNone: return "none";
    case Verdict::kUnexplained: return "unexplained";
  }
  return "?";
}

Diagnosis Diagnose(const ChainModel& model, const FitData& data, const ModalEstimate& estimate,
                   const DiagnosisOptions& options, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  Diagnosis out;
  if (!estimate.ok()) out.estimate_failure = estimate.message.empty() ? ToString(estimate.status) : estimate.message;
  out.base = Identify(model, data, options.fit, progress);
  if (!out.base.ok()) {
    out.verdict = Verdict::kUnexplained;
    return out;
  }
  const Baseline base = MeasureBaseline(out.base.fitted_model, data, estimate);
  out.gap = base.gap;
  out.heldout_base = base.heldout;
  const EffectHints hints = Hints(out.gap, data);
  std::vector<EffectScore> scores =
      ScoreCandidates(EnumerateEffects(base.fitted, hints, options.kinds), data, estimate, base, options, progress);
  GrowBestFoundation(base, hints, data, estimate, options, &scores);
  std::sort(scores.begin(), scores.end(), Better);
  out.effects = std::move(scores);
  ParallelFor(std::min<int>(3, static_cast<int>(out.effects.size())), options.threads,
              [&](int i) { FillSize(base.fitted, data, options, &out.effects[static_cast<size_t>(i)]); });

  ChainModel accepted = base.fitted;
  if (!out.effects.empty() && out.effects.front().significant) {
    accepted = out.effects.front().fitted;
    out.best_two = BestSecondEffect(out.effects, base, data, estimate, options);
    if (out.best_two) accepted = out.best_two->fitted;
  }
  const IdentificationProblem pa(accepted, data, ObjectiveWeightsOf(data));
  out.gap_after = AnalyseGap(pa, pa.StartX(), estimate);
  Judge(base, options, &out);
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
