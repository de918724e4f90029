// identify diagnose MODEL.json FRF_FILE [-o OUT_DIR] [--json]: where the fitted model misses the
// measurement, which unmodelled effect explains it, how far the gap shrinks once it is added.
#include <fmt/format.h>

#include <filesystem>

#include "cli/command.hpp"
#include "cli/command_inputs.hpp"
#include "cli/options.hpp"
#include "identify/cli/cli.hpp"
#include "identify/common/atomic_file.hpp"
#include "identify/common/progress.hpp"
#include "identify/diagnose/diagnose.hpp"
#include "identify/model/model_io.hpp"
#include "identify/report/diagnose_report.hpp"

namespace identify::cli {
namespace {

namespace fs = std::filesystem;

class DiagnoseCommand : public Command {
 public:
  void AddOptions(CLI::App& app) override {
    files_.AddArguments(app);
    app.add_option("-o,--out", out_dir_, "Output folder: diagnosis.json, the extended model, report.html")
        ->capture_default_str();
    app.add_option("--starts", options_.fit.starts, "Starts of the base fit's multistart")->capture_default_str();
    AddNominalBlowsFlag(app, &options_.fit);
    app.add_option("--seed", options_.fit.seed, "Seed of the start design")->capture_default_str();
    app.add_option("--band", band_, "Fitted band LO:HI in Hz");
    app.add_option("--effects", effects_, "Only these effects, comma separated (default: all)");
    app.add_option("--significance", options_.significance,
                   "Held-out gain an effect needs, in noise units per parameter")
        ->capture_default_str();
    app.add_option("--threads", options_.threads, "Worker threads (0: all cores)")->capture_default_str();
    AddReportOptions(app, &report_path_, &no_report_);
  }

  int Run(CliIo& io) override {
    const ModelAndMeasurement in = files_.Read(io);
    FitDataOptions data_options = ParseFitDataOptions(band_, {});
    data_options.settings = in.record.settings;
    if (!effects_.empty()) options_.kinds = ParseEffectKinds(effects_, "--effects");
    const fs::path out(out_dir_);
    const fs::path json_path = out / "diagnosis.json", model_out = out / "model_with_effect.json";
    const fs::path report_path = report_path_.empty() ? out / "report.html" : fs::path(report_path_);
    if (!no_report_ && !report_path_.empty()) RequireHtmlReport();
    for (const auto& p : {json_path, model_out}) RefuseOverwritingInputs(p, files_.Paths(), "-o");
    if (!no_report_) RefuseOverwritingInputs(report_path, files_.Paths(), report_path_.empty() ? "-o" : "--report");

    Progress progress(io.interactive);
    FitData data;
    ModalEstimate estimate;
    const Diagnosis diagnosis =
        DiagnoseMeasurement(in.model, in.measured, data_options, options_, &progress, &data, &estimate);

    const std::string command = "identify diagnose " + files_.model + " " + files_.measurement;
    DiagnoseRun run{files_.model, files_.measurement, command, &in.model, &in.measured, &data, &estimate, &diagnosis};
    const nlohmann::json j = DiagnosisJson(run);
    CommandOutputs outputs;
    outputs.Add(json_path, j.dump(2) + "\n");
    if (diagnosis.verdict == Verdict::kEffect) {
      const ChainModel& m = diagnosis.verdict_effect == 0 && !diagnosis.added.empty()
                                ? diagnosis.added.back().fitted  // every effect added
                                : diagnosis.candidates[static_cast<size_t>(diagnosis.verdict_effect)].fitted;
      outputs.Add(model_out,
                  ChainModelToJson(m, {in.record.settings, diagnosis.base.fitted_covariance}).dump(2) + "\n");
    }
    if (!no_report_) outputs.AddReport(report_path, [&] { return DiagnoseReportDocument(run); });
    outputs.Commit();
    if (io.json) {
      nlohmann::json jj = j;
      jj["warnings"] = in.findings.Warnings();
      jj["written"] = outputs.written();
      io.PrintJson(jj);
    } else {
      io.out << DiagnosisText(run);
      outputs.Print(io);
    }
    return diagnosis.base.ok() ? kExitSuccess : kExitNumericalFailure;
  }

 private:
  ModelAndMeasurementFiles files_;
  std::string out_dir_ = "identify_diagnosis", band_, effects_, report_path_;
  bool no_report_ = false;
  DiagnosisOptions options_;
};

}  // namespace

std::unique_ptr<Command> MakeDiagnoseCommand() { return std::make_unique<DiagnoseCommand>(); }

}  // namespace identify::cli
