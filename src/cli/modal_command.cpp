// identify modal FRF_FILE [--band LO:HI] [--max-order N] [--stab FILE] [--report PATH.html] [--json]:
// the modes a measurement holds (pLSCF stabilisation diagrams, automatic selection, refined poles,
// LSFD residues), the fit of the synthesised FRFs and the CMIF. Like compare (no OUT_DIR), it writes
// the HTML report only when --report is given. See estimation/modal_estimation.hpp.
#include <fmt/format.h>

#include <filesystem>

#include "cli/command.hpp"
#include "cli/command_inputs.hpp"
#include "cli/options.hpp"
#include "identify/cli/cli.hpp"
#include "identify/common/atomic_file.hpp"
#include "identify/common/progress.hpp"
#include "identify/estimation/modal_estimate_io.hpp"
#include "identify/estimation/modal_estimation.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/report/modal_report.hpp"

namespace identify::cli {
namespace {

/// --max-order when not given: the estimator's default (ModalEstimationOptions::max_order).
constexpr int kDefaultMaxOrder = 40;
/// The estimator needs this many lines per model order.
constexpr int kLinesPerOrder = 4;

class ModalCommand : public Command {
 public:
  void AddOptions(CLI::App& app) override {
    AddFrfArgument(app, &frf_path_);
    app.add_option("--band", band_, "Band of lines used, LO:HI in Hz (default: every line of the file)");
    app.add_option("--max-order", max_order_, fmt::format("Highest pLSCF model order (default {})", kDefaultMaxOrder));
    app.add_option("--stab", stab_path_,
                   "Write the stabilisation diagram to FILE: CSV (band,band_lo_hz,band_hi_hz,order,f_hz,zeta,re_s,"
                   "im_s,label,physical,mode), or JSON if FILE ends in .json");
    app.add_option("--report", report_path_,
                   "Write the HTML report to PATH: stabilisation diagram, CMIF, FRFs measured against the modal "
                   "model, modal table");
  }

  int Run(CliIo& io) override {
    Diagnostics diagnostics;
    auto read = ReadFrfFile(frf_path_, &diagnostics);
    const FrfData data = ValueOrThrow(std::move(read), diagnostics);
    PrintFindings(io, diagnostics);
    ModalEstimationOptions options = CheckedOptions(data);
    CheckOutputPaths();

    Progress progress(io.interactive);
    int last = 0;
    options.progress = [&](int done, int total) {
      if (last == 0) progress.Start("pLSCF stabilisation", total);
      progress.Step(done - last);
      last = done;
    };
    const ModalEstimate estimate = EstimateModes(data, options);
    progress.Finish();

    CommandOutputs outputs;
    WriteOutputs(data, estimate, &outputs);
    const int status = estimate.ok() ? kExitSuccess : kExitNumericalFailure;
    if (io.json) {
      nlohmann::json j = ModalEstimateJson(estimate);
      j["file"] = frf_path_;
      j["quantity"] = ToString(data.quantity);
      j["stabilisation_file"] = stab_path_.empty() ? nlohmann::json(nullptr) : nlohmann::json(stab_path_);
      j["report_file"] = report_path_.empty() ? nlohmann::json(nullptr) : nlohmann::json(report_path_);
      j["written"] = outputs.written();
      j["warnings"] = WarningTexts(diagnostics);
      io.PrintJson(j);
      return status;
    }
    io.out << fmt::format("{}: {} channel{} of {}, {} lines {:.6g} to {:.6g} Hz\n", frf_path_, data.num_channels(),
                          data.num_channels() == 1 ? "" : "s", ToString(data.quantity), data.num_lines(),
                          data.freq_hz[0], data.freq_hz[data.num_lines() - 1]);
    io.out << FormatModalEstimate(estimate);
    if (!stab_path_.empty()) io.out << "stabilisation diagram written to " << stab_path_ << "\n";
    if (!report_path_.empty()) io.out << "report written to " << report_path_ << "\n";
    if (!estimate.ok()) io.err << "identify modal: " << ToString(estimate.status) << ": " << estimate.message << "\n";
    return status;
  }

 private:
  // The estimator's options; InputError when they are invalid or the band holds too few lines.
  ModalEstimationOptions CheckedOptions(const FrfData& data) const {
    ModalEstimationOptions options;
    options.max_order = max_order_;
    if (!band_.empty()) std::tie(options.band_lo_hz, options.band_hi_hz) = ParseBand(band_, "--band");
    if (const std::string problem = options.Validate(); !problem.empty())
      throw InputError("", 0, problem.find("max_order") != std::string::npos ? "--max-order" : "--band", problem);
    int lines = 0;
    for (int l = 0; l < data.num_lines(); ++l)
      lines += (band_.empty() || (data.freq_hz[l] >= options.band_lo_hz && data.freq_hz[l] <= options.band_hi_hz));
    const int needed = kLinesPerOrder * options.max_order;
    if (lines < needed)
      throw InputError(frf_path_, 0, "--band",
                       fmt::format("the band holds {} line{} of the file ({:.6g} to {:.6g} Hz); the estimator needs "
                                   "at least {} ({} x --max-order {})",
                                   lines, lines == 1 ? "" : "s", data.freq_hz[0], data.freq_hz[data.num_lines() - 1],
                                   needed, kLinesPerOrder, options.max_order));
    return options;
  }

  // --stab and --report: neither an input, nor the same file.
  void CheckOutputPaths() const {
    if (!stab_path_.empty()) RefuseOverwritingInputs(stab_path_, {frf_path_}, "--stab");
    if (report_path_.empty()) return;
    RequireHtmlReport();
    RefuseOverwritingInputs(report_path_, {frf_path_}, "--report");
    if (!stab_path_.empty() &&
        std::filesystem::path(report_path_).lexically_normal() == std::filesystem::path(stab_path_).lexically_normal())
      throw InputError("", 0, "--report", "report path '" + report_path_ + "' is the --stab file; choose another");
  }

  // The stabilisation diagram and the report, as one batch.
  void WriteOutputs(const FrfData& data, const ModalEstimate& estimate, CommandOutputs* outputs) const {
    if (!stab_path_.empty()) {
      const bool json = std::filesystem::path(stab_path_).extension() == ".json";
      outputs->Add(stab_path_, json ? StabilisationJson(estimate).dump(1) + "\n" : FormatStabilisationCsv(estimate));
    }
    if (!report_path_.empty()) {
      ModalRun run;
      run.frf_path = frf_path_;
      run.command = "identify modal " + frf_path_;
      if (!band_.empty()) run.command += " --band " + band_;
      if (max_order_ != kDefaultMaxOrder) run.command += fmt::format(" --max-order {}", max_order_);
      run.data = &data;
      run.estimate = &estimate;
      outputs->AddReport(report_path_, [&] { return ModalReportDocument(run); });
    }
    outputs->Commit();
  }

  std::string frf_path_, band_, stab_path_, report_path_;
  int max_order_ = kDefaultMaxOrder;
};

}  // namespace

std::unique_ptr<Command> MakeModalCommand() { return std::make_unique<ModalCommand>(); }

}  // namespace identify::cli
