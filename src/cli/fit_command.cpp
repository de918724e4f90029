// identify MODEL.json FRF_FILE [-o OUT_DIR] [--starts N] [--seed S] [--json]: the main job. Fits
// every free stiffness and damping of the model to the measured FRFs and writes the fitted model,
// the FRF overlays and the report.
#include <fmt/format.h>

#include <filesystem>

#include "cli/command.hpp"
#include "cli/command_inputs.hpp"
#include "cli/options.hpp"
#include "identify/cli/cli.hpp"
#include "identify/common/atomic_file.hpp"
#include "identify/common/progress.hpp"
#include "identify/estimation/modal_estimation.hpp"
#include "identify/fit/fit.hpp"
#include "identify/report/fit_report.hpp"

namespace identify::cli {
namespace {

namespace fs = std::filesystem;

// True if the two paths name the same file (or would, once written).
bool SamePath(const fs::path& a, const fs::path& b) {
  std::error_code ea, eb;
  const fs::path ca = fs::weakly_canonical(a, ea), cb = fs::weakly_canonical(b, eb);
  return ea || eb ? a.lexically_normal() == b.lexically_normal() : ca == cb;
}

// Where the fit writes: the fitted model and the FRF overlays in the output folder, the report
// there or at --report.
struct FitOutputPaths {
  fs::path fitted, csv, report;
};

class FitCommand : public Command {
 public:
  void AddOptions(CLI::App& app) override {
    files_.AddArguments(app, "Model file (identify-model/1 JSON; a fitted model works too)");
    app.add_option("-o,--out", out_dir_, "Output folder: fitted_model.json, frf_fit.csv, report.html")
        ->capture_default_str();
    app.add_option("--starts", options_.starts, "Number of starts of the multistart simplex")
        ->capture_default_str()
        ->check(CLI::Range(1, 100000));
    app.add_option("--max-evaluations", options_.simplex_max_evaluations,
                   "Simplex evaluations per start (0: 30 per free parameter)")
        ->capture_default_str()
        ->check(CLI::Range(0, 100000000));
    app.add_option("--max-iterations", options_.refine_max_iterations,
                   "Levenberg-Marquardt iterations of the final refinement; the fit reports no convergence when "
                   "they run out")
        ->capture_default_str()
        ->check(CLI::Range(1, 100000000));
    AddNominalBlowsFlag(app, &options_);
    app.add_option("--seed", options_.seed, "Seed of the space-filling start design")->capture_default_str();
    app.add_option("--spread", options_.start_spread_decades,
                   "Spread of the starts around the model's start values, decades each side (0: the whole box of "
                   "the bounds)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 20.0));
    app.add_option("--band", band_,
                   "Fitted band LO:HI in Hz (default: the model's fit.band_hz, else from the coherence)");
    app.add_option("--weights", weights_,
                   "Objective weights a1,a2,a3,a4 of frequency, damping, receptance and residue terms (default: the "
                   "model's fit.weights)");
    app.add_option("--channel-weight", channel_weights_, "Channel weight rho_w as NAME=VALUE, e.g. Hzx=0 (repeatable)");
    app.add_option("--threads", options_.threads, "Worker threads (0: all cores)")->capture_default_str();
    AddReportOptions(app, &report_path_, &no_report_);
  }

  int Run(CliIo& io) override {
    // Inputs first: a bad file or option costs nothing.
    const ModelAndMeasurement in = files_.Read(io);
    FitDataOptions data_options = ParseFitDataOptions(band_, channel_weights_);
    data_options.settings = in.record.settings;
    if (!weights_.empty()) {
      const auto w = ParseWeights(weights_, "--weights");
      options_.weights = ObjectiveWeights{w[0], w[1], w[2], w[3]};
    }
    const FitOutputPaths paths = CheckedOutputPaths();
    const std::vector<std::string> model_warnings = ModelWarnings(in.model);
    if (!io.json)
      for (const auto& w : model_warnings) io.err << files_.model << ": warning: " << w << "\n";

    Diagnostics fit_diagnostics;
    auto prepared = PrepareFitData(in.measured, in.model, data_options, &fit_diagnostics);
    FitData data = ValueOrThrow(std::move(prepared), fit_diagnostics);
    if (!io.json)
      for (const auto& w : WarningTexts(fit_diagnostics)) io.err << w << "\n";

    // The measured modes: the rational-fraction (pLSCF + LSFD) estimate of the same FRFs.
    Progress progress(io.interactive);
    const ModalEstimate estimate = EstimateAndAttachModes(in.measured, &data, &progress, options_.threads);

    const FitResult result = Identify(in.model, data, options_, &progress);

    FitRun run;
    run.model_path = files_.model;
    run.frf_path = files_.measurement;
    run.command = "identify " + files_.model + " " + files_.measurement;
    run.model = &in.model;
    run.measured = &in.measured;
    run.data = &data;
    run.estimate = &estimate;
    run.result = &result;
    run.options = options_;

    // The text is printed before writing, so that a failure to write does not lose the result of
    // a long fit.
    if (!io.json) io.out << FitResultText(run) << std::flush;
    CommandOutputs outputs;
    if (result.ok()) WriteOutputs(run, paths, &outputs);
    if (io.json) {
      std::vector<std::string> first = in.findings.Warnings();  // the readers', then the model's
      for (const auto& w : WarningTexts(fit_diagnostics)) first.push_back(w);
      for (const auto& w : model_warnings) first.push_back(w);
      PrintJson(io, run, first, outputs);
    } else {
      outputs.Print(io);
    }
    if (!result.ok()) return kExitNumericalFailure;
    return result.converged() ? kExitSuccess : kExitNumericalFailure;
  }

 private:
  // The output paths, none of them an input, the report none of the fit's other files.
  FitOutputPaths CheckedOutputPaths() const {
    const fs::path out(out_dir_);
    const FitOutputPaths paths{out / "fitted_model.json", out / "frf_fit.csv",
                               report_path_.empty() ? out / "report.html" : fs::path(report_path_)};
    const bool want_report = !no_report_;
    if (want_report && !report_path_.empty()) RequireHtmlReport();
    for (const auto& [path, option] : {std::pair{paths.fitted, std::string("-o")},
                                       {paths.csv, std::string("-o")},
                                       {paths.report, std::string("--report")}})
      RefuseOverwritingInputs(path, files_.Paths(), option);
    for (const fs::path& other : {paths.fitted, paths.csv})
      if (want_report && SamePath(paths.report, other))
        throw InputError("", 0, "--report",
                         "report path '" + paths.report.string() + "' is where the fit writes '" +
                             other.filename().string() + "'; choose another report path");
    return paths;
  }

  // What is wrong with the model at its start values (InputError), or doubtful (the warnings).
  std::vector<std::string> ModelWarnings(const ChainModel& model) const {
    std::vector<std::string> model_warnings;
    const Mbk start = CheckedStartMbk(model, files_.model);
    if (std::string w = MassMatrixWarning(model, start); !w.empty()) model_warnings.push_back(w);
    return model_warnings;
  }

  // The fitted model, the FRF overlays and the report, as one batch.
  void WriteOutputs(const FitRun& run, const FitOutputPaths& paths, CommandOutputs* outputs) const {
    outputs->Add(paths.fitted, FittedModelJson(run).dump(2) + "\n");
    outputs->Add(paths.csv, FitFrfCsv(run));
    if (!no_report_) outputs->AddReport(paths.report, [&] { return FitReportDocument(run); });
    outputs->Commit();
  }

  // The --json document: the fit's, with the inputs' warnings first, the files written and the
  // notes on those not written.
  static void PrintJson(const CliIo& io, const FitRun& run, const std::vector<std::string>& first,
                        const CommandOutputs& outputs) {
    nlohmann::json j = FitResultJson(run);
    for (auto w = first.rbegin(); w != first.rend(); ++w) j["warnings"].insert(j["warnings"].begin(), *w);
    j["written"] = outputs.written();
    j["notes"] = outputs.notes();
    io.PrintJson(j);
  }

  ModelAndMeasurementFiles files_;
  std::string out_dir_ = "identify_out", band_, weights_, report_path_;
  std::vector<std::string> channel_weights_;
  bool no_report_ = false;
  FitOptions options_;
};

}  // namespace

std::unique_ptr<Command> MakeFitCommand() { return std::make_unique<FitCommand>(); }

}  // namespace identify::cli
