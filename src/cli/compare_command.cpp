// identify compare MODEL_A.json MODEL_B.json ... FRF_FILE [--json] [-o OUT_DIR] [--report PATH.html]: fits each
// kinematic chain to the same measurement and ranks them (compare/compare.hpp), with the
// paper's step (ii) (tip patterns) beside; --patterns-only gives step (ii) alone, without fits.
#include <fmt/format.h>

#include <filesystem>
#include <set>

#include "cli/command.hpp"
#include "cli/command_inputs.hpp"
#include "cli/options.hpp"
#include "identify/cli/cli.hpp"
#include "identify/common/atomic_file.hpp"
#include "identify/common/progress.hpp"
#include "identify/compare/compare.hpp"
#include "identify/dynamics/mbk.hpp"
#include "identify/estimation/modal_estimation.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"
#include "identify/report/compare_report.hpp"

namespace identify::cli {
namespace {

namespace fs = std::filesystem;

/// Two positions closer than this [m] are the same point.
constexpr double kSamePosition = 1e-9;

// Labels for the tables: the file stems, or the paths where two stems are the same.
std::vector<std::string> Labels(const std::vector<std::string>& paths) {
  std::vector<std::string> labels;
  std::set<std::string> stems, repeated;
  for (const auto& p : paths) {
    const std::string s = fs::path(p).stem().string();
    if (!stems.insert(s).second) repeated.insert(s);
  }
  for (const auto& p : paths) {
    const std::string s = fs::path(p).stem().string();
    labels.push_back(repeated.count(s) ? p : s);
  }
  return labels;
}

// Where two models describe different machines (bodies, masses, points), in words; empty if not.
std::string MachineDifference(const ChainModel& a, const ChainModel& b) {
  if (a.bodies.size() != b.bodies.size()) return fmt::format("{} bodies against {}", b.bodies.size(), a.bodies.size());
  for (size_t i = 0; i < a.bodies.size(); ++i) {
    const RigidBody &x = a.bodies[i], &y = b.bodies[i];
    if (x.name != y.name || x.parent != y.parent) return "body " + y.name + " is not body " + x.name;
    if (std::abs(x.mass - y.mass) > 1e-9 * x.mass || (x.cog - y.cog).norm() > 1e-9 ||
        (x.inertia - y.inertia).norm() > 1e-9 * x.inertia.norm())
      return "body " + y.name + " has another mass, centre of gravity or inertia";
  }
  return "";
}

// The model files, each checked at its start values and measured at the same point as the first.
std::vector<ChainModel> LoadModels(const std::vector<std::string>& paths, Diagnostics* diagnostics,
                                   std::vector<FitRecord>* records) {
  std::vector<ChainModel> models;
  for (const auto& p : paths) {
    FitRecord record;
    auto m = LoadChainModel(p, diagnostics, &record);
    if (!m) continue;
    models.push_back(std::move(*m));
    records->push_back(std::move(record));
  }
  if (diagnostics->has_errors() || models.size() != paths.size()) throw InputError(*diagnostics);
  for (size_t i = 0; i < models.size(); ++i) {
    const ChainModel& m = models[i];
    CheckedStartMbk(m, paths[i]);
    const Eigen::Vector3d p0 = models[0].point(models[0].measurement_point).position;
    const Eigen::Vector3d pi = m.point(m.measurement_point).position;
    if ((p0 - pi).norm() > kSamePosition)
      throw InputError(paths[i], 0, "measurement_point",
                       fmt::format("the measurement point is at ({:g}, {:g}, {:g}) m, but in {} at ({:g}, {:g}, "
                                   "{:g}) m: the chains must describe the same measurement",
                                   pi.x(), pi.y(), pi.z(), paths[0], p0.x(), p0.y(), p0.z()));
  }
  return models;
}

// Notes where a chain describes another machine than the first, or asks for other data.
void AddModelNotes(const std::vector<ChainModel>& models, const std::vector<FitRecord>& records,
                   const std::vector<std::string>& labels, Comparison* comparison) {
  for (size_t i = 1; i < models.size(); ++i) {
    const std::string diff = MachineDifference(models[0], models[i]);
    if (!diff.empty())
      comparison->notes.push_back(
          fmt::format("{} describes another machine than {} ({}): the comparison is of the "
                      "models, not only of the chains",
                      labels[i], labels[0], diff));
    const FitSettings &a = records[0].settings, &b = records[i].settings;
    if (a.band_lo_hz != b.band_lo_hz || a.band_hi_hz != b.band_hi_hz || a.channel_weights != b.channel_weights)
      comparison->notes.push_back(
          fmt::format("{} asks for another band or channel weights than {}: every chain is "
                      "fitted on the data of the first",
                      labels[i], labels[0]));
    if (a.weight_frequency != b.weight_frequency || a.weight_damping != b.weight_damping ||
        a.weight_receptance != b.weight_receptance || a.weight_residue != b.weight_residue)
      comparison->notes.push_back(
          fmt::format("{} asks for other objective weights than {}: every chain is fitted "
                      "with the weights of the first",
                      labels[i], labels[0]));
  }
}

class CompareCommand : public Command {
 public:
  void AddOptions(CLI::App& app) override {
    app.add_option("FILES", files_, "Two or more model files (identify-model/1 JSON), then the measured FRF file")
        ->required();
    // As `identify fit` and `identify diagnose`, but the folder is optional: the ranking table is
    // the answer, the files are for keeping it.
    app.add_option("-o,--out", out_dir_, "Output folder: comparison.json (the --json document) and report.html");
    AddReportOptions(app, &report_path_, &no_report_,
                     "HTML report path (default OUT_DIR/report.html; without -o: no report)");
    app.add_option("--starts", options_.fit.starts, "Starts of each chain's multistart fit")
        ->capture_default_str()
        ->check(CLI::Range(1, 100000));
    AddNominalBlowsFlag(app, &options_.fit);
    app.add_option("--seed", options_.fit.seed, "Seed of the start design")->capture_default_str();
    app.add_option("--threads", options_.fit.threads, "Worker threads of the whole comparison (0: all cores)")
        ->capture_default_str()
        ->check(CLI::Range(0, 1024));
    app.add_option("--band", band_,
                   "Fitted band LO:HI in Hz (default: the first model's fit.band_hz, else from the coherence)");
    app.add_option("--channel-weight", channel_weights_, "Channel weight rho_w as NAME=VALUE, e.g. Hzx=0 (repeatable)");
    app.add_option("--folds", options_.max_band_folds, "Most frequency-band folds of the held-out test (0: none)")
        ->capture_default_str()
        ->check(CLI::Range(0, 64));
    app.add_option("--alpha", options_.alpha, "One-sided significance level of the held-out test")
        ->capture_default_str()
        ->check(CLI::Range(1e-6, 0.49));
    app.add_flag("--no-heldout", no_heldout_, "No held-out fits (in-sample statistics only; faster)");
    app.add_flag("--patterns-only", patterns_only_, "Step (ii) alone: the tip patterns, no fits");
  }

  int Run(CliIo& io) override {
    CheckOptions();
    const std::vector<std::string> model_paths(files_.begin(), files_.end() - 1);
    const std::string frf_path = files_.back();
    const fs::path json_path = out_dir_.empty() ? fs::path() : fs::path(out_dir_) / "comparison.json";
    const fs::path report_path = no_report_              ? fs::path()
                                 : !report_path_.empty() ? fs::path(report_path_)
                                 : out_dir_.empty()      ? fs::path()
                                                         : fs::path(out_dir_) / "report.html";
    {
      const std::vector<fs::path> inputs(files_.begin(), files_.end());
      if (!json_path.empty()) RefuseOverwritingInputs(json_path, inputs, "-o");
      if (!report_path.empty()) RefuseOverwritingInputs(report_path, inputs, report_path_.empty() ? "-o" : "--report");
    }
    if (!report_path_.empty()) RequireHtmlReport();

    // Inputs first: a bad file costs nothing.
    InputFindings findings;
    std::vector<FitRecord> records;
    const std::vector<ChainModel> models = LoadModels(model_paths, &findings.model, &records);
    const FrfData measured = ReadReceptance(frf_path, &findings.measurement);
    findings.Print(io);
    // One data set for every chain (the first model file's band, channel weights and objective
    // weights): a comparison on different data or objectives would compare those.
    FitDataOptions data_options = ParseFitDataOptions(band_, channel_weights_);
    data_options.settings = records[0].settings;
    Diagnostics fit_diagnostics;
    auto prepared = PrepareFitData(measured, models[0], data_options, &fit_diagnostics);
    FitData data = ValueOrThrow(std::move(prepared), fit_diagnostics);
    if (!io.json)
      for (const auto& w : WarningTexts(fit_diagnostics)) io.err << w << "\n";

    Progress progress(io.interactive);
    const ModalEstimate estimate = EstimateAndAttachModes(measured, &data, &progress, options_.fit.threads);

    const std::vector<std::string> labels = Labels(model_paths);
    Comparison comparison = patterns_only_ ? CompareTipPatterns(models, labels, data)
                                           : CompareModels(models, labels, data, options_, &progress);
    AddModelNotes(models, records, labels, &comparison);

    CompareRun run;
    run.model_paths = model_paths;
    run.frf_path = frf_path;
    run.command = "identify compare";
    for (const auto& f : files_) run.command += " " + f;
    run.data = &data;
    run.comparison = &comparison;
    run.options = options_;
    run.patterns_only = patterns_only_;

    const nlohmann::json j = CompareResultJson(run);
    CommandOutputs outputs;
    if (!json_path.empty()) outputs.Add(json_path, j.dump(2) + "\n");
    if (!report_path.empty()) outputs.AddReport(report_path, [&] { return CompareReportDocument(run); });
    outputs.Commit();
    if (io.json) {
      nlohmann::json jj = j;
      std::vector<std::string> warnings = findings.Warnings();
      for (auto& w : WarningTexts(fit_diagnostics)) warnings.push_back(std::move(w));
      jj["warnings"] = warnings;
      jj["written"] = outputs.written();
      for (const auto& n : outputs.notes()) jj["notes"].push_back(n);
      io.PrintJson(jj);
    } else {
      io.out << CompareResultText(run);
      outputs.Print(io);
    }
    if (patterns_only_) return kExitSuccess;
    const bool any = !comparison.ranking.order.empty() &&
                     comparison.models[static_cast<size_t>(comparison.ranking.order.front().index)].fit.ok();
    return any ? kExitSuccess : kExitNumericalFailure;
  }

 private:
  // The files and options that contradict each other or the comparison.
  void CheckOptions() {
    if (files_.size() < 3)
      throw InputError("", 0, "FILES",
                       fmt::format("expected two or more model files and then the FRF file, found {} file{}",
                                   files_.size(), files_.size() == 1 ? "" : "s"));
    if (!no_heldout_ && options_.max_band_folds == 1)
      throw InputError("", 0, "--folds", "--folds 1 leaves nothing to fit: expected 0 (no band folds) or at least 2");
    options_.heldout = !no_heldout_;
    if (const std::string problem = options_.Validate(); !problem.empty()) throw InputError("", 0, "", problem);
    if (no_report_ && !report_path_.empty())
      throw InputError("", 0, "--report", "--report and --no-report contradict each other");
  }

  std::vector<std::string> files_, channel_weights_;
  std::string out_dir_, report_path_, band_;
  bool no_heldout_ = false, patterns_only_ = false, no_report_ = false;
  CompareOptions options_;
};

}  // namespace

std::unique_ptr<Command> MakeCompareCommand() { return std::make_unique<CompareCommand>(); }

}  // namespace identify::cli
