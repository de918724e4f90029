#include "identify/report/diagnose_report.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "identify/report/html_report.hpp"

namespace identify {
namespace {

nlohmann::json GapJson(const GapBreakdown& g) {
  nlohmann::json channels = nlohmann::json::object();
  for (size_t c = 0; c < g.channel_names.size(); ++c) channels[g.channel_names[c]] = g.channel_share[c];
  nlohmann::json bands = nlohmann::json::array();
  for (const auto& b : g.bands)
    bands.push_back({{"f_lo", b.f_lo_hz},
                     {"f_hi", b.f_hi_hz},
                     {"label", b.label},
                     {"share", b.share},
                     {"mode", b.mode >= 0 ? nlohmann::json(b.mode) : nlohmann::json(nullptr)}});
  return {{"total", g.total},
          {"model_chi2", g.model_chi2},
          {"reference_chi2", g.reference_chi2},
          {"noise_floor", g.noise_floor},
          {"noise_correlation_factor", g.noise_correlation_factor},
          {"residuals", g.residuals},
          {"channels", channels},
          {"bands", bands}};
}

nlohmann::json ModesJson(const GapBreakdown& g) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& m : g.modes) {
    nlohmann::json j{{"status", ToString(m.status)}};
    if (m.measured >= 0) j["f_hz_measured"] = m.f_measured, j["zeta_measured"] = m.zeta_measured;
    if (m.model_pole >= 0) j["f_hz_model"] = m.f_model, j["zeta_model"] = m.zeta_model;
    if (m.status == ModeMatch::kMatched) {
      j["f_error"] = m.f_model / m.f_measured - 1;
      j["zeta_error"] = m.zeta_model / m.zeta_measured - 1;
      j["residue_amplitude_error"] = m.amplitude_error;
      j["residue_mac"] = m.mac;
    }
    j["share"] = m.share;
    out.push_back(j);
  }
  return out;
}

nlohmann::json EffectJson(const EffectScore& e) {
  nlohmann::json size = nlohmann::json::object();
  for (const auto& p : e.size) size[p.name] = {{"value", p.value}, {"ci95", {p.ci95_lo, p.ci95_hi}}, {"unit", p.unit}};
  return {{"effect", EffectName(e.kind)},
          {"location", e.location},
          {"extra_parameters", e.extra_parameters},
          {"gap_before", e.gap_before},
          {"gap_after", e.gap_after},
          {"reduction", e.reduction},
          {"heldout", e.heldout},
          {"heldout_gain", e.heldout_gain},
          {"threshold", e.threshold},
          {"information", e.information},
          {"significant", e.significant},
          {"fitted", e.ok},
          {"refitted", e.refitted},
          {"from_other_optimum", e.from_other_optimum},
          {"size", size},
          {"identifiable_size", e.identifiable_size},
          {"share", e.share},
          {"equivalent", e.equivalent},
          {"indistinguishable", e.indistinguishable}};
}

std::string GapText(const GapBreakdown& g, int max_bands) {
  std::string o;
  o += fmt::format(
      "  gap {:.4g} (model misfit {:.4g} against the modal estimate's {:.4g}, less {:.4g} that its extra "
      "parameters take from the noise{}; {} residuals)\n",
      g.total, g.model_chi2, g.reference_chi2, g.noise_floor,
      g.noise_correlation_factor > 1.005
          ? fmt::format(" ({:.2f} times as much as from white noise: it is correlated between lines)",
                        g.noise_correlation_factor)
          : "",
      g.residuals);
  std::vector<size_t> order(g.channel_names.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return g.channel_share[a] > g.channel_share[b]; });
  o += "  by channel:";
  for (size_t i : order) o += fmt::format(" {} {:.0f} %", g.channel_names[i], 100 * g.channel_share[i]);
  o += "\n  by band:";
  std::vector<GapBand> bands = g.bands;
  std::sort(bands.begin(), bands.end(), [](const GapBand& a, const GapBand& b) { return a.share > b.share; });
  for (int i = 0; i < static_cast<int>(bands.size()) && i < max_bands; ++i)
    if (bands[static_cast<size_t>(i)].share >= 0.005)
      o += fmt::format("\n    {:<34} {:>5.1f} %", bands[static_cast<size_t>(i)].label,
                       100 * bands[static_cast<size_t>(i)].share);
  return o + "\n";
}

nlohmann::json DisturbancesJson(const Diagnosis& d) {
  nlohmann::json out = nlohmann::json::array();
  for (const Disturbance& z : d.disturbances) {
    nlohmann::json j{{"kind", ToString(z.kind)},
                     {"f_hz", z.f_hz},
                     {"harmonics_hz", z.harmonics_hz},
                     {"channels", z.channels},
                     {"excess", z.excess}};
    if (z.kind == DisturbanceKind::kDoubleHit) {
      j["delay_s"] = z.delay_s;
      j["ripple"] = {z.ripple.real(), z.ripple.imag()};
      j["excitation"] = std::string(1, "xyz"[z.excitation]);
    }
    if (z.kind == DisturbanceKind::kAmplitudeDependence) {
      j["excitation"] = std::string(1, "xyz"[z.excitation]);
      j["frequency_scatter"] = z.frequency_scatter;
    }
    out.push_back(std::move(j));
  }
  return out;
}

std::string EffectLabel(const EffectScore& e) { return fmt::format("{} ({})", EffectName(e.kind), e.location); }

std::string HarmonicsText(const Disturbance& z) {
  std::string h;
  for (double f : z.harmonics_hz) h += fmt::format("{}{:.1f}", h.empty() ? "" : ", ", f);
  return h.empty() ? "" : " (harmonics " + h + " Hz)";
}

std::string ChannelList(const Disturbance& z) {
  std::string channels;
  for (const std::string& c : z.channels) channels += (channels.empty() ? "" : ", ") + c;
  return channels;
}

// One disturbance in the user's terms: what it is and where (a clipped sensor by its channels: it
// has no frequency).
std::string DisturbanceSummary(const Disturbance& z) {
  if (z.kind == DisturbanceKind::kClipping) return fmt::format("{} in {}", ToString(z.kind), ChannelList(z));
  if (z.kind == DisturbanceKind::kDoubleHit)
    return fmt::format("{} along {}, the second blow {:.1f} ms after the first", ToString(z.kind), "xyz"[z.excitation],
                       1e3 * z.delay_s);
  if (z.kind == DisturbanceKind::kAmplitudeDependence)
    return fmt::format("{} of the mode at {:.1f} Hz", ToString(z.kind), z.f_hz);
  return fmt::format("{} at {:.1f} Hz{}", ToString(z.kind), z.f_hz, HarmonicsText(z));
}

// What a disturbance's `excess` measures, with it (and, for a line, where it stands out).
std::string DisturbanceEvidence(const Disturbance& z) {
  if (z.kind == DisturbanceKind::kClipping)
    return fmt::format("not linear in the force (its measure {:.3g})", z.excess);
  if (z.kind == DisturbanceKind::kDoubleHit)
    return fmt::format(
        "the force window cut it off: a ripple of {:.1f} % every {:.1f} Hz in {}, divided out of them before the fit",
        100 * z.excess, z.f_hz, ChannelList(z));
  if (z.kind == DisturbanceKind::kAmplitudeDependence)
    return fmt::format(
        "the coherence over its half-power band falls to {:.3f} (median) in {}, beyond what the blow's scatter and "
        "the noise give: its frequency moves by {:.2f} % (RMS) from blow to blow, as where a joint it strains is "
        "softer under a harder blow (friction, micro-slip), which no linear model holds; its lines stay in the fit, "
        "which takes the blows' mean",
        1 - z.excess, ChannelList(z), 100 * z.frequency_scatter);
  return fmt::format("incoherent power {:.3g} times its surroundings in {}", z.excess, ChannelList(z));
}

// The disturbances found in the data, and whether they move the fit.
std::string DisturbanceText(const Diagnosis& d) {
  if (d.disturbances.empty()) return "0. the test: no disturbance found in the data\n\n";
  const bool amplitude_only = OnlyAmplitudeDependence(d.disturbances);
  std::string o = amplitude_only ? "0. the test: not linear in the force (the machine's, not the test's; nothing "
                                   "of it set aside from the fit)\n"
                                 : "0. the test: disturbed (not the machine's linear structure; the lines and "
                                   "channels it spoils are set aside from the fit)\n";
  for (const Disturbance& z : d.disturbances)
    o += fmt::format("  {}: {}\n", DisturbanceSummary(z), DisturbanceEvidence(z));
  const bool ripple = std::any_of(d.disturbances.begin(), d.disturbances.end(),
                                  [](const Disturbance& z) { return z.kind == DisturbanceKind::kDoubleHit; });
  if (amplitude_only) return o + "\n";  // nothing set aside: nothing to move the fit
  o += fmt::format(
      "  with those lines fitted too{}, the parameters move by at most {:.2f} of their 95 % half-intervals: "
      "the fit is {}\n\n",
      ripple ? " and the ripple left in" : "", d.disturbance_fit_shift,
      d.disturbance_fit_shift < 1 ? "not affected" : "affected");
  return o;
}

// Section 3 of the text: each added effect, its share of the gap and its size.
std::string AddedEffectsText(const Diagnosis& d) {
  std::string o = "\n3. how far it shrinks (effects in the order they were added):\n";
  for (const EffectScore& e : d.added) {
    o += fmt::format("  + {}: gap -> {:.4g}, {:.0f} % of the gap removed by it ({:.0f} % so far)\n", EffectLabel(e),
                     e.gap_after, 100 * e.share, 100 * e.reduction);
    auto list = [](const std::vector<std::string>& names) {
      std::string l;
      for (const std::string& n : names) l += (l.empty() ? "" : ", ") + n;
      return l;
    };
    if (!e.equivalent.empty()) o += "    the same model under other names: " + list(e.equivalent) + "\n";
    if (!e.indistinguishable.empty())
      o += "    other physics the data cannot tell apart from it: " + list(e.indistinguishable) + "\n";
    o += "    size (95 % interval):\n";
    for (const auto& p : e.size)
      o += fmt::format("      {:<28} {:>12.5g} [{:.4g}, {:.4g}] {}\n", p.name, p.value, p.ci95_lo, p.ci95_hi, p.unit);
    o += fmt::format(
        "      it changes {:.2f} % of the receptance (RMS, noise-free) beyond what the model without it takes up from "
        "its fit to the data\n",
        100 * e.identifiable_size);
  }
  return o + "  where the rest lies:\n" + GapText(d.gap_after, 3);
}

}  // namespace

std::string DiagnosisText(const DiagnoseRun& run) {
  const Diagnosis& d = *run.diagnosis;
  std::string o;
  o += fmt::format("identify diagnose: {} ({}) against {}\n", run.model->name, run.model_path, run.frf_path);
  o += fmt::format("base fit: misfit {:.2f} % (relative RMS), {} of {} starts at the best optimum\n\n",
                   100 * d.base.misfit_total, d.base.starts_reached_best, d.base.starts_total);
  o += DisturbanceText(d);
  o += "1. where the gap lies (largest shares first):\n" + GapText(d.gap, 6);
  o += "  by mode:\n";
  o += fmt::format("    {:<8} {:>9} {:>9} {:>8} {:>8} {:>9} {:>6} {:>6}\n", "status", "f meas", "f model", "df [%]",
                   "dzeta[%]", "|R| [%]", "MAC", "share");
  for (const auto& m : d.gap.modes) {
    if (m.status == ModeMatch::kMatched)
      o += fmt::format("    {:<8} {:>9.2f} {:>9.2f} {:>+8.2f} {:>+8.1f} {:>+9.1f} {:>6.3f} {:>5.0f}%\n",
                       ToString(m.status), m.f_measured, m.f_model, 100 * (m.f_model / m.f_measured - 1),
                       100 * (m.zeta_model / m.zeta_measured - 1), 100 * m.amplitude_error, m.mac, 100 * m.share);
    else if (m.status == ModeMatch::kMissing)
      o += fmt::format("    {:<8} {:>9.2f} {:>9} {:>8} {:>8} {:>9} {:>6} {:>5.0f}%\n", ToString(m.status), m.f_measured,
                       "-", "", "", "", "", 100 * m.share);
    else
      o += fmt::format("    {:<8} {:>9} {:>9.2f}\n", ToString(m.status), "-", m.f_model);
  }
  o += "\n2. which effect (refitted from the fit, scored on held-out lines):\n";
  o += fmt::format("    {:<20} {:<28} {:>4} {:>10} {:>10} {:>10} {}\n", "effect", "location", "+par", "gap after",
                   "reduction", "gain/need", "");
  int shown = 0;
  for (const auto& e : d.candidates) {
    if (!e.ok || shown >= 12) continue;
    ++shown;
    const std::string gain = !e.refitted ? std::string("look")
                             : std::isfinite(e.heldout_gain) && e.threshold > 0
                                 ? fmt::format("{:.3g}", e.heldout_gain / e.threshold)
                                 : std::string("-");
    o += fmt::format("    {:<20} {:<28} {:>4} {:>10.4g} {:>9.1f}% {:>10} {}\n", EffectName(e.kind), e.location,
                     e.extra_parameters, e.gap_after, 100 * e.reduction, gain, e.significant ? "significant" : "");
  }
  o += fmt::format(
      "    ({} candidates tried; gain/need: held-out gain over the significance margin; -: removes too little of the "
      "gap to be scored on held-out lines; look: left after a first look at every other line, its gap there not "
      "among the lowest)\n",
      d.candidates.size());
  if (!d.added.empty()) o += AddedEffectsText(d);
  o += fmt::format("\n4. verdict: {}\n  {}\n", ToString(d.verdict), VerdictSentence(d));
  o += fmt::format("time: {:.2f} s\n", d.seconds);
  return o;
}

namespace {

std::string TopBand(const GapBreakdown& g) {
  const GapBand* top = nullptr;
  for (const auto& b : g.bands)
    if (!top || b.share > top->share) top = &b;
  return top ? fmt::format("{} ({:.0f} % of it)", top->label, 100 * top->share) : std::string("-");
}

std::string WithSecondEffect(const Diagnosis& d) {
  if (d.added.size() < 2) return "";
  std::string more;
  for (size_t i = 1; i < d.added.size(); ++i)
    more += (i > 1 ? (i + 1 == d.added.size() ? " and " : ", ") : "") + EffectLabel(d.added[i]);
  return fmt::format("; with {} as well, {:.0f} % of the gap is removed", more, 100 * d.added.back().reduction);
}

std::string DisturbanceSentence(const Diagnosis& d) {
  if (d.disturbances.empty()) return "";
  std::string o, modes;
  for (const Disturbance& z : d.disturbances)
    if (z.kind == DisturbanceKind::kAmplitudeDependence)
      modes += fmt::format("{}{:.1f} Hz (by {:.2f} %)", modes.empty() ? "" : ", ", z.f_hz, 100 * z.frequency_scatter);
    else
      o += (o.empty() ? "" : "; ") + DisturbanceSummary(z);
  if (!o.empty())
    o = fmt::format("the test was disturbed: {}, not a mode of the machine (the fit {})", o,
                    d.disturbance_fit_shift < 1 ? "is not affected" : "is affected");
  if (!modes.empty())
    o += fmt::format(
        "{}the machine is not linear in the force: the mode{} at {} move{} from blow to blow, as where a joint is "
        "softer under a harder blow (amplitude_dependence)",
        o.empty() ? "" : "; ", modes.find(',') == std::string::npos ? "" : "s", modes,
        modes.find(',') == std::string::npos ? "s" : "");
  return o;
}

std::string WithDisturbance(const Diagnosis& d) { return d.disturbances.empty() ? "" : "; " + DisturbanceSentence(d); }

std::string EffectSentence(const Diagnosis& d) {
  const EffectScore& e = d.candidates[static_cast<size_t>(d.verdict_effect)];
  if (e.evidence == Evidence::kHeader)
    return fmt::format(
               "{} ({}): the measurement's header declares it, and the data agree (held-out misfit {:+.3g} with it); "
               "the FRFs alone can hardly tell it from joint damping, which absorbs it in a model without it; it "
               "removes {:.0f} % of the gap",
               EffectName(e.kind), e.location, -e.heldout_gain, 100 * e.reduction) +
           (d.verdict_effect == 0 ? WithSecondEffect(d) : "") + WithDisturbance(d);
  if (!(d.gap.total > 0))  // no gap to the modal estimate: the effect shows against the model alone
    return fmt::format(
               "{} ({}) is in the data although the modal estimate fits them no better than the base model (gap 0 "
               "against it): adding it improves the held-out misfit by {:.3g} (needs {:.3g} to count)",
               EffectName(e.kind), e.location, e.heldout_gain, e.threshold) +
           WithDisturbance(d);
  return fmt::format(
             "{} ({}) explains the gap: adding it removes {:.0f} % of it and improves the held-out misfit by {:.3g} "
             "(needs {:.3g} to count)",
             EffectName(e.kind), e.location, 100 * e.reduction, e.heldout_gain, e.threshold) +
         WithSecondEffect(d) + WithDisturbance(d);
}

}  // namespace

std::string VerdictSentence(const Diagnosis& d) {
  switch (d.verdict) {
    case Verdict::kEffect: return EffectSentence(d);
    case Verdict::kUnexplained: {
      if (!d.base.ok()) return "the model could not be fitted at all, so no effect can be tested";
      const EffectScore* best = d.candidates.empty() ? nullptr : &d.candidates.front();
      return fmt::format("a significant gap remains that no candidate explains{}; it lies mostly in {}{}",
                         best && best->significant
                             ? fmt::format(" (the best, {} at {}, removes only {:.0f} %)", EffectName(best->kind),
                                           best->location, 100 * best->reduction)
                             : "",
                         TopBand(d.gap_after), WithDisturbance(d));
    }
    case Verdict::kDisturbance:
      if (AnyAmplitudeDependence(d.disturbances))
        return DisturbanceSentence(d) +
               fmt::format(
                   "; no structural candidate explains what the linear fit leaves (gap {:.3g}, {:.1f} % of the modal "
                   "estimate's misfit)",
                   d.gap.total, d.gap.reference_chi2 > 0 ? 100 * d.gap.total / d.gap.reference_chi2 : 0.0);
      return DisturbanceSentence(d) + fmt::format(
                                          "; with its lines set aside, no candidate improves the held-out misfit "
                                          "beyond what noise explains (gap {:.3g}, {:.1f} % of the modal estimate's "
                                          "misfit)",
                                          d.gap.total,
                                          d.gap.reference_chi2 > 0 ? 100 * d.gap.total / d.gap.reference_chi2 : 0.0);
    case Verdict::kNone:
      if (!d.estimate_failure.empty())
        return "the modal estimate found no mode in the band (" + d.estimate_failure +
               "), so the gap could not be measured against it and no candidate was scored: the diagnosis is empty, "
               "not a proof that the model is as good as the data";
      return fmt::format(
          "no candidate improves the held-out misfit beyond what noise explains: the model is as good as the data "
          "(gap {:.3g}, {:.1f} % of the modal estimate's misfit)",
          d.gap.total, d.gap.reference_chi2 > 0 ? 100 * d.gap.total / d.gap.reference_chi2 : 0.0);
  }
  return "";
}

nlohmann::json DiagnosisJson(const DiagnoseRun& run) {
  const Diagnosis& d = *run.diagnosis;
  nlohmann::json j = {{"model", run.model_path}, {"measurement", run.frf_path}};
  j["verdict"] = ToString(d.verdict);
  j["sentence"] = VerdictSentence(d);
  j["effects"] = nlohmann::json::array();  // the effects added, in order
  for (const auto& e : d.added) j["effects"].push_back(EffectJson(e));
  j["candidates"] = nlohmann::json::array();  // every candidate refitted, best first
  for (const auto& e : d.candidates)
    if (e.ok) j["candidates"].push_back(EffectJson(e));
  if (d.added.size() >= 2) j["best_two"] = EffectJson(d.added[1]);  // the first two together
  j["disturbances"] = DisturbancesJson(d);
  j["disturbance_fit_shift"] = d.disturbance_fit_shift;
  j["gap"] = GapJson(d.gap);
  j["gap_after"] = GapJson(d.gap_after);
  j["modes"] = ModesJson(d.gap);
  j["base_fit"] = {{"misfit", d.base.misfit_total},
                   {"starts", {{"total", d.base.starts_total}, {"reached_best", d.base.starts_reached_best}}}};
  j["heldout_base"] = d.heldout_base;
  j["seconds"] = d.seconds;
  return j;
}

namespace {

/// The candidates shown in the report: the first of the ranking.
constexpr size_t kCandidatesShown = 20;

void AddSummarySections(const DiagnoseRun& run, nlohmann::json* doc) {
  const Diagnosis& d = *run.diagnosis;
  std::vector<SummaryItem> items;
  items.push_back({"verdict", ToString(d.verdict), "",
                   d.verdict == Verdict::kNone ? ReportStatus::kOk : ReportStatus::kWarning,
                   ""});  // the sentence: beneath
  items.push_back({"gap", d.gap.total, "", ReportStatus::kNone, "standardised misfit beyond the modal estimate's"});
  if (!d.added.empty() && d.gap.total > 0)
    items.push_back(
        {"gap removed", 100 * d.added.back().reduction, "%", ReportStatus::kOk, EffectName(d.added.front().kind)});
  else if (!d.added.empty())  // no gap to the modal estimate to remove: the held-out gain decided
    items.push_back(
        {"held-out gain", d.added.front().heldout_gain, "", ReportStatus::kOk, EffectName(d.added.front().kind)});
  items.push_back({"time", d.seconds, "s", ReportStatus::kNone, ""});
  (*doc)["sections"].push_back(SummarySection("summary", "Summary", items));
  (*doc)["sections"].push_back(TextSection("verdict", "Verdict", {VerdictSentence(d)}));
}

// The gap map: channel x band.
nlohmann::json GapMapSection(const Diagnosis& d) {
  std::vector<std::string> band_labels;
  for (const auto& b : d.gap.bands) band_labels.push_back(b.label);
  nlohmann::json gap_map =
      HeatmapSection("gap-map", "Where the gap lies: share per channel and band [%]", d.gap.channel_names, band_labels,
                     100.0 * d.gap.map, HeatmapScale::kSequential, true);
  gap_map["nav_title"] = "Gap map";
  gap_map["colorbar_title"] = "share of the gap [%]";
  gap_map["x_title"] = "frequency band";
  gap_map["y_title"] = "channel";
  return gap_map;
}

// Candidates ranked by gap removed (the first of the ranking), the winner emphasised; then the
// held-out gain of the same candidates in the order of the ranking.
void AddCandidateSections(const Diagnosis& d, nlohmann::json* doc) {
  std::vector<const EffectScore*> shown;
  for (const auto& e : d.candidates)
    if (e.ok && shown.size() < kCandidatesShown) shown.push_back(&e);
  std::vector<const EffectScore*> by_removed = shown;
  std::stable_sort(by_removed.begin(), by_removed.end(),
                   [](const EffectScore* a, const EffectScore* b) { return a->reduction > b->reduction; });
  auto label = [](const EffectScore* e) { return std::string(EffectName(e->kind)) + " " + e->location; };
  std::vector<std::string> labels, ranking_labels;
  std::vector<double> removed, gain;
  int winner = -1;
  for (const EffectScore* e : by_removed) {
    if (e == shown.front()) winner = static_cast<int>(labels.size());
    labels.push_back(label(e));
    removed.push_back(100 * e->reduction);
  }
  for (const EffectScore* e : shown) {
    ranking_labels.push_back(label(e));
    gain.push_back(std::isfinite(e->heldout_gain) && e->threshold > 0 ? e->heldout_gain / e->threshold : 0.0);
  }
  nlohmann::json effects = BarsSection("effects", "Candidate effects ranked by gap removed [%]", labels,
                                       {{"gap removed", removed, {}}}, "gap removed [%]", winner, true);
  effects["nav_title"] = "Candidates";
  effects["description"] =
      "Share of the gap each candidate effect removes when it is added to the model and refitted; the winner of "
      "the ranking (held-out gain over its significance margin) is emphasised.";
  (*doc)["sections"].push_back(effects);
  nlohmann::json significance =
      BarsSection("significance", "Held-out gain over the significance margin (>1: significant)", ranking_labels,
                  {{"gain / margin", gain, {}}}, "gain / margin", ranking_labels.empty() ? -1 : 0, true);
  significance["nav_title"] = "Significance";
  significance["description"] = "In the order of the ranking (held-out gain minus the margin), best first.";
  (*doc)["sections"].push_back(significance);
}

// FRFs before and after the added effects (the winner's candidate refit when none was added);
// none when either model cannot be evaluated.
void AddBeforeAndAfterSection(const DiagnoseRun& run, nlohmann::json* doc) {
  const Diagnosis& d = *run.diagnosis;
  const EffectScore& b = d.added.empty() ? d.candidates.front() : d.added.back();
  const IdentificationProblem before(d.base.fitted_model, *run.data, {});
  const IdentificationProblem after(b.fitted, *run.data, {});
  FitWorkspace wb = before.MakeWorkspace(), wa = after.MakeWorkspace();
  const Eigen::VectorXd omega = 2.0 * std::numbers::pi * run.measured->freq_hz;
  if (!before.Evaluate(before.StartX(), &wb) || !after.Evaluate(after.StartX(), &wa)) return;
  const Eigen::MatrixXcd Hb = before.ModelReceptanceAt(wb, omega), Ha = after.ModelReceptanceAt(wa, omega);
  std::vector<FrfOverlayChannel> channels;
  for (int k = 0; k < run.data->num_channels(); ++k) {
    const int idx = run.measured->FindChannel(run.data->channels[static_cast<size_t>(k)].name);
    FrfOverlayChannel ch;
    ch.name = run.data->channels[static_cast<size_t>(k)].name;
    const FrfChannel& measured = run.measured->channels[static_cast<size_t>(idx)];
    ch.curves.push_back({"measured", CurveRole::kMeasured, measured.values, {}});
    ch.curves.push_back({"fitted model", CurveRole::kBefore, Hb.col(k), {}});
    ch.curves.push_back({std::string("with ") + EffectName(b.kind), CurveRole::kAfter, Ha.col(k), {}});
    ch.coherence = measured.coherence;
    channels.push_back(ch);
  }
  nlohmann::json frf =
      FrfOverlaySection("frf", std::string("Receptance before and after adding ") + EffectName(b.kind),
                        run.measured->freq_hz, channels, "m/N", {run.data->band_lo_hz, run.data->band_hi_hz});
  frf["nav_title"] = "FRFs";
  (*doc)["sections"].push_back(frf);
}

nlohmann::json ModesSection(const Diagnosis& d) {
  std::vector<std::vector<nlohmann::json>> rows;
  for (const auto& m : d.gap.modes)
    rows.push_back({ToString(m.status), m.measured >= 0 ? nlohmann::json(m.f_measured) : nlohmann::json(nullptr),
                    m.model_pole >= 0 ? nlohmann::json(m.f_model) : nlohmann::json(nullptr),
                    m.status == ModeMatch::kMatched ? nlohmann::json(100 * (m.f_model / m.f_measured - 1))
                                                    : nlohmann::json(nullptr),
                    m.status == ModeMatch::kMatched ? nlohmann::json(100 * m.amplitude_error) : nlohmann::json(nullptr),
                    m.status == ModeMatch::kMatched ? nlohmann::json(m.mac) : nlohmann::json(nullptr), 100 * m.share});
  nlohmann::json modes = TableSection(
      "modes", "Modes: matched, missing, extra",
      {"status", "f measured [Hz]", "f model [Hz]", "df [%]", "|R| error [%]", "MAC", "gap share [%]"}, rows);
  modes["nav_title"] = "Modes";
  return modes;
}

}  // namespace

nlohmann::json DiagnoseReportDocument(const DiagnoseRun& run) {
  const Diagnosis& d = *run.diagnosis;
  nlohmann::json doc =
      NewReportDocument("Diagnosis of " + run.model->name, run.command,
                        {{"model", run.model_path}, {"measurement", run.frf_path}, {"verdict", ToString(d.verdict)}});
  AddSummarySections(run, &doc);
  doc["sections"].push_back(GapMapSection(d));
  AddCandidateSections(d, &doc);
  if (!d.candidates.empty() && d.candidates.front().ok) AddBeforeAndAfterSection(run, &doc);
  doc["sections"].push_back(ModesSection(d));
  return doc;
}

}  // namespace identify
