// identify MODEL.json FRF_FILE [-o OUT_DIR] [--starts N] [--seed S] [--json]: the main job. Fits
// every free stiffness and damping of the model to the measured FRFs and writes the fitted model,
// the FRF overlays and the report.
#include <fmt/format.h>

#include <filesystem>

#include "cli/command.hpp"
#include "cli/options.hpp"
#include "identify/cli/cli.hpp"
#include "identify/common/atomic_file.hpp"
#include "identify/common/progress.hpp"
#include "identify/fit/fit.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/estimation/modal_estimation.hpp"
#include "identify/model/model_io.hpp"
#include "identify/report/fit_report.hpp"
#include "identify/report/html_report.hpp"

namespace identify::cli {
namespace {

namespace fs = std::filesystem;

class FitCommand : public Command {
 public:
  std::string name() const override { return "fit"; }
  std::string summary() const override { return "fit joint stiffness and damping to measured FRFs (the main job)"; }
  void AddOptions(CLI::App& app) override {
    app.add_option("MODEL", model_path_, "Model file (identify-model/1 JSON; a fitted model works too)")->required();
    app.add_option("FRF_FILE", frf_path_, "Measured FRFs (frf-csv/1 or universal file 58/58b)")->required();
    app.add_option("-o,--out", out_dir_, "Output folder: fitted_model.json, frf_fit.csv, report.html")
        ->capture_default_str();
    app.add_option("--starts", options_.starts, "Number of starts of the multistart simplex")->capture_default_str()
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
    app.add_flag("--nominal-blows{false}", options_.blow_directions,
                 "Take the hammer blows along their nominal directions (default: fit their mean tilt, blow_<b>_<c>)");
    app.add_option("--seed", options_.seed, "Seed of the space-filling start design")->capture_default_str();
    app.add_option("--spread", options_.start_spread_decades,
                   "Spread of the starts around the model's start values, decades each side (0: the whole box of "
                   "the bounds)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 20.0));
    app.add_option("--band", band_, "Fitted band LO:HI in Hz (default: the model's fit.band_hz, else from the coherence)");
    app.add_option("--weights", weights_,
                   "Objective weights a1,a2,a3,a4 of frequency, damping, receptance and residue terms (default: the "
                   "model's fit.weights)");
    app.add_option("--channel-weight", channel_weights_, "Channel weight rho_w as NAME=VALUE, e.g. Hzx=0 (repeatable)");
    app.add_option("--threads", options_.threads, "Worker threads (0: all cores)")->capture_default_str();
    app.add_option("--report", report_path_, "HTML report path (default OUT_DIR/report.html)");
    app.add_flag("--no-report", no_report_, "Do not write the HTML report");
  }

  int Run(CliIo& io) override {
    // Inputs first: a bad file or option costs nothing.
    Diagnostics diagnostics;
    FitRecord record;
    auto loaded_model = LoadChainModel(model_path_, &diagnostics, &record);
    const ChainModel model = ValueOrThrow(std::move(loaded_model), diagnostics);
    Diagnostics frf_diagnostics;
    auto read = ReadFrfFile(frf_path_, &frf_diagnostics);
    const FrfData measured = ToReceptance(ValueOrThrow(std::move(read), frf_diagnostics));
    if (!io.json) {
      for (const auto& d : diagnostics.items()) io.err << d.ToString() << "\n";
      for (const auto& d : frf_diagnostics.items())
        if (d.severity != Severity::kNote) io.err << d.ToString() << "\n";
    }
    FitDataOptions data_options;
    data_options.settings = record.settings;
    if (!band_.empty()) std::tie(data_options.band_lo_hz, data_options.band_hi_hz) = ParseBand(band_, "--band");
    for (const auto& cw : channel_weights_) data_options.channel_weights.push_back(ParseNamedValue(cw, "--channel-weight"));
    if (!weights_.empty()) {
      const auto w = ParseWeights(weights_, "--weights");
      options_.weights = ObjectiveWeights{w[0], w[1], w[2], w[3]};
    }
    const fs::path out(out_dir_);
    const fs::path fitted_path = out / "fitted_model.json", csv_path = out / "frf_fit.csv";
    const fs::path report_path = report_path_.empty() ? out / "report.html" : fs::path(report_path_);
    const bool want_report = !no_report_;
    if (want_report && !report_path_.empty() && !HtmlReportAvailable())
      throw InputError("", 0, "--report", HtmlReportUnavailableMessage());
    for (const auto& [path, option] :
         {std::pair{fitted_path, std::string("-o")}, {csv_path, std::string("-o")}, {report_path, std::string("--report")}})
      RefuseOverwritingInputs(path, {model_path_, frf_path_}, option);
    auto same_path = [](const fs::path& a, const fs::path& b) {
      std::error_code ea, eb;
      const fs::path ca = fs::weakly_canonical(a, ea), cb = fs::weakly_canonical(b, eb);
      return ea || eb ? a.lexically_normal() == b.lexically_normal() : ca == cb;
    };
    for (const fs::path& other : {fitted_path, csv_path})
      if (want_report && same_path(report_path, other))
        throw InputError("", 0, "--report",
                         "report path '" + report_path.string() + "' is where the fit writes '" +
                             other.filename().string() + "'; choose another report path");
    std::vector<std::string> model_warnings;
    {
      const Mbk start = AssembleMbk(model, ListParameters(model), StartValues(ListParameters(model)));
      const std::string problem = CheckMbk(model, start);
      if (!problem.empty()) throw InputError(model_path_, 0, "", problem);
      if (std::string w = MassMatrixWarning(model, start); !w.empty()) model_warnings.push_back(w);
    }
    if (!io.json)
      for (const auto& w : model_warnings) io.err << model_path_ << ": warning: " << w << "\n";

    Diagnostics fit_diagnostics;
    auto prepared = PrepareFitData(measured, model, data_options, &fit_diagnostics);
    FitData data = ValueOrThrow(std::move(prepared), fit_diagnostics);
    if (!io.json)
      for (const auto& w : WarningTexts(fit_diagnostics)) io.err << w << "\n";

    // The measured modes: the rational-fraction (pLSCF + LSFD) estimate of the same FRFs.
    Progress progress(io.interactive);
    const ModalEstimate estimate = EstimateAndAttachModes(measured, &data, &progress);

    const FitResult result = Identify(model, data, options_, &progress);

    FitRun run;
    run.model_path = model_path_;
    run.frf_path = frf_path_;
    run.command = "identify " + model_path_ + " " + frf_path_;
    run.model = &model;
    run.measured = &measured;
    run.data = &data;
    run.estimate = &estimate;
    run.result = &result;
    run.options = options_;

    // The outputs are one batch: all of them replace the previous run's, or (a full disk, an
    // interrupt) none does. The text is printed first, so that a failure to write does not lose
    // the result of a long fit.
    std::vector<std::string> written, notes;
    AtomicWriteBatch outputs;
    if (!io.json) io.out << FitResultText(run) << std::flush;
    if (result.ok()) {
      outputs.Add(fitted_path, FittedModelJson(run).dump(2) + "\n");
      written.push_back(fitted_path.string());
      outputs.Add(csv_path, FitFrfCsv(run));
      written.push_back(csv_path.string());
      if (want_report) {
        if (HtmlReportAvailable()) {
          outputs.Add(report_path, RenderHtmlReport(FitReportDocument(run)));
          written.push_back(report_path.string());
        } else {
          notes.push_back("no HTML report: " + HtmlReportUnavailableMessage());
        }
      }
      outputs.Commit();
    }
    if (io.json) {
      nlohmann::json j = FitResultJson(run);
      std::vector<std::string> first = WarningTexts(diagnostics);  // the readers', then the model's
      for (const auto& w : WarningTexts(frf_diagnostics)) first.push_back(w);
      for (const auto& w : WarningTexts(fit_diagnostics)) first.push_back(w);
      for (const auto& w : model_warnings) first.push_back(w);
      for (auto w = first.rbegin(); w != first.rend(); ++w) j["warnings"].insert(j["warnings"].begin(), *w);
      j["written"] = written;
      j["notes"] = notes;
      io.PrintJson(j);
    } else {
      if (!written.empty()) {
        io.out << "wrote:";
        for (const auto& w : written) io.out << " " << w;
        io.out << "\n";
      }
      for (const auto& n : notes) io.err << "note: " << n << "\n";
    }
    if (!result.ok()) return kExitNumericalFailure;
    return result.converged() ? kExitSuccess : kExitNumericalFailure;
  }

 private:
  std::string model_path_, frf_path_, out_dir_ = "identify_out", band_, weights_, report_path_;
  std::vector<std::string> channel_weights_;
  bool no_report_ = false;
  FitOptions options_;
};

}  // namespace

std::unique_ptr<Command> MakeFitCommand() { return std::make_unique<FitCommand>(); }

}  // namespace identify::cli
