#include "identify/diagnose/blindtest.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>

#include "identify/common/diagnostics.hpp"
#include "identify/common/parallel.hpp"
#include "identify/dynamics/mbk.hpp"
#include "identify/estimation/modal_estimation.hpp"
#include "identify/fit/fit_data.hpp"
#include "identify/modal/poles.hpp"
#include "identify/modal/receptance.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

// A plausible true value of one of the effect's parameters, drawn around the library's start
// value (which places a new mode in the band, a mass at a few % of its host, ...): wide enough
// that the sizes span from below the noise to far above it.
double DrawValue(const ParameterInfo& p, double start, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto log_factor = [&](double lo, double hi) { return std::pow(10.0, lo + (hi - lo) * u(rng)); };
  auto sign = [&] { return u(rng) < 0.5 ? -1.0 : 1.0; };
  double v = start;
  switch (p.kind) {
    case ParameterKind::kStiffness: v = start * log_factor(-0.3, 0.7); break;  // stiffer: weaker
    case ParameterKind::kDamping: v = start * log_factor(-0.3, 0.3); break;
    case ParameterKind::kLossFactor:
      v = start * log_factor(-0.15, 0.15);
      break;  // about the viscous joint's dissipation
    case ParameterKind::kCoupling: v = sign() * (0.1 + 0.4 * u(rng)); break;
    case ParameterKind::kSensorAngle: v = sign() * (0.5 + 4.5 * u(rng)) * std::numbers::pi / 180.0; break;
    case ParameterKind::kWindowDecay: v = 0.5 + 4.5 * u(rng); break;
    case ParameterKind::kBodyMass: v = start * log_factor(-0.7, 0.3); break;
    case ParameterKind::kBodyCog:
    case ParameterKind::kDofPivot: v = start + (u(rng) - 0.5); break;
    case ParameterKind::kDofAxisTurn: v = start + 0.3 * (u(rng) - 0.5); break;
    case ParameterKind::kGravityScale: v = log_factor(2.0, 3.5); break;
    case ParameterKind::kBlowAngle: break;  // a tilt of the blows belongs to the test, not to an effect
  }
  return std::clamp(v, p.spec.lower, p.spec.upper);
}

// Places that name the same thing: a foundation grown to more mounts still holds the true one;
// effects without a place on the chain (the data, the sensor, Kp) are placed when named.
bool SamePlace(const std::string& truth_kind, const std::string& truth, const std::string& named) {
  EffectKind kind;
  if (!EffectFromName(truth_kind, &kind)) return truth == named;
  switch (kind) {
    case EffectKind::kFoundation: return named.find(truth.substr(truth.rfind(' ') + 1)) != std::string::npos;
    case EffectKind::kWindowBias:
    case EffectKind::kSensorMisalignment:
    case EffectKind::kGravityStiffness: return true;
    default: return truth == named;
  }
}

}  // namespace

bool DrawWithheldEffect(const ChainModel& model, const std::string& truth, unsigned long long seed, WithheldEffect* out,
                        bool identifiable) {
  std::mt19937_64 rng(seed);
  *out = WithheldEffect{};
  out->truth = truth;
  out->model = model;
  if (truth == "none") return true;
  EffectKind kind;
  if (!EffectFromName(truth, &kind)) return false;
  EffectHints hints;  // no gap to aim at: the library's own grid of placements
  hints.band_lo_hz = 10.0;
  hints.band_hi_hz = 500.0;
  const std::vector<EffectCandidate> candidates = EnumerateEffects(model, hints, {kind});
  if (candidates.empty()) return false;
  const EffectCandidate& c = candidates[std::uniform_int_distribution<size_t>(0, candidates.size() - 1)(rng)];
  const auto params = ListParameters(c.model);
  Eigen::VectorXd values = StartValues(params);
  if (!c.start_sets.empty()) {
    // A hysteretic joint dissipates about what the viscous one did (its first start set): its
    // sign is the loss's frequency dependence, not a different damping level a refit absorbs.
    const size_t pick = kind == EffectKind::kHystereticDamping
                            ? 0
                            : std::uniform_int_distribution<size_t>(0, c.start_sets.size() - 1)(rng);
    const auto& set = c.start_sets[pick];
    for (const auto& [name, value] : set)
      if (const int i = FindParameter(params, name); i >= 0) values[i] = value;
  }
  for (const std::string& name : c.new_parameters) {
    const int i = FindParameter(params, name);
    if (i < 0) continue;
    values[i] = DrawValue(params[static_cast<size_t>(i)], values[i], rng);
    out->values.push_back({name, values[i]});
  }
  out->location = c.location;
  out->model = WithParameterValues(c.model, params, values);
  out->size = ReceptanceDifference(model, out->model);
  if (identifiable) out->identifiable_size = IdentifiableDifference(model, out->model);
  return true;
}

BlindTestResult RunBlindTest(const ChainModel& model, const BlindTestOptions& options, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  BlindTestResult result;
  for (EffectKind k : options.kinds.empty() ? AllEffectKinds() : options.kinds) result.classes.push_back(EffectName(k));
  result.classes.push_back("none");
  result.trials.resize(static_cast<size_t>(std::max(0, options.trials)));
  DiagnosisOptions diagnosis = options.diagnosis;
  diagnosis.threads = 1;
  diagnosis.fit.threads = 1;
  if (progress) progress->Start("blind trials", options.trials);
  ParallelFor(options.trials, options.threads, [&](int i) {
    const auto ti = std::chrono::steady_clock::now();
    BlindTrial& t = result.trials[static_cast<size_t>(i)];
    t.index = i;
    // One seed per trial from the run's seed (SplitMix64 step), for the effect and the noise.
    std::uint64_t z = options.seed + 0x9E3779B97F4A7C15ull * static_cast<std::uint64_t>(i + 1);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    const std::string& truth = result.classes[static_cast<size_t>(i) % result.classes.size()];
    try {
      if (!DrawWithheldEffect(model, truth, z, &t.withheld))
        throw InputError("", 0, "", "no placement of " + truth + " on the model");
      HammerTestOptions hammer = options.hammer;
      hammer.seed = z;
      const FrfData measured = SimulateHammerTest(t.withheld.model, hammer);
      const Diagnosis dg = DiagnoseMeasurement(model, measured, options.data, diagnosis, nullptr);
      t.verdict = ToString(dg.verdict);
      t.gap_ratio = dg.gap.reference_chi2 > 0 ? dg.gap.total / dg.gap.reference_chi2 : 0.0;
      for (const EffectScore& e : dg.candidates)  // best first: the first scored on held-out lines
        if (e.ok && std::isfinite(e.heldout_gain) && e.evidence != Evidence::kHeader) {
          t.strongest = std::string(EffectName(e.kind)) + " " + e.location;
          t.strongest_gain_over_need = e.threshold > 0 ? e.heldout_gain / e.threshold : 0.0;
          t.strongest_reduction = e.reduction;
          break;
        }
      if (dg.verdict == Verdict::kEffect && dg.verdict_effect >= 0) {
        const EffectScore& e = dg.candidates[static_cast<size_t>(dg.verdict_effect)];
        t.named = EffectName(e.kind);
        t.named_location = e.location;
      } else {
        t.named = dg.verdict == Verdict::kEffect ? "unexplained" : ToString(dg.verdict);
      }
      t.correct = t.named == truth;
      t.placed = t.correct && (truth == "none" || SamePlace(truth, t.withheld.location, t.named_location));
    } catch (const std::exception& e) {
      t.verdict = "error";
      t.named = "error";
      t.error = e.what();
    }
    t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - ti).count();
    if (progress) progress->Step();
  });
  if (progress) progress->Finish();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace identify

namespace identify {

BlindTestSummary SummariseBlindTest(const BlindTestResult& result, double large_from, double identifiable_from) {
  BlindTestSummary s;
  s.large_from = large_from;
  s.named_classes = result.classes;
  s.named_classes.push_back("unexplained");
  s.named_classes.push_back("error");
  const int rows = static_cast<int>(result.classes.size()), cols = static_cast<int>(s.named_classes.size());
  s.confusion = Eigen::MatrixXi::Zero(rows, cols);
  // Bins from each lower edge to the next; the last one open.
  auto bins = [](std::initializer_list<double> edges) {
    std::vector<SizeBin> out;
    for (double lo : edges) out.push_back({lo, 1e300});
    for (size_t b = 0; b + 1 < out.size(); ++b) out[b].hi = out[b + 1].lo;
    return out;
  };
  s.bins = bins({0.0, 0.02, 0.05, 0.1, 0.2, 0.5});
  s.identifiable_bins = bins({0.0, 0.001, 0.003, 0.01, 0.03, 0.1});
  s.identifiable_from = identifiable_from;
  for (const BlindTrial& t : result.trials) {
    const int row = static_cast<int>(std::find(result.classes.begin(), result.classes.end(), t.withheld.truth) -
                                     result.classes.begin());
    const int col =
        static_cast<int>(std::find(s.named_classes.begin(), s.named_classes.end(), t.named) - s.named_classes.begin());
    if (row < rows && col < cols) ++s.confusion(row, col);
    if (t.withheld.truth == "none") {
      ++s.none_trials;
      if (t.verdict != "none") ++s.false_alarms;
      continue;
    }
    ++s.effect_trials;
    s.correct += t.correct;
    s.placed += t.placed;
    if (t.withheld.size >= large_from) {
      ++s.large_trials;
      s.large_correct += t.correct;
    }
    if (t.withheld.identifiable_size >= identifiable_from) {
      ++s.identifiable_trials;
      s.identifiable_correct += t.correct;
    }
    auto count = [&](std::vector<SizeBin>& bins, double size) {
      for (SizeBin& b : bins)
        if (size >= b.lo && size < b.hi) {
          ++b.trials;
          b.detected += t.verdict != "none";
          b.correct += t.correct;
        }
    };
    count(s.bins, t.withheld.size);
    count(s.identifiable_bins, t.withheld.identifiable_size);
  }
  return s;
}

}  // namespace identify
