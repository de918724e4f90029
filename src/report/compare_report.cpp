#include "identify/report/compare_report.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "identify/model/parameters.hpp"
#include "identify/report/html_report.hpp"
#include "report/report_parts.hpp"

namespace identify {
namespace {

using json = nlohmann::json;
using report::NumberOrNull;
using report::Percent;
using report::SetNavTitles;

/// Width of the printed paragraphs [columns].
constexpr size_t kTextColumns = 100;
/// The residuals' autocorrelation in the --json document: lags 0 to this many lines.
constexpr size_t kAutocorrelationLags = 8;

const char* TierName(RankTier t) {
  switch (t) {
    case RankTier::kSupported: return "supported";
    case RankTier::kNotIdentifiable: return "not identifiable";
    case RankTier::kWorsePrediction: return "worse prediction";
    case RankTier::kNoEstimate: return "no estimate";
  }
  return "";
}

// The ranking table's short phrase for a model: "best prediction", "worse prediction (2.1 x,
// p = 0.002)", "not identifiable: k_z; misses 1 measured mode", ...
std::string Verdict(const Ranking& ranking, const RankedModel& r) {
  std::string v;
  switch (r.tier) {
    case RankTier::kNoEstimate: return "no estimate";
    case RankTier::kWorsePrediction:
      return fmt::format("worse prediction ({:.3g} x, {})", r.vs_best.ratio, PValueText(r.vs_best.p_value));
    case RankTier::kNotIdentifiable: v = "not identifiable: " + JoinNames(r.not_identifiable); break;
    case RankTier::kSupported:
      v = !ranking.heldout ? "identifiable"
          : r.reference    ? "best prediction"
                           : fmt::format("prediction as good ({})", PValueText(r.vs_best.p_value));
      break;
  }
  if (r.unpaired_modes > 0)
    v += fmt::format("; misses {} measured mode{}", r.unpaired_modes, r.unpaired_modes > 1 ? "s" : "");
  return v;
}

std::string Interval(const ModelComparison& m) {
  if (!m.fit.ok() || m.worst_parameter.empty()) return "-";
  for (const auto& p : m.fit.parameters)
    if (p.name == m.worst_parameter && p.at_bound) return m.worst_parameter + " at bound";
  if (!std::isfinite(m.worst_factor)) return m.worst_parameter + " undetermined";
  return fmt::format("{} x/ {:.3g}", m.worst_parameter, m.worst_factor);
}

// Minimum of a criterion over the models with one (for the deltas).
double MinOf(const Comparison& c, double InformationCriteria::*field) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& m : c.models)
    if (m.fit.ok() && m.criteria.rss > 0) best = std::min(best, m.criteria.*field);
  return best;
}

std::string ChannelList(const FitData& d) {
  std::string s;
  for (const auto& ch : d.channels) s += (s.empty() ? "" : " ") + ch.name;
  return s;
}

std::string Axes(const MeasuredTipPattern& p) {
  std::string s;
  for (int a : p.responses) s += "xyz"[a];
  return s;
}

// |psi| of a measured pattern along x, y, z (NaN along an axis not measured).
std::array<double, 3> PsiMagnitudes(const MeasuredTipPattern& p) {
  std::array<double, 3> mag = {NAN, NAN, NAN};
  for (size_t r = 0; r < p.responses.size() && static_cast<Eigen::Index>(r) < p.psi.size(); ++r)
    mag[p.responses[r]] = std::abs(p.psi[static_cast<Eigen::Index>(r)]);
  return mag;
}

// True if every chain's G has full rank: step (ii) cannot tell them apart.
bool EveryChainSpansAll(const Comparison& c) {
  int full = 0;
  for (const auto& m : c.models) full += m.tip.spans_all;
  return full == static_cast<int>(c.models.size());
}

// The one-paragraph account of how the ranking was made, for the text and the report.
std::vector<std::string> RuleParagraphs(const CompareRun& run) {
  const Comparison& c = *run.comparison;
  std::vector<std::string> p;
  p.push_back(fmt::format(
      "Each chain is fitted to the whole measurement with the main job's fit ({} starts). Held-out fits: each chain "
      "is refitted on part of the data, warm-started from its full fit, and predicts the rest: {} cuts ({}). The "
      "held-out loss is the squared prediction error over the coherence-based noise of each line.",
      run.options.fit.starts, c.splits.size(), [&] {
        int ex = 0, band = 0;
        for (const auto& s : c.splits) (s.kind == SplitKind::kExcitation ? ex : band)++;
        return fmt::format("{} excitation splits, {} frequency bands around the measured modes", ex, band);
      }()));
  p.push_back(fmt::format(
      "Residuals of neighbouring lines are correlated (windowing, the smoothed noise estimate, and the smooth misfit "
      "no chain removes) and channels of one impact share its force noise: measured on the residuals of the best "
      "in-sample fit ({}), the integrated autocorrelation time along the lines is {:.2f} lines (Geyer's initial "
      "monotone sequence, {} lags) and the {} channels count as {:.2f} independent ones, so the N = {:.0f} residuals "
      "carry the information of N_eff = {:.0f} independent ones. AIC = N_eff ln(RSS/N) + 2p and BIC = N_eff ln(RSS/N) "
      "+ p ln N_eff use N_eff, the same for every chain.",
      c.correlation_model >= 0 ? c.models[static_cast<size_t>(c.correlation_model)].label : std::string("-"),
      c.correlation.tau, c.correlation.correlated_lags, run.data->num_channels(), c.correlation.effective_channels,
      c.correlation.n, c.correlation.n_eff));
  p.push_back(fmt::format(
      "Ranking: the chain with the smallest held-out loss (geometric mean over the cuts of the mean squared prediction "
      "error over the noise) is the reference. Another chain predicts significantly worse when a paired t test on the "
      "log ratios of the cuts' losses rejects equal prediction at one-sided level {:.3g} (a cut, not a line, is the "
      "unit of evidence: prediction errors are smooth in frequency). Among the chains that predict as well as the "
      "reference, those whose every parameter is identifiable (95 % interval within a factor {:.3g}, none at a bound) "
      "come first, near-ties broken by BIC; then the chains that predict worse, by held-out loss.",
      run.options.alpha, run.options.fit.identifiable_factor));
  return p;
}

// The ranking table, best first, and the recommendation.
std::string RankingText(const Comparison& c) {
  const double aic0 = MinOf(c, &InformationCriteria::aic), bic0 = MinOf(c, &InformationCriteria::bic);
  std::string o;
  o += "\nranking (misfit: relative RMS of H_fit - H_meas, lines weighted by coherence; held-out: the same for\n"
       "predictions of data left out of the fit; loss: held-out squared error over the noise, 1 = at the noise,\n"
       "geometric mean over the cuts):\n";
  o += fmt::format("  {:>4}  {:<24} {:>6} {:>8} {:>9} {:>7} {:>8} {:>8}  {:<22} {:>5} {:>7}  {}\n", "rank", "model",
                   "params", "misfit", "held-out", "loss", "dAIC", "dBIC", "worst 95 % interval", "ident", "starts",
                   "verdict");
  int rank = 1;
  for (const RankedModel& r : c.ranking.order) {
    const ModelComparison& m = c.models[static_cast<size_t>(r.index)];
    const bool has = m.fit.ok() && m.criteria.rss > 0;
    o += fmt::format("  {:>4}  {:<24} {:>6} {:>8} {:>9} {:>7} {:>8} {:>8}  {:<22} {:>5} {:>7}  {}\n", rank++, m.label,
                     m.parameters, has ? Percent(m.fit.misfit_total) : "-",
                     has && !m.heldout.empty() ? Percent(m.heldout_misfit) : "-",
                     has && !m.heldout.empty() ? fmt::format("{:.3g}", m.heldout_loss) : "-",
                     has ? fmt::format("{:.1f}", m.criteria.aic - aic0) : "-",
                     has ? fmt::format("{:.1f}", m.criteria.bic - bic0) : "-", Interval(m),
                     m.fit.ok() ? (m.identifiable ? "yes" : "no") : "-",
                     fmt::format("{}/{}", m.fit.starts_reached_best, m.fit.starts_total), Verdict(c.ranking, r));
  }
  return o + "\nrecommendation: " + c.ranking.recommendation + "\n";
}

// In-sample misfit per channel, and the held-out misfit per cut.
std::string MisfitTablesText(const Comparison& c, const FitData& d) {
  std::string o = "\nmisfit per channel (in sample):\n";
  o += fmt::format("  {:<24}", "model");
  for (const auto& ch : d.channels) o += fmt::format(" {:>9}", ch.name);
  o += "\n";
  for (const auto& m : c.models) {
    o += fmt::format("  {:<24}", m.label);
    for (size_t k = 0; k < d.channels.size(); ++k)
      o += fmt::format(" {:>9}",
                       m.fit.ok() && k < m.fit.channels.size() ? Percent(m.fit.channels[k].relative_rms) : "-");
    o += "\n";
  }
  if (c.splits.empty()) return o;
  o += "\nheld-out misfit per cut (each cut fitted on the rest of the data):\n";
  for (size_t s = 0; s < c.splits.size(); ++s) o += fmt::format("  ({}) {}\n", s + 1, c.splits[s].name);
  o += fmt::format("  {:<24}", "model");
  for (size_t s = 0; s < c.splits.size(); ++s) o += fmt::format(" {:>8}", fmt::format("({})", s + 1));
  o += "\n";
  for (const auto& m : c.models) {
    o += fmt::format("  {:<24}", m.label);
    for (size_t s = 0; s < c.splits.size(); ++s)
      o += fmt::format(" {:>8}", s < m.heldout.size() && m.heldout[s].ok ? Percent(m.heldout[s].misfit) : "-");
    o += "\n";
  }
  return o;
}

// Each paragraph as lines of at most kTextColumns columns, indented by two.
std::string WrappedParagraphs(const std::vector<std::string>& paragraphs) {
  std::string o;
  for (const auto& p : paragraphs) {
    std::string line = " ";
    for (size_t i = 0, j; i < p.size(); i = j + 1) {
      j = p.find(' ', i);
      if (j == std::string::npos) j = p.size();
      const std::string word = p.substr(i, j - i);
      if (line.size() + word.size() + 1 > kTextColumns) {
        o += line + "\n";
        line = " ";
      }
      line += " " + word;
    }
    o += line + "\n";
  }
  return o;
}

// Each chain's warnings and identifiability findings, then the comparison's notes.
std::string FindingsText(const Comparison& c) {
  std::string o;
  bool any = false;
  for (const auto& m : c.models) {
    std::vector<std::string> lines = m.fit.warnings;
    for (const auto& s : m.fit.identifiability) lines.push_back(s);
    if (lines.empty()) continue;
    if (!any) o += "\nfindings per chain:\n";
    any = true;
    o += "  " + m.label + ":\n";
    for (const auto& l : lines) o += "    - " + l + "\n";
  }
  for (const auto& n : c.notes) o += "note: " + n + "\n";
  return o;
}

}  // namespace

std::string TipPatternsText(const CompareRun& run) {
  const Comparison& c = *run.comparison;
  std::string o;
  o += "step (ii) of the paper: can each chain's tip map G reproduce the measured displacement direction of each\n"
       "mode at P? (psi: rank-one factor of the mode's residue block; residual |psi - G X| / |psi| of the least\n"
       "squares X = G^+ psi through the SVD of G, eqs. 3-4)\n";
  if (c.patterns.empty()) return o + "  no measured modes\n";
  o += fmt::format("  {:>4} {:>8}  {:>6} {:>6} {:>6} {:>7}", "mode", "f [Hz]", "|psi_x|", "|psi_y|", "|psi_z|",
                   "rank-1");
  for (size_t i = 0; i < c.models.size(); ++i) o += fmt::format(" {:>9}", fmt::format("[{}]", i + 1));
  o += "\n";
  for (size_t k = 0; k < c.patterns.size(); ++k) {
    const MeasuredTipPattern& p = c.patterns[k];
    const auto mag = PsiMagnitudes(p);
    auto cell = [](double v) { return std::isfinite(v) ? fmt::format("{:.3f}", v) : std::string("-"); };
    o += fmt::format("  {:>4} {:>8.2f}  {:>7} {:>7} {:>7} {:>7}", k + 1, p.f_hz, cell(mag[0]), cell(mag[1]),
                     cell(mag[2]), p.excitations > 1 ? fmt::format("{:.3f}", p.rank_one_ratio) : std::string("-"));
    for (const auto& m : c.models)
      o += fmt::format(" {:>9}", k < m.tip.residual.size() && std::isfinite(m.tip.residual[k])
                                     ? fmt::format("{:.2e}", m.tip.residual[k])
                                     : std::string("-"));
    o += "\n";
  }
  o += fmt::format("  {:>4} {:>8}  {:>7} {:>7} {:>7} {:>7}", "", "", "", "", "", "rank G");
  for (const auto& m : c.models) o += fmt::format(" {:>9}", fmt::format("{} of {}", m.tip.rank, m.tip.num_responses));
  o += "\n";
  for (size_t i = 0; i < c.models.size(); ++i) o += fmt::format("  [{}] {}\n", i + 1, c.models[i].label);
  o += "  (rank-1: sigma_2 / sigma_1 of the mode's residue block, 0 for a pure rank-one pattern)\n";
  if (EveryChainSpansAll(c))
    o += fmt::format(
        "  every chain's G has rank {0}: it spans every direction at P and reproduces every measured pattern\n"
        "  exactly, so this step cannot discriminate between these chains (the fits can)\n",
        c.models.front().tip.num_responses);
  else
    for (const auto& m : c.models)
      o +=
          m.tip.spans_all
              ? fmt::format("  {}: G has full rank and reproduces every pattern exactly (no discrimination)\n", m.label)
              : fmt::format("  {}: G has rank {} and cannot produce every direction at P: worst residual {:.1f} %\n",
                            m.label, m.tip.rank, 100 * m.tip.worst_residual);
  return o;
}

std::string CompareResultText(const CompareRun& run) {
  const Comparison& c = *run.comparison;
  const FitData& d = *run.data;
  std::string o;
  o += fmt::format("identify compare: {} chains against {}\n", c.models.size(), run.frf_path);
  o += fmt::format("data: {} channels ({}), {} lines {:.4g}-{:.4g} Hz; {} measured modes\n", d.num_channels(),
                   ChannelList(d), d.num_lines(), d.band_lo_hz, d.band_hi_hz, d.modes.size());
  for (const auto& n : d.notes) o += "  note: " + n + "\n";
  if (run.patterns_only) return o + "\n" + TipPatternsText(run);
  o += RankingText(c);
  o += MisfitTablesText(c, d);
  o += "\nhow the ranking was made:\n" + WrappedParagraphs(RuleParagraphs(run));
  o += FindingsText(c);
  o += "\n" + TipPatternsText(run);
  o += fmt::format("\ntime: {:.2f} s on {} threads ({:.1f} s of CPU)\n", c.seconds, c.threads, c.cpu_seconds);
  return o;
}

namespace {

json TipResidualsJson(const ModelComparison& m) {
  json a = json::array();
  for (double v : m.tip.residual) a.push_back(NumberOrNull(v));
  return a;
}

// The criteria of one ranked chain: misfit, AIC and BIC (and their differences to the smallest),
// the held-out fits and the test against the reference.
void AddCriteriaJson(const Comparison& c, const RankedModel& r, json* e) {
  const ModelComparison& m = c.models[static_cast<size_t>(r.index)];
  const double aic0 = MinOf(c, &InformationCriteria::aic), bic0 = MinOf(c, &InformationCriteria::bic);
  const bool has = m.fit.ok() && m.criteria.rss > 0;
  (*e)["misfit"] = has ? json(m.fit.misfit_total) : json(nullptr);
  json ch = json::object();
  for (const auto& cm : m.fit.channels) ch[cm.name] = cm.relative_rms;
  (*e)["misfit_channels"] = ch;
  (*e)["aic"] = has ? NumberOrNull(m.criteria.aic) : json(nullptr);
  (*e)["bic"] = has ? NumberOrNull(m.criteria.bic) : json(nullptr);
  (*e)["delta_aic"] = has ? NumberOrNull(m.criteria.aic - aic0) : json(nullptr);
  (*e)["delta_bic"] = has ? NumberOrNull(m.criteria.bic - bic0) : json(nullptr);
  (*e)["log_likelihood"] = has ? NumberOrNull(m.criteria.log_likelihood) : json(nullptr);
  (*e)["rss"] = has ? NumberOrNull(m.criteria.rss) : json(nullptr);
  const bool ho = has && !m.heldout.empty();
  (*e)["heldout_misfit"] = ho ? json(m.heldout_misfit) : json(nullptr);
  (*e)["heldout_loss"] = ho ? json(m.heldout_loss) : json(nullptr);
  json cuts = json::array();
  for (const auto& h : m.heldout)
    cuts.push_back({{"cut", c.splits[static_cast<size_t>(h.split)].name},
                    {"ok", h.ok},
                    {"converged", h.converged},
                    {"misfit", h.misfit},
                    {"chi2", h.chi2},
                    {"seconds", h.seconds}});
  (*e)["heldout"] = cuts;
  if (ho && c.ranking.heldout && r.index != c.ranking.reference)
    (*e)["vs_reference"] = {{"loss_ratio", NumberOrNull(r.vs_best.ratio)},
                            {"t", NumberOrNull(r.vs_best.t)},
                            {"p_value", NumberOrNull(r.vs_best.p_value)},
                            {"cuts", r.vs_best.cuts},
                            {"worse_cuts", r.vs_best.worse_cuts}};
  else
    (*e)["vs_reference"] = nullptr;
}

// One entry of the "ranking" array.
json RankedModelJson(const CompareRun& run, const RankedModel& r, int rank) {
  const ModelComparison& m = run.comparison->models[static_cast<size_t>(r.index)];
  json e;
  e["rank"] = rank;
  e["model"] = run.model_paths[static_cast<size_t>(r.index)];
  e["label"] = m.label;
  e["name"] = m.model.name;
  e["parameters"] = m.parameters;
  e["ok"] = m.fit.ok();
  e["converged"] = m.fit.converged();
  AddCriteriaJson(*run.comparison, r, &e);
  e["tier"] = TierName(r.tier);
  e["verdict"] = Verdict(run.comparison->ranking, r);
  e["identifiable"] = m.identifiable;
  e["not_identifiable"] = m.not_identifiable;
  e["worst_interval"] = {{"parameter", m.worst_parameter.empty() ? json(nullptr) : json(m.worst_parameter)},
                         {"factor", NumberOrNull(m.worst_factor)}};
  e["identifiability"] = m.fit.identifiability;
  e["starts"] = {{"total", m.fit.starts_total}, {"reached_best", m.fit.starts_reached_best}, {"share", m.start_share}};
  e["unpaired_modes"] = m.unpaired_modes;
  json params = json::array();
  for (const auto& p : m.fit.parameters)
    params.push_back({{"name", p.name},
                      {"value", p.value},
                      {"unit", p.unit},
                      {"ci95", {NumberOrNull(p.ci95_lo), NumberOrNull(p.ci95_hi)}},
                      {"identifiable", p.identifiable},
                      {"at_bound", p.at_bound}});
  e["fitted_parameters"] = params;
  e["tip_pattern"] = {{"rank", m.tip.rank}, {"spans_all", m.tip.spans_all}, {"residuals", TipResidualsJson(m)}};
  e["warnings"] = m.fit.warnings;
  e["seconds"] = m.seconds;
  return e;
}

// How the ranking was made: the residuals' correlation, the test's level and reference.
json StatisticsJson(const CompareRun& run) {
  const Comparison& c = *run.comparison;
  json autocorrelation = json::array();
  for (size_t k = 0; k < c.correlation.autocorrelation.size() && k <= kAutocorrelationLags; ++k)
    autocorrelation.push_back(c.correlation.autocorrelation[k]);
  return {{"residuals", c.correlation.n},
          {"effective_residuals", c.correlation.n_eff},
          {"tau_lines", c.correlation.tau},
          {"autocorrelation", autocorrelation},
          {"correlated_lags", c.correlation.correlated_lags},
          {"effective_channels", c.correlation.effective_channels},
          {"channel_factor", c.correlation.channel_factor},
          {"correlation_model",
           c.correlation_model >= 0 ? json(c.models[static_cast<size_t>(c.correlation_model)].label) : json(nullptr)},
          {"alpha", run.options.alpha},
          {"heldout_test", c.ranking.heldout},
          {"reference",
           c.ranking.reference >= 0 ? json(c.models[static_cast<size_t>(c.ranking.reference)].label) : json(nullptr)}};
}

json SplitsJson(const Comparison& c) {
  json splits = json::array();
  for (const auto& s : c.splits)
    splits.push_back({{"name", s.name},
                      {"kind", s.kind == SplitKind::kExcitation ? "excitation" : "band"},
                      {"band_hz", {s.lo_hz, s.hi_hz}},
                      {"fit_lines", s.fit_lines.size()},
                      {"predicted_lines", s.predict_lines.size()},
                      {"fit_modes", s.fit_modes.size()}});
  return splits;
}

// Step (ii): the measured pattern of each mode, each chain's tip map against them.
json TipPatternsJson(const CompareRun& run) {
  const Comparison& c = *run.comparison;
  json modes = json::array();
  for (const auto& p : c.patterns) {
    json psi = json::array();
    for (Eigen::Index r = 0; r < p.psi.size(); ++r) psi.push_back({p.psi[r].real(), p.psi[r].imag()});
    modes.push_back({{"f_hz", p.f_hz},
                     {"zeta", p.zeta},
                     {"responses", Axes(p)},
                     {"psi_re_im", psi},
                     {"rank_one_ratio", p.rank_one_ratio}});
  }
  json chains = json::array();
  for (size_t i = 0; i < c.models.size(); ++i) {
    const auto& m = c.models[i];
    json sv = json::array();
    for (Eigen::Index k = 0; k < m.tip.singular_values.size(); ++k) sv.push_back(m.tip.singular_values[k]);
    chains.push_back({{"model", run.model_paths[i]},
                      {"label", m.label},
                      {"rank", m.tip.rank},
                      {"spans_all", m.tip.spans_all},
                      {"singular_values", sv},
                      {"residuals", TipResidualsJson(m)},
                      {"worst_residual", m.tip.worst_residual}});
  }
  return {{"modes", modes}, {"chains", chains}};
}

}  // namespace

json CompareResultJson(const CompareRun& run) {
  const Comparison& c = *run.comparison;
  const FitData& d = *run.data;
  json j;
  j["measurement"] = run.frf_path;
  j["band_hz"] = {d.band_lo_hz, d.band_hi_hz};
  json ranking = json::array();
  if (!run.patterns_only) {
    for (const RankedModel& r : c.ranking.order)
      ranking.push_back(RankedModelJson(run, r, static_cast<int>(ranking.size()) + 1));
  }
  j["ranking"] = ranking;
  j["recommendation"] = run.patterns_only ? json(nullptr) : json(c.ranking.recommendation);
  if (!run.patterns_only) {
    j["statistics"] = StatisticsJson(run);
    j["splits"] = SplitsJson(c);
  }
  j["tip_patterns"] = TipPatternsJson(run);
  j["notes"] = c.notes;
  j["seconds"] = c.seconds;
  j["cpu_seconds"] = c.cpu_seconds;
  j["threads"] = c.threads;
  return j;
}

namespace {

// The recommended chain's key figures and the recommendation.
void AddSummarySections(const CompareRun& run, json* doc) {
  const Comparison& c = *run.comparison;
  const ModelComparison& W = c.models[static_cast<size_t>(c.ranking.order.front().index)];
  std::vector<SummaryItem> items;
  items.push_back(
      {"recommended chain", W.label, "", W.identifiable ? ReportStatus::kOk : ReportStatus::kWarning, W.model.name});
  items.push_back({"its misfit", 100 * W.fit.misfit_total, "%", ReportStatus::kNone, ""});
  items.push_back({"its held-out misfit", W.heldout.empty() ? json("-") : json(100 * W.heldout_misfit), "%",
                   ReportStatus::kNone, ""});
  items.push_back({"effective residuals", fmt::format("{:.0f} of {:.0f}", c.correlation.n_eff, c.correlation.n), "",
                   ReportStatus::kNone, ""});
  items.push_back({"time", c.seconds, "s", ReportStatus::kNone, ""});
  (*doc)["sections"].push_back(SummarySection("summary", "Summary", items));
  (*doc)["sections"].push_back(TextSection("recommendation", "Recommendation", {c.ranking.recommendation}));
}

ReportStatus TierStatus(RankTier tier) {
  return tier == RankTier::kSupported    ? ReportStatus::kOk
         : tier == RankTier::kNoEstimate ? ReportStatus::kError
                                         : ReportStatus::kWarning;
}

json RankingTable(const Comparison& c) {
  const double aic0 = MinOf(c, &InformationCriteria::aic), bic0 = MinOf(c, &InformationCriteria::bic);
  std::vector<std::vector<json>> rows;
  std::vector<std::string> status;
  int rank = 1;
  for (const RankedModel& r : c.ranking.order) {
    const ModelComparison& m = c.models[static_cast<size_t>(r.index)];
    const bool has = m.fit.ok() && m.criteria.rss > 0;
    rows.push_back({rank++, m.label, m.parameters, has ? NumberOrNull(100 * m.fit.misfit_total) : json(nullptr),
                    has && !m.heldout.empty() ? NumberOrNull(100 * m.heldout_misfit) : json(nullptr),
                    has && !m.heldout.empty() ? NumberOrNull(m.heldout_loss) : json(nullptr),
                    has ? NumberOrNull(m.criteria.aic - aic0) : json(nullptr),
                    has ? NumberOrNull(m.criteria.bic - bic0) : json(nullptr), Interval(m),
                    m.fit.ok() ? json(m.identifiable) : json(nullptr),
                    fmt::format("{}/{}", m.fit.starts_reached_best, m.fit.starts_total), Verdict(c.ranking, r)});
    status.push_back(ToString(TierStatus(r.tier)));
  }
  json table = TableSection("ranking", "Ranking",
                            {"rank", "chain", "parameters", "misfit [%]", "held-out misfit [%]", "held-out loss",
                             "dAIC", "dBIC", "worst 95 % interval", "identifiable", "starts at best", "verdict"},
                            rows, 3);
  table["row_status"] = status;
  table["description"] =
      "Best first. Misfit: relative RMS of H_fit - H_meas on the band, lines weighted by coherence. "
      "Held-out: the same for data each chain did not see in its held-out fits; held-out loss: the "
      "squared prediction error over the noise (1 = at the noise), geometric mean over the cuts. dAIC, "
      "dBIC: against the smallest.";
  return table;
}

json MisfitBars(const Comparison& c, const std::vector<std::string>& labels) {
  std::vector<double> misfit, heldout;
  for (const auto& m : c.models) {
    misfit.push_back(m.fit.ok() ? 100 * m.fit.misfit_total : NAN);
    heldout.push_back(m.fit.ok() && !m.heldout.empty() ? 100 * m.heldout_misfit : NAN);
  }
  std::vector<BarSeries> series = {{"in-sample misfit", misfit, {}}};
  if (!c.splits.empty()) series.push_back({"held-out misfit", heldout, {}});
  json bars = BarsSection("misfit-bars", "Misfit in sample and held out", labels, series, "misfit [%]",
                          c.ranking.order.front().index);
  bars["description"] = "A chain that fits better in sample but not held out is fitting noise.";
  return bars;
}

// Per chain, best first: the measured receptance on the fitted band and the chain's fit.
void AddChainFrfSections(const CompareRun& run, json* doc) {
  const Comparison& c = *run.comparison;
  const FitData& d = *run.data;
  for (size_t k = 0; k < c.ranking.order.size(); ++k) {
    const ModelComparison& m = c.models[static_cast<size_t>(c.ranking.order[k].index)];
    if (!m.fit.ok()) continue;
    const Eigen::MatrixXcd H = FittedReceptance(m.fit.fitted_model, d, m.fit.values);
    if (H.size() == 0) continue;
    std::vector<FrfOverlayChannel> channels;
    for (int ch = 0; ch < d.num_channels(); ++ch) {
      const FitChannel& fc = d.channels[static_cast<size_t>(ch)];
      FrfOverlayChannel oc;
      oc.name = fc.name;
      oc.curves.push_back({"measured", CurveRole::kMeasured, fc.H, {}});
      oc.curves.push_back({m.label, CurveRole::kFitted, H.col(ch), {}});
      oc.coherence = fc.coherence;
      channels.push_back(oc);
    }
    json sec = FrfOverlaySection(fmt::format("frf-{}", k + 1),
                                 fmt::format("Receptance at P: measured and {} (rank {})", m.label, k + 1), d.f_hz,
                                 channels, "m/N", {d.band_lo_hz, d.band_hi_hz});
    sec["nav_title"] = fmt::format("FRF [{}] {}", k + 1, m.label);
    sec["description"] = fmt::format(
        "Fitted band only (the lines every chain was fitted on). In-sample misfit {}, "
        "held-out misfit {}; {}.",
        Percent(m.fit.misfit_total), m.heldout.empty() ? "-" : Percent(m.heldout_misfit),
        Verdict(c.ranking, c.ranking.order[k]));
    (*doc)["sections"].push_back(sec);
  }
}

// A table of one row per chain: its label, then cell(chain, k) under each column k.
template <typename Cell>
json ChainTable(const std::string& id, const std::string& title, const Comparison& c,
                const std::vector<std::string>& columns, Cell cell) {
  std::vector<std::string> cols = {"chain"};
  for (const auto& name : columns) cols.push_back(name + " [%]");
  std::vector<std::vector<json>> rows;
  for (const auto& m : c.models) {
    std::vector<json> row = {m.label};
    for (size_t k = 0; k < columns.size(); ++k) row.push_back(cell(m, k));
    rows.push_back(row);
  }
  return TableSection(id, title, cols, rows, 3);
}

// Misfit per channel (in sample) and per cut (held out).
void AddMisfitTables(const CompareRun& run, json* doc) {
  const Comparison& c = *run.comparison;
  std::vector<std::string> channels;
  for (const auto& ch : run.data->channels) channels.push_back(ch.name);
  (*doc)["sections"].push_back(
      ChainTable("channels", "Misfit per channel (in sample)", c, channels, [](const ModelComparison& m, size_t k) {
        return m.fit.ok() && k < m.fit.channels.size() ? NumberOrNull(100 * m.fit.channels[k].relative_rms)
                                                       : json(nullptr);
      }));
  if (c.splits.empty()) return;
  std::vector<std::string> cuts;
  for (const auto& s : c.splits) cuts.push_back(s.name);
  json t = ChainTable("heldout", "Held-out misfit per cut", c, cuts, [](const ModelComparison& m, size_t s) {
    return s < m.heldout.size() && m.heldout[s].ok ? NumberOrNull(100 * m.heldout[s].misfit) : json(nullptr);
  });
  t["description"] = "Each cut: the chain refitted without these data (warm-started from its full fit) predicts them.";
  (*doc)["sections"].push_back(t);
}

// The fitted parameters of chain i with their intervals and bounds.
json ChainParametersSection(const ModelComparison& m, size_t i) {
  std::vector<ParameterRow> prow;
  const auto params = ListParameters(m.model);
  for (const auto& p : m.fit.parameters) {
    ParameterRow pr;
    pr.name = p.name;
    pr.value = p.value;
    pr.unit = p.unit;
    if (std::isfinite(p.ci95_lo) && std::isfinite(p.ci95_hi)) pr.lo = p.ci95_lo, pr.hi = p.ci95_hi;
    pr.start = p.start;
    const int q = FindParameter(params, p.name);
    if (q >= 0)
      pr.lower = params[static_cast<size_t>(q)].spec.lower, pr.upper = params[static_cast<size_t>(q)].spec.upper;
    pr.identifiable = p.identifiable;
    if (p.at_bound) pr.note = "at a bound";
    prow.push_back(pr);
  }
  json sec = ParametersSection(fmt::format("parameters-{}", i + 1), "Parameters: " + m.label, prow);
  sec["nav_title"] = fmt::format("Parameters [{}]", i + 1);
  std::string desc = m.identifiable ? "Every parameter identifiable." : "Not identifiable: ";
  for (size_t k = 0; k < m.not_identifiable.size(); ++k) desc += (k ? ", " : "") + m.not_identifiable[k];
  if (!m.identifiable) desc += ".";
  for (const auto& s : m.fit.identifiability) desc += " " + s + ".";
  sec["description"] = desc;
  return sec;
}

// The sections of the fits: summary, ranking, misfits, each chain's FRFs and parameters.
void AddFitSections(const CompareRun& run, const std::vector<std::string>& labels, json* doc) {
  const Comparison& c = *run.comparison;
  AddSummarySections(run, doc);
  (*doc)["sections"].push_back(RankingTable(c));
  (*doc)["sections"].push_back(MisfitBars(c, labels));
  AddChainFrfSections(run, doc);
  AddMisfitTables(run, doc);
  for (size_t i = 0; i < c.models.size(); ++i) {
    if (c.models[i].fit.ok()) (*doc)["sections"].push_back(ChainParametersSection(c.models[i], i));
  }
  (*doc)["sections"].push_back(TextSection("statistics", "How the ranking was made", RuleParagraphs(run)));
}

json TipPatternsTable(const Comparison& c, const std::vector<std::string>& labels) {
  std::vector<std::string> cols = {"mode", "f [Hz]", "|psi_x|", "|psi_y|", "|psi_z|", "rank-1 ratio"};
  for (const auto& l : labels) cols.push_back(l + " residual");
  std::vector<std::vector<json>> rows;
  for (size_t k = 0; k < c.patterns.size(); ++k) {
    const MeasuredTipPattern& p = c.patterns[k];
    const auto mag = PsiMagnitudes(p);
    std::vector<json> row = {static_cast<int>(k + 1), p.f_hz,
                             NumberOrNull(mag[0]),    NumberOrNull(mag[1]),
                             NumberOrNull(mag[2]),    p.excitations > 1 ? json(p.rank_one_ratio) : json(nullptr)};
    for (const auto& m : c.models)
      row.push_back(k < m.tip.residual.size() ? NumberOrNull(m.tip.residual[k]) : json(nullptr));
    rows.push_back(row);
  }
  std::vector<json> rank_row = {"rank of G", nullptr, nullptr, nullptr, nullptr, nullptr};
  for (const auto& m : c.models) rank_row.push_back(fmt::format("{} of {}", m.tip.rank, m.tip.num_responses));
  rows.push_back(rank_row);
  json t = TableSection("tip-patterns", "Step (ii): tip patterns", cols, rows, 3);
  t["nav_title"] = "Step (ii)";
  std::string desc =
      "The paper's step (ii): the measured displacement direction psi of each mode at P (rank-one factor of its "
      "residue block, from the modal estimate) and, for each chain, the share |psi - G X| / |psi| its tip map G "
      "cannot reproduce, X = G^+ psi by least squares through the SVD of G (eqs. 3-4). ";
  if (EveryChainSpansAll(c))
    desc +=
        "Every chain's G has full rank here: it spans every direction at P and reproduces every pattern "
        "exactly, so this step does not discriminate between these chains; the fits do.";
  else
    for (const auto& m : c.models)
      desc += m.tip.spans_all ? m.label + ": full rank, every pattern reproduced exactly (no discrimination). "
                              : fmt::format(
                                    "{}: G of rank {} cannot produce every direction at P (worst residual "
                                    "{:.1f} %). ",
                                    m.label, m.tip.rank, 100 * m.tip.worst_residual);
  t["description"] = desc;
  return t;
}

// Step (ii): the table, and the bars of the worst residual when some chain cannot reproduce
// every pattern.
void AddTipPatternSections(const Comparison& c, const std::vector<std::string>& labels, json* doc) {
  (*doc)["sections"].push_back(TipPatternsTable(c, labels));
  if (EveryChainSpansAll(c)) return;
  std::vector<double> worst;
  for (const auto& m : c.models) worst.push_back(100 * m.tip.worst_residual);
  (*doc)["sections"].push_back(BarsSection("tip-bars", "Step (ii): worst pattern residual", labels,
                                           {{"worst residual", worst, {}}}, "residual [%]"));
}

}  // namespace

json CompareReportDocument(const CompareRun& run) {
  const Comparison& c = *run.comparison;
  const FitData& d = *run.data;
  json doc = NewReportDocument(
      run.patterns_only ? "Kinematic chains: step (ii), tip patterns" : "Comparison of kinematic chains", run.command,
      {{"measurement", run.frf_path},
       {"chains", fmt::format("{}", c.models.size())},
       {"band", fmt::format("{:.4g}-{:.4g} Hz", d.band_lo_hz, d.band_hi_hz)}});
  std::vector<std::string> labels;
  for (const auto& m : c.models) labels.push_back(m.label);
  if (!run.patterns_only && !c.ranking.order.empty()) AddFitSections(run, labels, &doc);
  if (!c.patterns.empty()) AddTipPatternSections(c, labels, &doc);
  doc["sections"].push_back(TextSection("output", "Text output", {}, CompareResultText(run)));
  SetNavTitles(&doc, {{"misfit-bars", "Misfit bars"},
                      {"channels", "Per channel"},
                      {"heldout", "Per cut"},
                      {"statistics", "Statistics"},
                      {"recommendation", "Recommendation"},
                      {"output", "Text output"}});
  return doc;
}

}  // namespace identify
