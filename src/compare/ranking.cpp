#include "identify/compare/ranking.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <limits>

namespace identify {
namespace {

std::string Percent(double x) {
  if (!std::isfinite(x)) return "-";
  return fmt::format("{:.{}f} %", 100.0 * x, 100.0 * std::abs(x) < 10 ? 2 : 1);
}

// A relative improvement, "0.093 %", "3.1 %".
std::string Gain(double x) { return fmt::format("{:.2g} %", 100.0 * x); }

std::string IsAre(const std::vector<std::string>& names) { return names.size() == 1 ? "is" : "are"; }

std::string Join(const std::vector<std::string>& parts, const std::string& sep = ", ",
                 const std::string& last = " and ") {
  std::string s;
  for (size_t i = 0; i < parts.size(); ++i) s += (i == 0 ? "" : i + 1 == parts.size() ? last : sep) + parts[i];
  return s;
}

// Held-out results are usable when every model with an estimate has the same two or more cuts,
// each with a positive, finite loss.
bool HeldOutUsable(const std::vector<RankingCandidate>& c) {
  size_t cuts = 0;
  bool usable = true;
  for (const auto& m : c) {
    if (!m.ok) continue;
    if (cuts == 0) cuts = m.heldout_cut_loss.size();
    usable = usable && m.heldout_cut_loss.size() >= 2 && m.heldout_cut_loss.size() == cuts;
    for (double l : m.heldout_cut_loss) usable = usable && l > 0 && std::isfinite(l);
  }
  return usable;
}

// The reference: the smallest held-out loss (without held-out results: the smallest BIC); -1
// without an estimate.
int Reference(const std::vector<RankingCandidate>& c, bool heldout) {
  int reference = -1;
  const auto key = [&](int k) {
    return heldout ? c[static_cast<size_t>(k)].heldout_loss : c[static_cast<size_t>(k)].bic;
  };
  for (int i = 0; i < static_cast<int>(c.size()); ++i) {
    if (!c[static_cast<size_t>(i)].ok) continue;
    if (reference < 0 || key(i) < key(reference)) reference = i;
  }
  return reference;
}

// Candidate i's tier (steps 1 and 2 of the rule) and what decided it.
RankedModel Rank(const std::vector<RankingCandidate>& c, int i, const Ranking& ranking, const RankingOptions& options) {
  const RankingCandidate& m = c[static_cast<size_t>(i)];
  RankedModel r;
  r.index = i;
  r.reference = i == ranking.reference;
  if (!m.ok) {
    r.tier = RankTier::kNoEstimate;
    return r;
  }
  r.not_identifiable = m.not_identifiable;
  r.unpaired_modes = m.unpaired_modes;
  bool worse = false;
  if (ranking.heldout && i != ranking.reference) {
    r.vs_best = PairedLogRatioTest(m.heldout_cut_loss, c[static_cast<size_t>(ranking.reference)].heldout_cut_loss);
    worse = r.vs_best.t > 0 && r.vs_best.p_value < options.alpha;
  }
  r.tier = worse ? RankTier::kWorsePrediction : !m.identifiable ? RankTier::kNotIdentifiable : RankTier::kSupported;
  return r;
}

// The order of steps 3 and 4: by tier, then within the tiers that predict as well as the
// reference by BIC, among the worse predictors by held-out loss.
std::vector<int> RankOrder(const std::vector<RankingCandidate>& c, const std::vector<RankedModel>& ranked) {
  std::vector<int> order(ranked.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const RankTier ta = ranked[static_cast<size_t>(a)].tier, tb = ranked[static_cast<size_t>(b)].tier;
    if (ta != tb) return ta < tb;
    const RankingCandidate &A = c[static_cast<size_t>(a)], &B = c[static_cast<size_t>(b)];
    if (ta == RankTier::kSupported || ta == RankTier::kNotIdentifiable) return A.bic < B.bic;
    if (ta == RankTier::kWorsePrediction) return A.heldout_loss < B.heldout_loss;
    return false;
  });
  return order;
}

// The recommendation's sentence, from the numbers: the winner W, then a clause for each group
// of the other chains (simpler, as rich, richer) on why its representative loses, naming the rest.
class Recommendation {
 public:
  Recommendation(const std::vector<RankingCandidate>& c, const std::vector<RankedModel>& ranked, const Ranking& ranking,
                 const RankingOptions& options)
      : c_(c),
        ranked_(ranked),
        heldout_(ranking.heldout),
        options_(options),
        w_(ranking.order.front().index),
        W_(c[static_cast<size_t>(w_)]),
        w_tier_(ranking.order.front().tier),
        n_(static_cast<int>(c.size())) {}

  std::string Sentence() const;

 private:
  const RankingCandidate& at(int i) const { return c_[static_cast<size_t>(i)]; }
  RankTier tier(int i) const { return ranked_[static_cast<size_t>(i)].tier; }
  std::string Prediction(int o) const;
  std::string Misfits(int o) const;
  std::string Against(int o) const;
  std::string Reason(int o) const;
  template <class InGroup>
  std::string TheOthers(int rep, const std::string& others, InGroup in_group) const;
  template <class InGroup>
  void Group(int rep, int count, int worse, const std::string& kind, const std::string& others, InGroup in_group,
             std::vector<std::string>* clauses) const;

  const std::vector<RankingCandidate>& c_;
  const std::vector<RankedModel>& ranked_;
  const bool heldout_;
  const RankingOptions& options_;
  const int w_;
  const RankingCandidate& W_;
  const RankTier w_tier_;
  const int n_;
};

// How O compares with the winner on prediction, for the sentence (the tier came from the test
// against the reference; here the winner itself is the yardstick).
std::string Recommendation::Prediction(int o) const {
  const RankingCandidate& O = at(o);
  const PairedTest t = PairedLogRatioTest(O.heldout_cut_loss, W_.heldout_cut_loss);
  std::string misfits =
      fmt::format("held-out misfit {} against {}", Percent(O.heldout_misfit), Percent(W_.heldout_misfit));
  if (tier(o) == RankTier::kWorsePrediction)
    return fmt::format(
        "predicts the held-out data significantly worse ({}; squared errors {:.3g} times larger over "
        "the {} cuts, {})",
        misfits, t.ratio, t.cuts, PValueText(t.p_value));
  // A chain can predict better than the winner and still rank below it (a parameter the data
  // do not determine): the sentence must not claim otherwise.
  if (1.0 - t.p_value < options_.alpha)
    return fmt::format("predicts the held-out data significantly better ({:.3g} times the squared errors of {}, {})",
                       t.ratio, W_.label, PValueText(1.0 - t.p_value));
  return fmt::format(
      "does not predict the held-out data significantly better ({:.3g} times the squared errors of "
      "{}, {})",
      t.ratio, W_.label, PValueText(1.0 - t.p_value));
}

// In-sample misfit of O against the winner's, "misfit 26.5 % against 10.1 %".
std::string Recommendation::Misfits(int o) const {
  return fmt::format("misfit {} against {}", Percent(at(o).misfit), Percent(W_.misfit));
}

// Why a group's representative O loses against the winner.
std::string Recommendation::Against(int o) const {
  const RankingCandidate& O = at(o);
  std::vector<std::string> why;
  const bool fits_better = O.misfit < W_.misfit;
  if (tier(o) == RankTier::kWorsePrediction) {
    std::string s = fits_better ? fmt::format("fits {} better in sample but ", Gain(1.0 - O.misfit / W_.misfit))
                                : fmt::format("fits worse in sample ({}) and ", Misfits(o));
    why.push_back(s + Prediction(o));
    if (O.unpaired_modes > 0)
      why.back() += fmt::format(" and cannot produce {} of the measured modes", O.unpaired_modes);
    return Join(why);
  }
  if (fits_better) why.push_back(fmt::format("fits {} better in sample", Gain(1.0 - O.misfit / W_.misfit)));
  if (heldout_) why.push_back(Prediction(o));
  if (!O.identifiable && W_.identifiable) {
    why.push_back(fmt::format("its {} {} not identifiable", JoinNames(O.not_identifiable), IsAre(O.not_identifiable)));
  } else if (O.bic > W_.bic) {
    why.push_back(fmt::format("its BIC is higher by {:.3g}", O.bic - W_.bic));
  }
  if (fits_better && why.size() >= 2) return why[0] + " but " + Join({why.begin() + 1, why.end()});
  return Join(why);
}

// Why a chain other than a group's representative loses, in a few words.
std::string Recommendation::Reason(int o) const {
  const RankingCandidate& O = at(o);
  if (tier(o) == RankTier::kWorsePrediction) {
    const PairedTest t = PairedLogRatioTest(O.heldout_cut_loss, W_.heldout_cut_loss);
    return fmt::format("predicts significantly worse, {:.3g} times the squared errors, {}", t.ratio,
                       PValueText(t.p_value));
  }
  if (tier(o) == RankTier::kNotIdentifiable)
    return fmt::format("{} {} not identifiable", JoinNames(O.not_identifiable), IsAre(O.not_identifiable));
  return fmt::format("BIC higher by {:.3g}", O.bic - W_.bic);
}

// The members of a group other than its representative, with why each loses: every chain of
// the comparison is accounted for in the sentence, not only the representatives.
template <class InGroup>
std::string Recommendation::TheOthers(int rep, const std::string& others, InGroup in_group) const {
  std::vector<std::string> parts;
  for (int o = 0; o < n_; ++o)
    if (o != w_ && o != rep && at(o).ok && in_group(at(o)))
      parts.push_back(fmt::format("{} ({})", at(o).label, Reason(o)));
  return parts.empty() ? std::string() : fmt::format("; the {} lose too: {}", others, Join(parts, ", ", ", "));
}

// The clause of a group of `count` chains (`worse` of them predicting significantly worse),
// represented by `rep`.
template <class InGroup>
void Recommendation::Group(int rep, int count, int worse, const std::string& kind, const std::string& others,
                           InGroup in_group, std::vector<std::string>* clauses) const {
  if (rep < 0) return;
  if (count > 1 && worse == count) {
    bool all_fit_worse = true;
    for (int o = 0; o < n_; ++o)
      if (o != w_ && at(o).ok && in_group(at(o))) all_fit_worse = all_fit_worse && at(o).misfit > W_.misfit;
    clauses->push_back(fmt::format(
        "every {} chain {}predicts the held-out data significantly worse (the best of "
        "them, {}: {}held-out misfit {} against {})",
        kind, all_fit_worse ? "fits worse in sample and " : "", at(rep).label, all_fit_worse ? Misfits(rep) + ", " : "",
        Percent(at(rep).heldout_misfit), Percent(W_.heldout_misfit)));
  } else {
    clauses->push_back(fmt::format("{}{} {}{}", count > 1 ? "the best " + kind + " one, " : "the " + kind + " ",
                                   at(rep).label, Against(rep), TheOthers(rep, others, in_group)));
  }
}

std::string Recommendation::Sentence() const {
  if (!W_.ok) return "No chain gave a physical fit: check the models' bounds and the measurement.";
  // Representatives: of the simpler chains the best predictor, of the richer ones the one that
  // fits best in sample (the tempting one), of the equally rich the best predictor.
  int simpler = -1, richer = -1, equal = -1, simpler_count = 0, simpler_worse = 0, richer_count = 0, equal_count = 0,
      equal_worse = 0;
  for (int o = 0; o < n_; ++o) {
    if (o == w_ || !at(o).ok) continue;
    const RankingCandidate& O = at(o);
    const bool worse = tier(o) == RankTier::kWorsePrediction;
    if (O.parameters < W_.parameters) {
      ++simpler_count, simpler_worse += worse;
      if (simpler < 0 || O.heldout_loss < at(simpler).heldout_loss) simpler = o;
    } else if (O.parameters > W_.parameters) {
      ++richer_count;
      if (richer < 0 || O.misfit < at(richer).misfit) richer = o;
    } else {
      ++equal_count, equal_worse += worse;
      if (equal < 0 || O.heldout_loss < at(equal).heldout_loss) equal = o;
    }
  }
  const int wp = W_.parameters;
  auto simpler_group = [wp](const RankingCandidate& O) { return O.parameters < wp; };
  auto equal_group = [wp](const RankingCandidate& O) { return O.parameters == wp; };
  auto richer_group = [wp](const RankingCandidate& O) { return O.parameters > wp; };
  std::vector<std::string> clauses;
  Group(simpler, simpler_count, simpler_worse, "simpler", "other simpler chains", simpler_group, &clauses);
  Group(equal, equal_count, equal_worse, fmt::format("other {}-parameter", wp),
        fmt::format("remaining {}-parameter chains", wp), equal_group, &clauses);
  if (richer >= 0)
    clauses.push_back(
        fmt::format("{}{} {}{}", richer_count > 1 ? "of the richer chains the best-fitting, " : "the richer ",
                    at(richer).label, Against(richer), TheOthers(richer, "other richer chains", richer_group)));
  std::string s = fmt::format("Keep {} ({} parameters)", W_.label, wp);
  if (!clauses.empty()) s += ": " + Join(clauses, "; ", "; and ");
  if (!W_.identifiable)
    s += fmt::format("; but its own {} {} not identifiable: the data support this structure, not every value in it",
                     JoinNames(W_.not_identifiable), IsAre(W_.not_identifiable));
  else if (w_tier_ == RankTier::kSupported && clauses.empty())
    s += ": it is the only chain with an estimate";
  if (W_.unpaired_modes > 0)
    s +=
        fmt::format("; it cannot produce {} of the measured modes, so none of these chains describes the machine fully",
                    W_.unpaired_modes);
  return s + ".";
}

}  // namespace

Ranking RankModels(const std::vector<RankingCandidate>& c, const RankingOptions& options) {
  Ranking out;
  const int n = static_cast<int>(c.size());
  if (n == 0) {
    out.recommendation = "No model to compare.";
    return out;
  }
  out.heldout = HeldOutUsable(c);
  out.reference = Reference(c, out.heldout);
  std::vector<RankedModel> ranked;
  for (int i = 0; i < n; ++i) ranked.push_back(Rank(c, i, out, options));
  for (int i : RankOrder(c, ranked)) out.order.push_back(ranked[static_cast<size_t>(i)]);
  out.recommendation = Recommendation(c, ranked, out, options).Sentence();
  return out;
}

std::string PValueText(double p) { return p < 0.001 ? std::string("p < 0.001") : fmt::format("p = {:.2g}", p); }

std::string JoinNames(const std::vector<std::string>& names, size_t max) {
  std::string s;
  const size_t shown = std::min(names.size(), max);
  for (size_t i = 0; i < shown; ++i)
    s += (i == 0 ? "" : i + 1 == shown && names.size() <= max ? " and " : ", ") + names[i];
  if (names.size() > max) s += fmt::format(" and {} more", names.size() - max);
  return s;
}

}  // namespace identify
