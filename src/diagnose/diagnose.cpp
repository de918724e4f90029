#include "identify/diagnose/diagnose.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <numeric>
#include <optional>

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

// The standardised receptance residuals of a problem at x into *r; false where the model cannot be
// evaluated there.
bool ReceptanceResidualsAt(const IdentificationProblem& p, const Eigen::VectorXd& x, Eigen::VectorXd* r) {
  FitWorkspace ws = p.MakeWorkspace();
  if (!p.Evaluate(x, &ws)) return false;
  r->resize(p.num_receptance_residuals());
  p.ReceptanceResiduals(ws, r->data(), nullptr);
  return true;
}

// Standardised receptance misfit of a problem at x (sum of squares), or +inf.
double ReceptanceChi2(const IdentificationProblem& p, const Eigen::VectorXd& x) {
  Eigen::VectorXd r;
  return ReceptanceResidualsAt(p, x, &r) ? r.squaredNorm() : std::numeric_limits<double>::infinity();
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
  double total = 0;
  int n = 0;
  for (int k = 0; k < 2; ++k) {
    const FitData& fit = k == 0 ? A : B;
    const FitData& other = k == 0 ? B : A;
    const IdentificationProblem pf(model, fit, kReceptanceOnly), po(model, other, kReceptanceOnly);
    const internal::LocalResult r = internal::LevenbergMarquardt(pf, pf.StartX(), true, 20);
    total += ReceptanceChi2(po, std::isfinite(r.cost) ? r.x : pf.StartX());
    n += po.num_receptance_residuals();
  }
  if (residuals) *residuals = n;
  return total;
}

// `model` fitted to the receptance alone (no measured modes), by Levenberg-Marquardt from its
// values; `model` itself where the fit fails.
ChainModel ReceptanceOptimum(const ChainModel& model, const FitData& data) {
  constexpr int kIterations = 30;
  const IdentificationProblem p(model, data, kReceptanceOnly);
  const internal::LocalResult r = internal::LevenbergMarquardt(p, p.StartX(), true, kIterations);
  if (!std::isfinite(r.cost)) return model;
  return WithParameterValues(model, p.parameters(), p.Values(r.x));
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
  bool other_optimum = false;  // started from the base fit's other optimum
};

using NamedValues = std::vector<std::pair<std::string, double>>;

// The start points of a candidate's refit: the current fit (or, with `base`, the machine's
// parameters at those values instead) with each start set of its new parameters (without start
// sets, that alone).
std::vector<Eigen::VectorXd> StartPoints(const EffectCandidate& c, const IdentificationProblem& p,
                                         const NamedValues* base) {
  const std::vector<NamedValues> sets = c.start_sets.empty() ? std::vector<NamedValues>(1) : c.start_sets;
  std::vector<Eigen::VectorXd> starts;
  for (const NamedValues& set : sets) {
    Eigen::VectorXd v = StartValues(p.parameters());
    for (const NamedValues* values : {base, &set})
      for (const auto& [name, value] : values ? *values : NamedValues{})
        if (const int i = FindParameter(p.parameters(), name); i >= 0) v[i] = value;
    starts.push_back(p.XOf(v).cwiseMax(p.LowerX()).cwiseMin(p.UpperX()));
  }
  return starts;
}

// A first look at a candidate: some Levenberg-Marquardt iterations from each start set, on every
// third line (1.9 Hz apart on the reference test: two to three lines across the half-power band
// of a mode with zeta = 0.03-0.08 at 40 Hz, and the measured modes enter its objective as well),
// enough to tell which start leads where. Too few mislead: a missing mass that ends light
// and far off at a bound can then still look better than the start that ends near the truth (a
// heavier saddle needs about 20 iterations to be found). Its ends, best first; the best cost (of
// the look's own lines) ranks the candidates worth a full refit.
struct Look {
  std::vector<Refit> ends;
  double cost() const { return ends.empty() ? std::numeric_limits<double>::infinity() : ends.front().cost; }
};
constexpr int kLookStride = 3;
constexpr int kLookIterations = 20;

FitData LookLines(const FitData& data) {
  std::vector<int> lines;
  for (int l = 0; l < data.num_lines(); l += kLookStride) lines.push_back(l);
  return SelectLines(data, lines, true);
}

// One start of a look: its end, if the model can be evaluated there.
std::optional<Refit> LookFrom(const IdentificationProblem& thinned, const Eigen::VectorXd& x0, bool other_optimum) {
  const internal::LocalResult r = internal::LevenbergMarquardt(thinned, x0, true, kLookIterations);
  if (!std::isfinite(r.cost)) return std::nullopt;
  return Refit{r.x, r.cost, other_optimum};
}

void SortEnds(Look* look) {
  std::sort(look->ends.begin(), look->ends.end(), [](const Refit& a, const Refit& b) { return a.cost < b.cost; });
}

// The looks of many candidates, every start of each a piece of work of its own: a candidate's
// starts (1 to 12) then spread over the cores, where a round of few candidates would otherwise
// wait on the one with the most. `from[i]`, where given and not null, is where candidate i is
// looked at from instead of the model it is added to (the base fit's other optimum). The progress
// counts each start, then `steps_after` more.
std::vector<Look> LookAtAll(const std::vector<EffectCandidate>& candidates, const FitData& data, int threads,
                            int steps_after, Progress* progress, const std::vector<const NamedValues*>& from = {}) {
  const FitData thinned = LookLines(data);
  std::vector<std::unique_ptr<const IdentificationProblem>> problems(candidates.size());
  std::vector<std::pair<size_t, Eigen::VectorXd>> starts;  // (candidate, start point)
  for (size_t i = 0; i < candidates.size(); ++i) {
    if (!from.empty() && from[i] == nullptr) continue;  // not looked at: no problem built
    problems[i] =
        std::make_unique<const IdentificationProblem>(candidates[i].model, thinned, ObjectiveWeightsOf(thinned));
    for (Eigen::VectorXd& x0 : StartPoints(candidates[i], *problems[i], from.empty() ? nullptr : from[i]))
      starts.emplace_back(i, std::move(x0));
  }
  if (progress) progress->Start("effects", static_cast<int>(starts.size()) + steps_after);
  std::vector<std::optional<Refit>> ends(starts.size());
  ParallelFor(static_cast<int>(starts.size()), threads, [&](int k) {
    const auto& [i, x0] = starts[static_cast<size_t>(k)];
    ends[static_cast<size_t>(k)] = LookFrom(*problems[i], x0, !from.empty());
    if (progress) progress->Step();
  });
  std::vector<Look> looks(candidates.size());
  for (size_t k = 0; k < starts.size(); ++k)
    if (ends[k]) looks[starts[k].first].ends.push_back(std::move(*ends[k]));
  for (Look& look : looks) SortEnds(&look);
  return looks;
}

// Refits a candidate from its look: the best end finished on every line, Levenberg-Marquardt on
// the whole objective.
Refit RefitCandidate(const EffectCandidate& c, const FitData& data, const Look& look) {
  if (look.ends.empty()) return {};
  const IdentificationProblem p(c.model, data, ObjectiveWeightsOf(data));
  const internal::LocalResult r = internal::LevenbergMarquardt(p, look.ends.front().x, true, 50);
  return {r.x, r.cost, look.ends.front().other_optimum};
}

// The share of the gap `before` that a model leaving `after` removes. A model that leaves no gap
// removes all of it, also of a gap that was 0: the modal estimate may fit no better than the base
// model (a weak mode it missed, residues it biased), and an effect then shows against the model,
// on held-out lines, where the reference shows none. Without this a gap of 0 stopped every
// candidate before its held-out test, while a gap of 1 let all of them through.
double Reduction(double before, double after) {
  if (before > 0) return (before - after) / before;
  return after <= 0 ? 1.0 : 0.0;
}

// A candidate at x (of its model's parameters): its place, the gap it leaves and what it would
// need on held-out lines; not yet scored on them.
EffectScore Placed(const EffectCandidate& c, const FitData& data, const Eigen::VectorXd& x,
                   const ModalEstimate& estimate, const GapBreakdown& gap0, double noise,
                   const DiagnosisOptions& options) {
  EffectScore s;
  s.kind = c.kind;
  s.location = c.location;
  s.extra_parameters = c.extra_parameters;
  s.gap_before = gap0.total;
  const IdentificationProblem p(c.model, data, ObjectiveWeightsOf(data));
  s.ok = true;
  s.x = x;
  s.fitted = WithParameterValues(c.model, p.parameters(), p.Values(x));
  s.new_parameters = c.new_parameters;
  const GapBreakdown after = AnalyseGap(p, x, estimate);
  s.gap_after = after.total;
  s.reduction = Reduction(gap0.total, s.gap_after);
  s.threshold = options.significance * noise * (1.0 + std::max(0, c.extra_parameters));
  // The misfit beyond the modal estimate's, not cut at zero as the gap is: candidates that all
  // fit as well as the estimate still rank by how well they fit.
  const double beyond = after.model_chi2 - after.reference_chi2 - after.noise_floor;
  s.information = beyond + std::log(std::max(2, gap0.residuals)) * noise * std::max(0, c.extra_parameters);
  s.evidence = c.evidence;
  s.mounts = c.mounts;
  s.heldout = s.heldout_gain = std::numeric_limits<double>::quiet_NaN();
  s.score = -std::numeric_limits<double>::infinity();
  return s;
}

// A candidate left at its look's best end: ranked by the gap it leaves there, never significant.
EffectScore Glanced(const EffectCandidate& c, const FitData& data, const Look& look, const ModalEstimate& estimate,
                    const GapBreakdown& gap0, double noise, const DiagnosisOptions& options) {
  if (look.ends.empty()) {
    EffectScore s;
    s.kind = c.kind, s.location = c.location, s.extra_parameters = c.extra_parameters, s.mounts = c.mounts;
    return s;
  }
  EffectScore s = Placed(c, data, look.ends.front().x, estimate, gap0, noise, options);
  s.refitted = false;
  return s;
}

// `on` (the model a candidate is added to) at the candidate's fitted values of the parameters they
// share: the effect taken out, the machine left where the candidate's fit has moved it.
ChainModel WithoutTheEffect(const ChainModel& on, const ChainModel& fitted) {
  const std::vector<ParameterInfo> shared = ListParameters(on), all = ListParameters(fitted);
  return WithParameterValues(on, shared, ValuesByName(all, StartValues(all), shared));
}

// A candidate refitted in full from its look's best end and scored on held-out lines.
EffectScore Score(const EffectCandidate& c, const ChainModel& on, const FitData& data, const Look& look,
                  const ModalEstimate& estimate, const GapBreakdown& gap0, double heldout_base, double noise,
                  const DiagnosisOptions& options) {
  const Refit r = RefitCandidate(c, data, look);
  if (!std::isfinite(r.cost)) return Glanced(c, data, Look{}, estimate, gap0, noise, options);
  EffectScore s = Placed(c, data, r.x, estimate, gap0, noise, options);
  s.from_other_optimum = r.other_optimum;
  // Below the least reduction it cannot count whatever its held-out misfit; the two held-out
  // fits (most of a candidate's cost) are spared.
  if (c.evidence != Evidence::kHeader && s.reduction < options.min_reduction) return s;
  s.heldout = HeldOut(s.fitted, data, nullptr);
  s.heldout_gain = heldout_base - s.heldout;
  // A gain the model without the effect also makes, from where the candidate's fit has moved the
  // machine, is not the effect's: the base fit weighs the measured modes too, and where they pull
  // it off the receptance's own optimum (channels set aside, a biased modal estimate), any one
  // more parameter lets it reach that optimum, and every kind of candidate then earns about the
  // same on held-out lines. Checked where it would count.
  if (c.evidence != Evidence::kHeader && s.heldout_gain > s.threshold)  // its reduction counts (above)
    s.heldout_gain = std::min(heldout_base, HeldOut(WithoutTheEffect(on, s.fitted), data, nullptr)) - s.heldout;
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
// fitted model without it). `base` is fitted to the data, which hold the effect: from there,
// Levenberg-Marquardt reaches the best fit of the effect's receptance, and the multistart fit (for
// a model far from it, at its nominal values) is spared; it took more than half of a diagnosis
// that adds three effects.
void FillSize(const ChainModel& base, const FitData& data, const DiagnosisOptions& options, EffectScore* s) {
  s->identifiable_size = IdentifiableDifference(base, s->fitted, 0, options.threads);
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
  int heldout_residuals = 0;
  double noise = 0;           // the held-out misfit's mean square per residual: its noise scale
  NamedValues other_optimum;  // the machine's parameters at the base fit's other optimum (if any)
};

// The base fit's other optimum (model: the model it was fitted from), the machine's parameters
// only (the blows' tilts stay those of the best).
NamedValues OtherOptimum(const FitResult& fit, const ChainModel& model) {
  NamedValues out;
  if (!fit.alternative) return out;
  const std::vector<ParameterInfo> params = ListParameters(model);
  for (size_t i = 0; i < params.size() && i < static_cast<size_t>(fit.alternative->second.size()); ++i)
    if (params[i].kind != ParameterKind::kBlowAngle)
      out.emplace_back(params[i].name, fit.alternative->second[static_cast<Eigen::Index>(i)]);
  return out;
}

Baseline MeasureBaseline(const FitResult& fit, const ChainModel& model, const FitData& data,
                         const ModalEstimate& estimate) {
  const ChainModel& fitted = fit.fitted_model;
  Baseline b;
  b.fitted = fitted;
  b.other_optimum = OtherOptimum(fit, model);
  const IdentificationProblem p0(fitted, data, ObjectiveWeightsOf(data));
  b.gap = AnalyseGap(p0, p0.StartX(), estimate);
  // Judged on held-out lines from its receptance's own optimum as well: the base fit weighs the
  // measured modes too, and where they pull it off that optimum, a few Levenberg-Marquardt steps on
  // each fold may not reach it, and any candidate that lets the fit reach it earns the difference
  // (eval17's trial 118, no effect: 1.55 times the margin for a foundation's rocking in series with
  // the gantry's rotation, 0.04 % of the receptance, which WithoutTheEffect did not catch: the
  // gantry left as stiff as it is beside the spring).
  b.heldout =
      std::min(HeldOut(fitted, data, &b.heldout_residuals), HeldOut(ReceptanceOptimum(fitted, data), data, nullptr));
  b.noise = b.heldout / std::max(1, b.heldout_residuals);
  return b;
}

// Which candidates are refitted in full: those whose looks end lowest (and, in the first round,
// the lowest of each kind, so that every kind is judged by its best place); and which of them
// from the base fit's other optimum as well (the lowest few, where the base fit had one).
struct Survival {
  int lowest = 6;
  bool best_of_each_kind = true;
  const NamedValues* other_optimum = nullptr;
  int from_other_optimum = 3;
};

// For each candidate: its rank among the survivors by its look's cost, -1 if not one.
std::vector<int> Survivors(const std::vector<EffectCandidate>& candidates, const std::vector<Look>& looks,
                           const Survival& survival) {
  std::vector<int> order(candidates.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return looks[static_cast<size_t>(a)].cost() < looks[static_cast<size_t>(b)].cost();
  });
  std::vector<int> keep(candidates.size(), -1);
  std::vector<bool> kind_seen(kNumEffectKinds, false);
  for (size_t rank = 0; rank < order.size(); ++rank) {
    const auto i = static_cast<size_t>(order[rank]);
    if (looks[i].ends.empty()) continue;
    const auto kind = static_cast<size_t>(candidates[i].kind);
    // A declared effect is a fact of the test: always judged in full.
    if (static_cast<int>(rank) < survival.lowest || (survival.best_of_each_kind && !kind_seen[kind]) ||
        candidates[i].evidence == Evidence::kHeader)
      keep[i] = static_cast<int>(rank);
    kind_seen[kind] = true;
  }
  return keep;
}

// Every candidate looked at, the survivors refitted and scored against `heldout` (the held-out
// misfit of the model they are added to), the others left at their looks.
std::vector<EffectScore> ScoreCandidates(const std::vector<EffectCandidate>& candidates, const ChainModel& on,
                                         const FitData& data, const ModalEstimate& estimate, const GapBreakdown& gap0,
                                         double heldout, double noise, const Survival& survival,
                                         const DiagnosisOptions& options, Progress* progress) {
  const int n = static_cast<int>(candidates.size());
  std::vector<Look> looks = LookAtAll(candidates, data, options.threads, n, progress);
  const std::vector<int> rank = Survivors(candidates, looks, survival);
  // The lowest survivors looked at from the base fit's other optimum too, where it had one, and
  // refitted from the better end: an effect the best optimum has taken up in the wrong parameters
  // may be clear from the other.
  if (survival.other_optimum && !survival.other_optimum->empty()) {
    std::vector<const NamedValues*> from(candidates.size(), nullptr);
    for (size_t k = 0; k < candidates.size(); ++k)
      if (rank[k] >= 0 && rank[k] < survival.from_other_optimum) from[k] = survival.other_optimum;
    std::vector<Look> other = LookAtAll(candidates, data, options.threads, 0, nullptr, from);
    for (size_t k = 0; k < candidates.size(); ++k) {
      looks[k].ends.insert(looks[k].ends.end(), other[k].ends.begin(), other[k].ends.end());
      SortEnds(&looks[k]);
    }
  }
  // The survivors first, lowest first (their refits and held-out fits are most of the work, and
  // the cores would otherwise wait on one started last), then the glances.
  std::vector<int> order(candidates.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const int ra = rank[static_cast<size_t>(a)], rb = rank[static_cast<size_t>(b)];
    return (ra >= 0) != (rb >= 0) ? ra >= 0 : ra < rb;
  });
  std::vector<EffectScore> scores(candidates.size());
  ParallelFor(n, options.threads, [&](int i) {
    const auto k = static_cast<size_t>(order[static_cast<size_t>(i)]);
    scores[k] = rank[k] >= 0 ? Score(candidates[k], on, data, looks[k], estimate, gap0, heldout, noise, options)
                             : Glanced(candidates[k], data, looks[k], estimate, gap0, noise, options);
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
    for (const char* m : {"tx", "ty", "tz", "rx", "ry", "rz", "rock_x", "rock_y"})
      if (current.mounts.find(m) == std::string::npos) grown.push_back(current.mounts + "+" + m);
    std::vector<EffectCandidate> made;
    for (const std::string& mounts : grown)
      if (EffectCandidate c; MakeFoundation(base.fitted, hints, mounts, &c)) made.push_back(std::move(c));
    const std::vector<EffectScore> trial = ScoreCandidates(made, base.fitted, data, estimate, base.gap, base.heldout,
                                                           base.noise, Survival{2, false}, options, nullptr);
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

// The held-out gain one parameter must earn at this noise scale.
double OneParameterMargin(double noise, const DiagnosisOptions& options) { return options.significance * noise * 2.0; }

// Whether a gap (the model's misfit beyond the modal estimate's) is significant: above gap_fraction
// of the reference misfit and above the held-out margin one parameter must earn.
bool GapSignificant(double gap, double reference_chi2, double noise, const DiagnosisOptions& options) {
  return gap > options.gap_fraction * reference_chi2 && gap > OneParameterMargin(noise, options);
}

// The values of candidate c's new parameters where e (a score of the same kind and place) ended.
NamedValues NewParameterValues(const EffectScore& e, const EffectCandidate& c) {
  const std::vector<ParameterInfo> at = ListParameters(e.fitted);
  const Eigen::VectorXd v = StartValues(at);
  NamedValues set;
  for (const std::string& name : c.new_parameters)
    if (const int i = FindParameter(at, name); i >= 0) set.emplace_back(name, v[i]);
  return set;
}

// The next effect on top of `current` (the last one added): the candidates of the kinds not yet
// added looked at again on the model with the effects so far, the lowest looks refitted and scored
// against its held-out misfit. The best significant one, if any.
std::optional<EffectScore> NextEffect(const std::vector<EffectScore>& candidates, const std::vector<EffectScore>& added,
                                      const Baseline& base, const FitData& data, const ModalEstimate& estimate,
                                      const DiagnosisOptions& options) {
  const EffectScore& current = added.back();
  const IdentificationProblem pc(current.fitted, data, ObjectiveWeightsOf(data));
  const GapBreakdown gap = AnalyseGap(pc, pc.StartX(), estimate);
  const EffectHints hints = Hints(gap, data);
  // Judged as the first effect is against the base: against the model it is added to, its gap (of
  // which it must remove min_reduction) and its held-out misfit per residual (the base's, less what
  // the effects so far have taken up). Against the base's, a second effect had to earn on held-out
  // lines what the first had: the larger effect's misfit hid the smaller one.
  const double noise = current.heldout / std::max(1, base.heldout_residuals);
  // Searched also where no gap to the modal estimate is left, as the first effect is (Reduction):
  // the estimate may fit no better than the model with the effects so far (its residues biased by
  // the effect it does not know either), and the next effect then shows on held-out lines alone.
  // A gap below one parameter's margin after the first effect stopped the search, and a hysteretic
  // damping or a sensor's tilt under a tool mode, a tilt under a foundation (eval16's trials 159
  // and 279, eval15's 249) went unnamed; searched, they were significant, and none of 30 single
  // effects gained a second.
  auto taken = [&](EffectKind k) {
    return std::any_of(added.begin(), added.end(), [&](const EffectScore& e) { return e.kind == k; });
  };
  // Each kind's first (candidates are best first) looked at from all its start sets, as in the
  // first round; every other place of a kind not yet added from where its first look ended: the
  // effects added so far may have hidden it there (a coupling under a tool mode removed 0.1 % of
  // the base gap, the 60th of 69), and one start from there is a tenth of a full look.
  std::vector<const EffectScore*> firsts, others;
  for (const EffectScore& e : candidates) {
    if (!e.ok || taken(e.kind)) continue;
    const bool first =
        std::none_of(firsts.begin(), firsts.end(), [&](const EffectScore* t) { return t->kind == e.kind; });
    if (!first)
      others.push_back(&e);
    else if (static_cast<int>(firsts.size()) < options.second_candidates)
      firsts.push_back(&e);
  }
  std::vector<EffectCandidate> made;
  auto make = [&](const EffectScore& e, bool from_its_look) {
    EffectCandidate c;
    if (!(e.kind == EffectKind::kFoundation ? MakeFoundation(current.fitted, hints, e.mounts, &c)
                                            : MakeEffect(current.fitted, hints, e.kind, e.location, &c)))
      return;
    if (from_its_look) c.start_sets = {NewParameterValues(e, c)};
    made.push_back(std::move(c));
  };
  for (const EffectScore* e : firsts) make(*e, false);
  for (const EffectScore* e : others) make(*e, true);
  std::vector<EffectScore> next = ScoreCandidates(made, current.fitted, data, estimate, gap, current.heldout, noise,
                                                  Survival{3, false}, options, nullptr);
  for (EffectScore& s : next) {  // reductions are of the base gap, as the first effect's
    s.gap_before = base.gap.total;
    s.reduction = Reduction(base.gap.total, s.gap_after);
  }
  std::optional<EffectScore> best;
  for (auto& s : next)
    if (s.ok && s.significant && (!best || s.score > best->score)) best = s;
  if (best) FillSize(current.fitted, data, options, &*best);
  return best;
}

// The effects added one after the other while one more is significant on top of the others.
std::vector<EffectScore> AddEffects(const std::vector<EffectScore>& candidates, const Baseline& base,
                                    const FitData& data, const ModalEstimate& estimate,
                                    const DiagnosisOptions& options) {
  std::vector<EffectScore> added;
  if (candidates.empty() || !candidates.front().significant) return added;
  added.push_back(candidates.front());
  added.back().share = added.back().reduction;
  while (static_cast<int>(added.size()) < options.max_effects) {
    std::optional<EffectScore> next = NextEffect(candidates, added, base, data, estimate, options);
    if (!next) break;
    next->share = next->reduction - added.back().reduction;  // reductions are of the base gap
    added.push_back(std::move(*next));
  }
  return added;
}

// The standardised receptance residuals of a fitted model on the data: two models' residuals
// differ by their predictions' difference over the noise.
Eigen::VectorXd Residuals(const ChainModel& fitted, const FitData& data) {
  const IdentificationProblem p(fitted, data, ObjectiveWeightsOf(data));
  Eigen::VectorXd r;
  if (!ReceptanceResidualsAt(p, p.StartX(), &r)) r = Eigen::VectorXd::Zero(p.num_receptance_residuals());
  return r;
}

// Each added effect's other names: the same model under another name (SamePhysicsNames), and the
// significant candidates of another kind or place whose fitted model predicts the measured
// receptance as the effect's does, to within the margin one parameter must earn on held-out lines
// (the data cannot tell them apart).
void NameEquivalents(const std::vector<EffectScore>& candidates, const Baseline& base, const FitData& data,
                     const DiagnosisOptions& options, std::vector<EffectScore>* added) {
  const double margin = OneParameterMargin(base.noise, options);
  for (EffectScore& e : *added) {
    e.equivalent = SamePhysicsNames(e.kind, e.mounts, e.fitted);
    const Eigen::VectorXd re = Residuals(e.fitted, data);
    for (const EffectScore& c : candidates) {
      if (!c.ok || !c.significant || (c.kind == e.kind && c.location == e.location)) continue;
      if (std::any_of(added->begin(), added->end(),
                      [&](const EffectScore& a) { return a.kind == c.kind && a.location == c.location; }))
        continue;
      const Eigen::VectorXd rc = Residuals(c.fitted, data);
      if (rc.size() == re.size() && (rc - re).squaredNorm() < margin)
        e.indistinguishable.push_back(fmt::format("{} ({})", EffectName(c.kind), c.location));
    }
  }
}

// How far the base fit moves when the disturbed lines are fitted too: Levenberg-Marquardt on the
// whole data from the fit without them; the largest parameter shift over its 95 % half-interval.
double FitShift(const FitResult& base, const FitData& whole) {
  constexpr int kIterations = 30;
  const IdentificationProblem p(base.fitted_model, whole, ObjectiveWeightsOf(whole));
  const internal::LocalResult r = internal::LevenbergMarquardt(p, p.StartX(), true, kIterations);
  if (!std::isfinite(r.cost)) return std::numeric_limits<double>::infinity();
  const Eigen::VectorXd moved = p.Values(r.x);
  double shift = 0;
  for (const ParameterEstimate& e : base.parameters) {
    const int i = FindParameter(p.parameters(), e.name);
    if (i < 0 || !e.identifiable || e.at_bound || !(e.ci95_hi > e.ci95_lo) || !(e.value > 0 || !e.log_scale)) continue;
    const double half = e.log_scale ? 0.5 * std::log(e.ci95_hi / e.ci95_lo) : 0.5 * (e.ci95_hi - e.ci95_lo);
    const double d = e.log_scale ? std::log(moved[i] / e.value) : moved[i] - e.value;
    if (half > 0 && std::isfinite(d)) shift = std::max(shift, std::abs(d) / half);
  }
  return shift;
}

// The data the structural diagnosis works on: without the spoilt channels and the disturbed lines,
// and without measured modes that sit in them (the modal estimate may have taken a line for a mode).
FitData Undisturbed(const FitData& measured, const std::vector<Disturbance>& disturbances) {
  const FitData data = WithoutChannels(measured, SpoiltChannels(disturbances));
  FitData clean = SelectLines(data, UndisturbedLines(data, disturbances), true);
  std::erase_if(clean.modes, [&](const MeasuredMode& m) {
    return std::any_of(disturbances.begin(), disturbances.end(), [&](const Disturbance& d) {
      return std::any_of(d.bands_hz.begin(), d.bands_hz.end(),
                         [&](const auto& band) { return m.f_hz >= band.first && m.f_hz <= band.second; });
    });
  });
  clean.notes.push_back(fmt::format("{} lines and {} channels set aside as disturbed",
                                    data.num_lines() - clean.num_lines(),
                                    measured.num_channels() - data.num_channels()));
  return clean;
}

// The verdict and the effect it names: an effect the FRFs show that removes, with the effects added
// after it, at least half the gap; else one the header declares; else whether the gap is
// significant at all (unless a mode is not linear in the force); else whether the test was disturbed.
void Judge(const Baseline& base, const DiagnosisOptions& options, Diagnosis* out) {
  constexpr double kExplainsGap = 0.5;  // share of the gap an effect must remove to explain it
  const EffectScore* best = out->candidates.empty() ? nullptr : &out->candidates.front();
  const bool gap_significant = GapSignificant(out->gap.total, out->gap.reference_chi2, base.noise, options);
  const EffectScore* header = nullptr;
  for (const auto& e : out->candidates)
    if (e.ok && e.significant && e.evidence == Evidence::kHeader) header = &e;
  const double explained = out->added.empty() ? 0.0 : out->added.back().reduction;  // by all added effects
  // A mode not linear in the force: its blows' mean is what the linear fit misses, where no
  // structural effect explains the gap (a linear model's own broadening of it is no effect).
  const bool nonlinear = AnyAmplitudeDependence(out->disturbances);
  if (best && best->significant && best->evidence != Evidence::kHeader && explained >= kExplainsGap) {
    out->verdict = Verdict::kEffect;
    out->verdict_effect = 0;
  } else if (header) {
    out->verdict = Verdict::kEffect;
    out->verdict_effect = static_cast<int>(header - out->candidates.data());
  } else if ((gap_significant || (best && best->significant)) && !nonlinear) {
    out->verdict = Verdict::kUnexplained;
  } else {
    out->verdict = out->disturbances.empty() ? Verdict::kNone : Verdict::kDisturbance;
  }
}

}  // namespace

const char* ToString(Verdict v) {
  switch (v) {
    case Verdict::kEffect: return "effect";
    case Verdict::kNone: return "none";
    case Verdict::kUnexplained: return "unexplained";
    case Verdict::kDisturbance: return "disturbance";
  }
  return "?";
}

Diagnosis Diagnose(const ChainModel& model, const FitData& measured, const ModalEstimate& estimate,
                   std::vector<Disturbance> disturbances, const DiagnosisOptions& options, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  Diagnosis out;
  if (!estimate.ok()) out.estimate_failure = estimate.message.empty() ? ToString(estimate.status) : estimate.message;
  out.disturbances = std::move(disturbances);
  const FitData data = out.disturbances.empty() ? measured : Undisturbed(measured, out.disturbances);
  out.base = Identify(model, data, options.fit, progress);
  if (!out.base.ok()) {
    out.verdict = Verdict::kUnexplained;
    return out;
  }
  if (!out.disturbances.empty()) out.disturbance_fit_shift = FitShift(out.base, measured);
  const Baseline base = MeasureBaseline(out.base, model, data, estimate);
  out.gap = base.gap;
  out.heldout_base = base.heldout;
  const EffectHints hints = Hints(out.gap, data);
  std::vector<EffectScore> scores =
      ScoreCandidates(EnumerateEffects(base.fitted, hints, options.kinds), base.fitted, data, estimate, base.gap,
                      base.heldout, base.noise, Survival{6, true, &base.other_optimum}, options, progress);
  GrowBestFoundation(base, hints, data, estimate, options, &scores);
  std::sort(scores.begin(), scores.end(), Better);
  out.candidates = std::move(scores);
  if (!out.candidates.empty()) FillSize(base.fitted, data, options, &out.candidates.front());
  out.added = AddEffects(out.candidates, base, data, estimate, options);
  NameEquivalents(out.candidates, base, data, options, &out.added);
  const ChainModel& accepted = out.added.empty() ? base.fitted : out.added.back().fitted;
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
  ModalEstimate estimate = EstimateAndAttachModes(measured, &data, progress, options.threads);
  // Every line of the file, for the disturbance search (a clipped sensor's record needs the low
  // lines the fit's band leaves to noise).
  FitDataOptions whole_options = data_options;
  whole_options.band_lo_hz = measured.freq_hz.size() > 0 ? measured.freq_hz[0] : 0.0;
  const std::optional<FitData> record = PrepareFitData(measured, model, whole_options, &diagnostics);
  const FitData* whole = record ? &*record : nullptr;
  std::vector<Disturbance> disturbances = FindDisturbances(data, options.disturbance, whole);
  // A clipped sensor's channels are not linear in the force: the modes are estimated again without
  // them, else their distorted peaks move the measured modes the fit pairs with (and the reference
  // the gap is measured from), and the base fit's misfit then reads as a structural effect. The
  // search is made again with those modes (their neighbourhoods are not searched for lines).
  FrfData linear = measured;  // what the modes are estimated from
  if (const std::vector<std::string> spoilt = SpoiltChannels(disturbances); !spoilt.empty()) {
    std::erase_if(linear.channels, [&](const FrfChannel& c) { return std::ranges::count(spoilt, c.name) > 0; });
    data.modes.clear();
    estimate = EstimateAndAttachModes(linear, &data, progress, options.threads);
    disturbances = FindDisturbances(data, options.disturbance, whole);
  }
  // A rebound the force window cut off ripples every FRF of its blow: divided out, and everything
  // above made again from the FRFs without it (the modal estimate takes a ripple near a mode into
  // that mode's residue).
  const EstimateWithout estimate_without = [&](const std::vector<Disturbance>& hits) {
    FitData scratch = data;
    scratch.modes.clear();
    return EstimateAndAttachModes(WithoutRipples(linear, hits), &scratch, nullptr, options.threads);
  };
  const std::vector<Disturbance> hits =
      FindCutDoubleHits(data, estimate, estimate_without, disturbances, options.disturbance);
  std::optional<FitData> rippled;
  if (!hits.empty()) {
    rippled = data;
    FitData undone =
        ValueOrThrow(PrepareFitData(WithoutRipples(measured, hits), model, data_options, &diagnostics), diagnostics);
    linear = WithoutRipples(linear, hits);
    estimate = EstimateAndAttachModes(linear, &undone, progress, options.threads);
    data = std::move(undone);
    disturbances = FindDisturbances(data, options.disturbance, whole);
    disturbances.insert(disturbances.end(), hits.begin(), hits.end());
  }
  Diagnosis d = Diagnose(model, data, estimate, std::move(disturbances), options, progress);
  // Whether the ripple moves the fit: the base fit finished on the FRFs with it.
  if (rippled && d.base.ok())
    d.disturbance_fit_shift =
        std::max(d.disturbance_fit_shift, FitShift(d.base, Undisturbed(*rippled, d.disturbances)));
  if (data_out) *data_out = std::move(data);
  if (estimate_out) *estimate_out = std::move(estimate);
  return d;
}

}  // namespace identify
