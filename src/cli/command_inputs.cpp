#include "cli/command_inputs.hpp"

#include "cli/options.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"
#include "identify/report/html_report.hpp"

namespace identify::cli {

void AddModelArgument(CLI::App& app, std::string* path, const std::string& help) {
  app.add_option("MODEL", *path, help)->required();
}

void AddFrfArgument(CLI::App& app, std::string* path) {
  app.add_option("FRF_FILE", *path, "Measured FRFs (frf-csv/1 or universal file 58/58b)")->required();
}

void AddNominalBlowsFlag(CLI::App& app, FitOptions* fit) {
  app.add_flag("--nominal-blows{false}", fit->blow_directions,
               "Take the hammer blows along their nominal directions (default: fit their mean tilt, blow_<b>_<c>)");
}

void AddReportOptions(CLI::App& app, std::string* path, bool* none, const std::string& help) {
  app.add_option("--report", *path, help);
  app.add_flag("--no-report", *none, "Do not write the HTML report");
}

FitDataOptions ParseFitDataOptions(const std::string& band, const std::vector<std::string>& channel_weights) {
  FitDataOptions options;
  if (!band.empty()) std::tie(options.band_lo_hz, options.band_hi_hz) = ParseBand(band, "--band");
  for (const auto& cw : channel_weights) options.channel_weights.push_back(ParseNamedValue(cw, "--channel-weight"));
  return options;
}

ChainModel LoadModel(const std::string& path, Diagnostics* findings, FitRecord* record) {
  return ValueOrThrow(LoadChainModel(path, findings, record), *findings);
}

FrfData ReadReceptance(const std::string& path, Diagnostics* findings) {
  return ToReceptance(ValueOrThrow(ReadFrfFile(path, findings), *findings));
}

void PrintFindings(const CliIo& io, const Diagnostics& findings, bool notes) {
  if (io.json) return;
  for (const auto& d : findings.items())
    if (notes || d.severity != Severity::kNote) io.err << d.ToString() << "\n";
}

void InputFindings::Print(const CliIo& io) const {
  PrintFindings(io, model);
  PrintFindings(io, measurement, false);
}

std::vector<std::string> InputFindings::Warnings() const {
  std::vector<std::string> warnings = WarningTexts(model);
  for (auto& w : WarningTexts(measurement)) warnings.push_back(std::move(w));
  return warnings;
}

void ModelAndMeasurementFiles::AddArguments(CLI::App& app, const std::string& model_help) {
  AddModelArgument(app, &model, model_help);
  AddFrfArgument(app, &measurement);
}

ModelAndMeasurement ModelAndMeasurementFiles::Read(const CliIo& io) const {
  InputFindings findings;
  FitRecord record;
  ChainModel m = LoadModel(model, &findings.model, &record);
  FrfData measured = ReadReceptance(measurement, &findings.measurement);
  findings.Print(io);
  return {std::move(m), std::move(record), std::move(measured), std::move(findings)};
}

Mbk CheckedStartMbk(const ChainModel& model, const std::string& model_path) {
  const auto params = ListParameters(model);
  Mbk mbk = AssembleMbk(model, params, StartValues(params));
  if (std::string problem = CheckMbk(model, mbk); !problem.empty()) throw InputError(model_path, 0, "", problem);
  return mbk;
}

void RequireHtmlReport() {
  if (!HtmlReportAvailable()) throw InputError("", 0, "--report", HtmlReportUnavailableMessage());
}

void CommandOutputs::Add(const std::filesystem::path& path, std::string_view contents) {
  batch_.Add(path, contents);
  written_.push_back(path.string());
}

void CommandOutputs::AddReport(const std::filesystem::path& path, const std::function<nlohmann::json()>& document) {
  if (HtmlReportAvailable()) {
    Add(path, RenderHtmlReport(document()));
  } else {
    notes_.push_back("no HTML report: " + HtmlReportUnavailableMessage());
  }
}

void CommandOutputs::Print(const CliIo& io) const {
  if (io.json) return;
  if (!written_.empty()) {
    io.out << "wrote:";
    for (const auto& w : written_) io.out << " " << w;
    io.out << "\n";
  }
  for (const auto& n : notes_) io.err << "note: " << n << "\n";
}

}  // namespace identify::cli
