// identify diagnose MODEL.json FRF_FILE [-o OUT_DIR] [--json]: where the fitted model misses the
// measurement, which unmodelled effect explains it, how far the gap shrinks once it is added.
#include <fmt/format.h>

#include <filesystem>
#include <sstream>

#include "cli/command.hpp"
#include "cli/options.hpp"
#include "identify/cli/cli.hpp"
#include "identify/common/atomic_file.hpp"
#include "identify/common/progress.hpp"
#include "identify/diagnose/diagnose.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/model/model_io.hpp"
#include "identify/report/diagnose_report.hpp"
#include "identify/report/html_report.hpp"

namespace identify::cli {
namespace {

namespace fs = std::filesystem;

class DiagnoseCommand : public Command {
 public:
  std::string name() const override { return "diagnose"; }
  std::string summary() const override {
    return "the sim-to-real gap: where the misfit lies, which unmodelled effect explains it";
  }
  void AddOptions(CLI::App& app) override {
    app.add_option("MODEL", model_path_, "Model file (identify-model/1 JSON)")->required();
    app.add_option("FRF_FILE", frf_path_, "Measured FRFs (frf-csv/1 or universal file 58/58b)")->required();
    app.add_option("-o,--out", out_dir_, "Output folder: diagnosis.json, the extended model, report.html")
        ->capture_default_str();
    app.add_option("--starts", options_.fit.starts, "Starts of the base fit's multistart")->capture_default_str();
    app.add_flag("--nominal-blows{false}", options_.fit.blow_directions,
                 "Take the hammer blows along their nominal directions (default: fit their mean tilt, blow_<b>_<c>)");
    app.add_option("--seed", options_.fit.seed, "Seed of the start design")->capture_default_str();
    app.add_option("--band", band_, "Fitted band LO:HI in Hz");
    app.add_option("--effects", effects_, "Only these effects, comma separated (default: all)");
    app.add_option("--significance", options_.significance,
                   "Held-out gain an effect needs, in noise units per parameter")
        ->capture_default_str();
    app.add_option("--threads", options_.threads, "Worker threads (0: all cores)")->capture_default_str();
    app.add_option("--report", report_path_, "HTML report path (default OUT_DIR/report.html)");
    app.add_flag("--no-report", no_report_, "Do not write the HTML report");
  }

  int Run(CliIo& io) override {
    Diagnostics diagnostics;
    FitRecord record;
    auto loaded = LoadChainModel(model_path_, &diagnostics, &record);
    const ChainModel model = ValueOrThrow(std::move(loaded), diagnostics);
    Diagnostics frf_diagnostics;
    auto read = ReadFrfFile(frf_path_, &frf_diagnostics);
    const FrfData measured = ToReceptance(ValueOrThrow(std::move(read), frf_diagnostics));
    std::vector<std::string> warnings = WarningTexts(diagnostics);
    for (auto& w : WarningTexts(frf_diagnostics)) warnings.push_back(std::move(w));
    if (!io.json) {
      for (const auto& d : diagnostics.items()) io.err << d.ToString() << "\n";
      for (const auto& d : frf_diagnostics.items())
        if (d.severity != Severity::kNote) io.err << d.ToString() << "\n";
    }
    FitDataOptions data_options;
    data_options.settings = record.settings;
    if (!band_.empty()) std::tie(data_options.band_lo_hz, data_options.band_hi_hz) = ParseBand(band_, "--band");
    if (!effects_.empty()) options_.kinds = ParseEffectKinds(effects_, "--effects");
    const fs::path out(out_dir_);
    const fs::path json_path = out / "diagnosis.json", model_out = out / "model_with_effect.json";
    const fs::path report_path = report_path_.empty() ? out / "report.html" : fs::path(report_path_);
    if (!no_report_ && !report_path_.empty() && !HtmlReportAvailable())
      throw InputError("", 0, "--report", HtmlReportUnavailableMessage());
    for (const auto& p : {json_path, model_out}) RefuseOverwritingInputs(p, {model_path_, frf_path_}, "-o");
    if (!no_report_)
      RefuseOverwritingInputs(report_path, {model_path_, frf_path_}, report_path_.empty() ? "-o" : "--report");

    Progress progress(io.interactive);
    FitData data;
    ModalEstimate estimate;
    const Diagnosis diagnosis = DiagnoseMeasurement(model, measured, data_options, options_, &progress, &data, &estimate);

    DiagnoseRun run{model_path_, frf_path_, "identify diagnose " + model_path_ + " " + frf_path_, &model, &measured,
                    &data, &estimate, &diagnosis};
    // One batch: all outputs replace the previous run's, or (a full disk, an interrupt) none does.
    std::vector<std::string> written, notes;
    AtomicWriteBatch outputs;
    const nlohmann::json j = DiagnosisJson(run);
    outputs.Add(json_path, j.dump(2) + "\n");
    written.push_back(json_path.string());
    if (diagnosis.verdict == Verdict::kEffect) {
      const ChainModel& m = diagnosis.verdict_effect == 0 && diagnosis.best_two
                                ? diagnosis.best_two->fitted
                                : diagnosis.effects[static_cast<size_t>(diagnosis.verdict_effect)].fitted;
      outputs.Add(model_out, ChainModelToJson(m, {record.settings, diagnosis.base.fitted_covariance}).dump(2) + "\n");
      written.push_back(model_out.string());
    }
    if (!no_report_) {
      if (HtmlReportAvailable()) {
        outputs.Add(report_path, RenderHtmlReport(DiagnoseReportDocument(run)));
        written.push_back(report_path.string());
      } else {
        notes.push_back("no HTML report: " + HtmlReportUnavailableMessage());
      }
    }
    outputs.Commit();
    if (io.json) {
      nlohmann::json jj = j;
      jj["warnings"] = warnings;
      jj["written"] = written;
      io.PrintJson(jj);
    } else {
      io.out << DiagnosisText(run);
      io.out << "wrote:";
      for (const auto& w : written) io.out << " " << w;
      io.out << "\n";
      for (const auto& n : notes) io.err << "note: " << n << "\n";
    }
    return diagnosis.base.ok() ? kExitSuccess : kExitNumericalFailure;
  }

 private:
  std::string model_path_, frf_path_, out_dir_ = "identify_diagnosis", band_, effects_, report_path_;
  bool no_report_ = false;
  DiagnosisOptions options_;
};

}  // namespace

std::unique_ptr<Command> MakeDiagnoseCommand() { return std::make_unique<DiagnoseCommand>(); }

}  // namespace identify::cli
