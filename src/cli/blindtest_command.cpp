// identify blindtest MODEL.json [--trials N] [--seed S] [--json]: the diagnosis checked on data
// whose effect is withheld from it (diagnose/blindtest.hpp): confusion matrix, detection and
// accuracy against effect size, false alarms on data without effect.
#include <fmt/format.h>

#include "cli/command.hpp"
#include "cli/command_inputs.hpp"
#include "cli/options.hpp"
#include "identify/cli/cli.hpp"
#include "identify/common/progress.hpp"
#include "identify/diagnose/blindtest.hpp"
#include "identify/model/model_io.hpp"

namespace identify::cli {
namespace {

std::string Percent(int num, int den) { return den > 0 ? fmt::format("{:.0f} %", 100.0 * num / den) : "-"; }

std::string SizeTable(const char* what, const std::vector<SizeBin>& bins, int decimals) {
  std::string o = fmt::format("  {:>16} {:>7} {:>9} {:>9}\n", what, "trials", "detected", "named");
  for (const SizeBin& b : bins)
    o += fmt::format("  {:>16} {:>7} {:>9} {:>9}\n",
                     b.hi > 1e299 ? fmt::format(">= {:.{}f} %", 100 * b.lo, decimals)
                                  : fmt::format("{:.{}f}-{:.{}f} %", 100 * b.lo, decimals, 100 * b.hi, decimals),
                     b.trials, Percent(b.detected, b.trials), Percent(b.correct, b.trials));
  return o;
}

nlohmann::json SizeBinsJson(const std::vector<SizeBin>& bins) {
  auto share = [](int a, int b) {
    return b > 0 ? nlohmann::json(static_cast<double>(a) / b) : nlohmann::json(nullptr);
  };
  nlohmann::json out = nlohmann::json::array();
  for (const SizeBin& b : bins)
    out.push_back({{"size_lo", b.lo},
                   {"size_hi", b.hi > 1e299 ? nlohmann::json(nullptr) : nlohmann::json(b.hi)},
                   {"trials", b.trials},
                   {"detection_rate", share(b.detected, b.trials)},
                   {"top1_accuracy", share(b.correct, b.trials)}});
  return out;
}

std::string BlindTestText(const std::string& model_path, const BlindTestResult& r, const BlindTestSummary& s) {
  std::string o = fmt::format("identify blindtest: {} trials on {} ({} classes, taking turns)\n\n", r.trials.size(),
                              model_path, r.classes.size());
  o += "confusion matrix (rows: the withheld effect; columns: what the diagnosis named):\n";
  o += fmt::format("  {:<20}", "");
  for (size_t j = 0; j < s.named_classes.size(); ++j) o += fmt::format(" {:>4}", j + 1);
  o += "\n";
  for (int i = 0; i < s.confusion.rows(); ++i) {
    o += fmt::format("  {:<20}", r.classes[static_cast<size_t>(i)]);
    for (int j = 0; j < s.confusion.cols(); ++j)
      o += fmt::format(" {:>4}", s.confusion(i, j) ? std::to_string(s.confusion(i, j)) : ".");
    o += "\n";
  }
  o += "  columns:";
  for (size_t j = 0; j < s.named_classes.size(); ++j) o += fmt::format(" {}={}", j + 1, s.named_classes[j]);
  o += "\n\n";
  o += fmt::format("top-1 accuracy: {} of {} effect trials ({}); placed right as well: {}\n", s.correct,
                   s.effect_trials, Percent(s.correct, s.effect_trials), Percent(s.placed, s.effect_trials));
  o += fmt::format("  effects of size >= {:.1f} % (as large as those of the effects datasets): {} of {} ({})\n",
                   100 * s.large_from, s.large_correct, s.large_trials, Percent(s.large_correct, s.large_trials));
  o += fmt::format(
      "  effects of identifiable size >= {:.2f} % (the part no parameter of the model takes up, as large as "
      "the effects datasets' named effects): {} of {} ({})\n",
      100 * s.identifiable_from, s.identifiable_correct, s.identifiable_trials,
      Percent(s.identifiable_correct, s.identifiable_trials));
  o += fmt::format("false alarms on data without effect: {} of {} ({})\n\n", s.false_alarms, s.none_trials,
                   Percent(s.false_alarms, s.none_trials));
  o += "against the effect's size (noise-free normalised RMS receptance difference it makes):\n";
  o += SizeTable("size", s.bins, 0);
  o += "against its identifiable size (the same difference to the model's best noise-free fit):\n";
  o += SizeTable("identifiable", s.identifiable_bins, 1);
  o += "\nmisnamed trials:\n";
  int shown = 0;
  for (const BlindTrial& t : r.trials)
    if (!t.correct && shown++ < 30)
      o += fmt::format("  #{:<4} {} ({}, size {:.1f} %, identifiable {:.2f} %) -> {}{}{}\n", t.index, t.withheld.truth,
                       t.withheld.location, 100 * t.withheld.size, 100 * t.withheld.identifiable_size, t.named,
                       t.named_location.empty() ? "" : " (" + t.named_location + ")",
                       t.error.empty() ? "" : ": " + t.error);
  if (shown == 0) o += "  none\n";
  o += fmt::format("\ntime: {:.1f} s\n", r.seconds);
  return o;
}

nlohmann::json BlindTestJson(const BlindTestResult& r, const BlindTestSummary& s) {
  nlohmann::json j;
  j["classes"] = r.classes;
  j["named_classes"] = s.named_classes;
  nlohmann::json m = nlohmann::json::array();
  for (int i = 0; i < s.confusion.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int k = 0; k < s.confusion.cols(); ++k) row.push_back(s.confusion(i, k));
    m.push_back(row);
  }
  j["confusion"] = m;
  auto share = [](int a, int b) {
    return b > 0 ? nlohmann::json(static_cast<double>(a) / b) : nlohmann::json(nullptr);
  };
  j["top1_accuracy"] = share(s.correct, s.effect_trials);
  j["placement_accuracy"] = share(s.placed, s.effect_trials);
  j["large"] = {{"size_from", s.large_from},
                {"trials", s.large_trials},
                {"top1_accuracy", share(s.large_correct, s.large_trials)}};
  j["false_alarm_rate"] = share(s.false_alarms, s.none_trials);
  j["none_trials"] = s.none_trials;
  j["effect_trials"] = s.effect_trials;
  j["by_size"] = SizeBinsJson(s.bins);
  j["identifiable"] = {{"size_from", s.identifiable_from},
                       {"trials", s.identifiable_trials},
                       {"top1_accuracy", share(s.identifiable_correct, s.identifiable_trials)}};
  j["by_identifiable_size"] = SizeBinsJson(s.identifiable_bins);
  nlohmann::json trials = nlohmann::json::array();
  for (const BlindTrial& t : r.trials) {
    nlohmann::json values = nlohmann::json::object();
    for (const auto& [name, v] : t.withheld.values) values[name] = v;
    trials.push_back({{"truth", t.withheld.truth},
                      {"location", t.withheld.location},
                      {"values", values},
                      {"size", t.withheld.size},
                      {"identifiable_size", t.withheld.identifiable_size},
                      {"verdict", t.verdict},
                      {"named", t.named},
                      {"named_location", t.named_location},
                      {"correct", t.correct},
                      {"placed", t.placed},
                      {"gap_ratio", t.gap_ratio},
                      {"strongest", t.strongest},
                      {"strongest_gain_over_need", t.strongest_gain_over_need},
                      {"strongest_reduction", t.strongest_reduction},
                      {"seconds", t.seconds},
                      {"error", t.error}});
  }
  j["trials"] = trials;
  j["seconds"] = r.seconds;
  return j;
}

class BlindtestCommand : public Command {
 public:
  void AddOptions(CLI::App& app) override {
    AddModelArgument(app, &model_path_);
    app.add_option("--trials", options_.trials, "Number of trials (classes take turns)")
        ->capture_default_str()
        ->check(CLI::Range(1, 100000));
    app.add_option("--seed", options_.seed, "Seed of the effects and the noise")->capture_default_str();
    app.add_option("--effects", effects_,
                   "Only these effect classes, comma separated (default: all; 'none' is always one)");
    app.add_option("--starts", options_.diagnosis.fit.starts, "Starts of each diagnosis's base fit")
        ->capture_default_str();
    app.add_option("--large-from", large_from_,
                   "Size from which an effect counts as large as those of the effects datasets (smallest there: 6.3 %)")
        ->capture_default_str();
    app.add_option("--identifiable-from", identifiable_from_,
                   "Identifiable size from which an effect counts as large as those of the effects datasets (the "
                   "smallest of their named effects' identifiable sizes: 1.3 %, window_bias)")
        ->capture_default_str();
    app.add_option("--threads", options_.threads, "Trials in parallel (0: all cores)")->capture_default_str();
  }

  int Run(CliIo& io) override {
    Diagnostics diagnostics;
    FitRecord record;
    const ChainModel model = LoadModel(model_path_, &diagnostics, &record);
    options_.data.settings = record.settings;
    if (!effects_.empty()) options_.kinds = ParseEffectKinds(effects_, "--effects");
    Progress progress(io.interactive);
    const BlindTestResult result = RunBlindTest(model, options_, &progress);
    const BlindTestSummary summary = SummariseBlindTest(result, large_from_, identifiable_from_);
    if (io.json)
      io.PrintJson(BlindTestJson(result, summary));
    else
      io.out << BlindTestText(model_path_, result, summary);
    return kExitSuccess;
  }

 private:
  std::string model_path_, effects_;
  double large_from_ = 0.06;
  double identifiable_from_ = 0.013;
  BlindTestOptions options_;
};

}  // namespace

std::unique_ptr<Command> MakeBlindtestCommand() { return std::make_unique<BlindtestCommand>(); }

}  // namespace identify::cli
