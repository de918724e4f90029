#include "identify/compare/ranking.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>

namespace identify {
namespace {

std::string Percent(double x) {
  if (!std::isfinite(x)) return "-";
  return fmt::format("{:.{}f} %", 100.0 * x, 100.0 * std::abs(x) < 10 ? 2 : 1);
}

// A relative improvement, "0.093 %", "3.1 %".
std::string Gain(double x) { return fmt::format("{:.2g} %", 100.0 * x); }

std::string PValue(double p) { return p < 0.001 ? std::string("p < 0.001") : fmt::format("p = {:.2g}", p); }

std::string Names(const std::vector<std::string>& names, size_t max = 3) {
  std::string s;
  const size_t shown = std::min(names.size(), max);
  for (size_t i = 0; i < shown; ++i)
    s += (i == 0 ? "" : i + 1 == shown && names.size() <= max ? " and " : ", ") + names[i];
  if (names.size() > max) s += fmt::format(" and {} more", names.size() - max);
  return s;
}

std::string IsAre(const std::vector<std::string>& names) { return names.size() == 1 ? "is" : "are"; }

std::string Join(const std::vector<std::string>& parts, const std::string& sep = ", ", const std::string& last = " and ") {
  std::string s;
  for (size_t i = 0; i < parts.size(); ++i) s += (i == 0 ? "" : i + 1 == parts.size() ? last : sep) + parts[i];
  return s;
}

}  // namespace

Ranking RankModels(const std::vector<RankingCandidate>& c, const RankingOptions& options) {
  Ranking out;
  const int n = static_cast<int>(c.size());
  if (n == 0) {
    out.recommendation = "No model to compare.";
    return out;
  }
  auto at = [&](int i) -> const RankingCandidate& { return c[static_cast<size_t>(i)]; };
  // Held-out results are usable when every model with an estimate has the same two or more cuts.
  size_t cuts = 0;
  out.heldout = true;
  for (const auto& m : c) {
    if (!m.ok) continue;
    if (cuts == 0) cuts = m.heldout_cut_loss.size();
    out.heldout = out.heldout && m.heldout_cut_loss.size() >= 2 && m.heldout_cut_loss.size() == cuts;
    for (double l : m.heldout_cut_loss) out.heldout = out.heldout && l > 0 && std::isfinite(l);
  }
  // The reference: the smallest held-out loss (without held-out results: the smallest BIC).
  for (int i = 0; i < n; ++i) {
    if (!at(i).ok) continue;
    const auto key = [&](int k) { return out.heldout ? at(k).heldout_loss : at(k).bic; };
    if (out.reference < 0 || key(i) < key(out.reference)) out.reference = i;
  }
  std::vector<RankedModel> ranked(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const RankingCandidate& m = at(i);
    RankedModel& r = ranked[static_cast<size_t>(i)];
    r.index = i;
    if (!m.ok) {
      r.tier = RankTier::kNoEstimate;
      r.verdict = "no estimate";
      continue;
    }
    bool worse = false;
    if (out.heldout && i != out.reference) {
      r.vs_best = PairedLogRatioTest(m.heldout_cut_loss, at(out.reference).heldout_cut_loss);
      worse = r.vs_best.t > 0 && r.vs_best.p_value < options.alpha;
    }
    if (worse) {
      r.tier = RankTier::kWorsePrediction;
      r.verdict = fmt::format("worse prediction ({:.3g} x, {})", r.vs_best.ratio, PValue(r.vs_best.p_value));
    } else if (!m.identifiable) {
      r.tier = RankTier::kNotIdentifiable;
      r.verdict = "not identifiable: " + Names(m.not_identifiable);
    } else {
      r.tier = RankTier::kSupported;
      r.verdict = !out.heldout           ? "identifiable"
                  : i == out.reference   ? "best prediction"
                                         : fmt::format("prediction as good ({})", PValue(r.vs_best.p_value));
    }
    if (r.tier != RankTier::kWorsePrediction && m.unpaired_modes > 0)
      r.verdict += fmt::format("; misses {} measured mode{}", m.unpaired_modes, m.unpaired_modes > 1 ? "s" : "");
  }
  std::vector<int> order(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) order[static_cast<size_t>(i)] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const RankTier ta = ranked[static_cast<size_t>(a)].tier, tb = ranked[static_cast<size_t>(b)].tier;
    if (ta != tb) return ta < tb;
    if (ta == RankTier::kSupported || ta == RankTier::kNotIdentifiable) return at(a).bic < at(b).bic;
    if (ta == RankTier::kWorsePrediction) return at(a).heldout_loss < at(b).heldout_loss;
    return false;
  });
  for (int i : order) out.order.push_back(ranked[static_cast<size_t>(i)]);

  // The sentence, from the numbers.
  const int w = out.order.front().index;
  const RankingCandidate& W = at(w);
  if (!W.ok) {
    out.recommendation = "No chain gave a physical fit: check the models' bounds and the measurement.";
    return out;
  }
  const RankTier w_tier = out.order.front().tier;
  // How O compares with the winner on prediction, for the sentence (the tier came from the test
  // against the reference; here the winner itself is the yardstick).
  auto prediction = [&](int o) {
    const RankingCandidate& O = at(o);
    const PairedTest t = PairedLogRatioTest(O.heldout_cut_loss, W.heldout_cut_loss);
    std::string misfits = fmt::format("held-out misfit {} against {}", Percent(O.heldout_misfit), Percent(W.heldout_misfit));
    if (ranked[static_cast<size_t>(o)].tier == RankTier::kWorsePrediction)
      return fmt::format("predicts the held-out data significantly worse ({}; squared errors {:.3g} times larger over "
                         "the {} cuts, {})",
                         misfits, t.ratio, t.cuts, PValue(t.p_value));
    // A chain can predict better than the winner and still rank below it (a parameter the data
    // do not determine): the sentence must not claim otherwise.
    if (1.0 - t.p_value < options.alpha)
      return fmt::format("predicts the held-out data significantly better ({:.3g} times the squared errors of {}, {})",
                         t.ratio, W.label, PValue(1.0 - t.p_value));
    return fmt::format("does not predict the held-out data significantly better ({:.3g} times the squared errors of "
                       "{}, {})",
                       t.ratio, W.label, PValue(1.0 - t.p_value));
  };
  // In-sample misfit of O against the winner's, "misfit 26.5 % against 10.1 %".
  auto misfits = [&](int o) { return fmt::format("misfit {} against {}", Percent(at(o).misfit), Percent(W.misfit)); };
  auto against = [&](int o) {
    const RankingCandidate& O = at(o);
    const RankedModel& r = ranked[static_cast<size_t>(o)];
    std::vector<std::string> why;
    const bool fits_better = O.misfit < W.misfit;
    if (r.tier == RankTier::kWorsePrediction) {
      std::string s = fits_better ? fmt::format("fits {} better in sample but ", Gain(1.0 - O.misfit / W.misfit))
                                  : fmt::format("fits worse in sample ({}) and ", misfits(o));
      why.push_back(s + prediction(o));
      if (O.unpaired_modes > 0)
        why.back() += fmt::format(" and cannot produce {} of the measured modes", O.unpaired_modes);
      return Join(why);
    }
    if (fits_better) why.push_back(fmt::format("fits {} better in sample", Gain(1.0 - O.misfit / W.misfit)));
    if (out.heldout) why.push_back(prediction(o));
    if (!O.identifiable && W.identifiable) {
      why.push_back(fmt::format("its {} {} not identifiable", Names(O.not_identifiable), IsAre(O.not_identifiable)));
    } else if (O.bic > W.bic) {
      why.push_back(fmt::format("its BIC is higher by {:.3g}", O.bic - W.bic));
    }
    if (fits_better && why.size() >= 2) return why[0] + " but " + Join({why.begin() + 1, why.end()});
    return Join(why);
  };
  // Why a chain other than a group's representative loses, in a few words.
  auto reason = [&](int o) {
    const RankingCandidate& O = at(o);
    const RankedModel& r = ranked[static_cast<size_t>(o)];
    if (r.tier == RankTier::kWorsePrediction) {
      const PairedTest t = PairedLogRatioTest(O.heldout_cut_loss, W.heldout_cut_loss);
      return fmt::format("predicts significantly worse, {:.3g} times the squared errors, {}", t.ratio, PValue(t.p_value));
    }
    if (r.tier == RankTier::kNotIdentifiable)
      return fmt::format("{} {} not identifiable", Names(O.not_identifiable), IsAre(O.not_identifiable));
    return fmt::format("BIC higher by {:.3g}", O.bic - W.bic);
  };
  // Representatives: of the simpler chains the best predictor, of the richer ones the one that
  // fits best in sample (the tempting one), of the equally rich the best predictor.
  int simpler = -1, richer = -1, equal = -1, simpler_count = 0, simpler_worse = 0, richer_count = 0, equal_count = 0,
      equal_worse = 0;
  for (int o = 0; o < n; ++o) {
    if (o == w || !at(o).ok) continue;
    const RankingCandidate& O = at(o);
    const bool worse = ranked[static_cast<size_t>(o)].tier == RankTier::kWorsePrediction;
    if (O.parameters < W.parameters) {
      ++simpler_count, simpler_worse += worse;
      if (simpler < 0 || O.heldout_loss < at(simpler).heldout_loss) simpler = o;
    } else if (O.parameters > W.parameters) {
      ++richer_count;
      if (richer < 0 || O.misfit < at(richer).misfit) richer = o;
    } else {
      ++equal_count, equal_worse += worse;
      if (equal < 0 || O.heldout_loss < at(equal).heldout_loss) equal = o;
    }
  }
  std::vector<std::string> clauses;
  // The members of a group other than its representative, with why each loses: every chain of
  // the comparison is accounted for in the sentence, not only the representatives.
  auto the_others = [&](int rep, const std::string& others, auto in_group) {
    std::vector<std::string> parts;
    for (int o = 0; o < n; ++o)
      if (o != w && o != rep && at(o).ok && in_group(at(o))) parts.push_back(fmt::format("{} ({})", at(o).label, reason(o)));
    return parts.empty() ? std::string() : fmt::format("; the {} lose too: {}", others, Join(parts, ", ", ", "));
  };
  auto simpler_group = [&](const RankingCandidate& O) { return O.parameters < W.parameters; };
  auto equal_group = [&](const RankingCandidate& O) { return O.parameters == W.parameters; };
  auto richer_group = [&](const RankingCandidate& O) { return O.parameters > W.parameters; };
  auto group = [&](int rep, int count, int worse, const std::string& kind, const std::string& others, auto in_group) {
    if (rep < 0) return;
    if (count > 1 && worse == count) {
      bool all_fit_worse = true;
      for (int o = 0; o < n; ++o)
        if (o != w && at(o).ok && in_group(at(o))) all_fit_worse = all_fit_worse && at(o).misfit > W.misfit;
      clauses.push_back(fmt::format("every {} chain {}predicts the held-out data significantly worse (the best of "
                                    "them, {}: {}held-out misfit {} against {})",
                                    kind, all_fit_worse ? "fits worse in sample and " : "", at(rep).label,
                                    all_fit_worse ? misfits(rep) + ", " : "", Percent(at(rep).heldout_misfit),
                                    Percent(W.heldout_misfit)));
    } else {
      clauses.push_back(fmt::format("{}{} {}{}", count > 1 ? "the best " + kind + " one, " : "the " + kind + " ",
                                    at(rep).label, against(rep), the_others(rep, others, in_group)));
    }
  };
  group(simpler, simpler_count, simpler_worse, "simpler", "other simpler chains", simpler_group);
  group(equal, equal_count, equal_worse, fmt::format("other {}-parameter", W.parameters),
        fmt::format("remaining {}-parameter chains", W.parameters), equal_group);
  if (richer >= 0)
    clauses.push_back(fmt::format("{}{} {}{}", richer_count > 1 ? "of the richer chains the best-fitting, " : "the richer ",
                                  at(richer).label, against(richer), the_others(richer, "other richer chains", richer_group)));
  std::string s = fmt::format("Keep {} ({} parameters)", W.label, W.parameters);
  if (!clauses.empty()) s += ": " + Join(clauses, "; ", "; and ");
  if (!W.identifiable)
    s += fmt::format("; but its own {} {} not identifiable: the data support this structure, not every value in it",
                     Names(W.not_identifiable), IsAre(W.not_identifiable));
  else if (w_tier == RankTier::kSupported && clauses.empty())
    s += ": it is the only chain with an estimate";
  if (W.unpaired_modes > 0)
    s += fmt::format("; it cannot produce {} of the measured modes, so none of these chains describes the machine fully",
                     W.unpaired_modes);
  out.recommendation = s + ".";
  return out;
}

}  // namespace identify
