// What the commands share between parsing and their work: the positional files and the options
// several commands take, reading the model and the measurement (their readers' findings on
// stderr), and writing the outputs as one batch with the list of what was written.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "cli/command.hpp"
#include "identify/common/atomic_file.hpp"
#include "identify/common/diagnostics.hpp"
#include "identify/dynamics/mbk.hpp"
#include "identify/fit/fit.hpp"
#include "identify/fit/fit_data.hpp"
#include "identify/measurement/frf_data.hpp"
#include "identify/model/chain_model.hpp"
#include "identify/model/fit_record.hpp"

namespace identify::cli {

// ---------------------------------------------------------------------------------------------
// Options

inline constexpr const char* kModelFileHelp = "Model file (identify-model/1 JSON)";

/// The positional MODEL (required).
void AddModelArgument(CLI::App& app, std::string* path, const std::string& help = kModelFileHelp);

/// The positional FRF_FILE (required): frf-csv/1 or universal file 58.
void AddFrfArgument(CLI::App& app, std::string* path);

/// --nominal-blows: the fit keeps the hammer blows along their nominal directions.
void AddNominalBlowsFlag(CLI::App& app, FitOptions* fit);

/// --report PATH and --no-report, of the commands whose report goes into their output folder.
void AddReportOptions(CLI::App& app, std::string* path, bool* none,
                      const std::string& help = "HTML report path (default OUT_DIR/report.html)");

/// --band and --channel-weight as the data's options; nothing set for an empty --band.
FitDataOptions ParseFitDataOptions(const std::string& band, const std::vector<std::string>& channel_weights);

// ---------------------------------------------------------------------------------------------
// Inputs

/// The model file, or InputError with the reader's findings; the findings are appended to
/// `findings` either way. `record`, if given, receives the file's fit settings and covariance.
ChainModel LoadModel(const std::string& path, Diagnostics* findings, FitRecord* record = nullptr);

/// The measured FRFs of `path` as receptance, or InputError with the reader's findings.
FrfData ReadReceptance(const std::string& path, Diagnostics* findings);

/// A reader's findings on stderr, one a line; none with --json (the warnings go into the
/// document). notes false: without the notes.
void PrintFindings(const CliIo& io, const Diagnostics& findings, bool notes = true);

/// The readers' findings on a model and a measurement: printed, the model's in full and the
/// measurement's without its notes.
struct InputFindings {
  Diagnostics model, measurement;
  void Print(const CliIo& io) const;
  /// Their warnings as text, the model's first, for the --json document.
  std::vector<std::string> Warnings() const;
};

/// The positional MODEL and FRF_FILE of the commands that fit a model to a measurement, and what
/// they read: the model, the measurement as receptance, the readers' findings.
struct ModelAndMeasurement {
  ChainModel model;
  FitRecord record;  ///< the model file's fit settings and covariance
  FrfData measured;  ///< as receptance
  InputFindings findings;
};
struct ModelAndMeasurementFiles {
  std::string model, measurement;

  void AddArguments(CLI::App& app, const std::string& model_help = kModelFileHelp);
  /// Both files read (InputError for either), then their findings printed.
  ModelAndMeasurement Read(const CliIo& io) const;
  /// For RefuseOverwritingInputs.
  std::vector<std::filesystem::path> Paths() const { return {model, measurement}; }
};

/// M, B, K of the model at its start values, or InputError naming the model file when they are
/// not a physical system (CheckMbk: M positive definite, K and B positive semi-definite).
Mbk CheckedStartMbk(const ChainModel& model, const std::string& model_path);

/// An explicit --report without the plotting libraries is an error (InputError of --report);
/// a report a command writes by default is left out with a note instead (CommandOutputs).
void RequireHtmlReport();

// ---------------------------------------------------------------------------------------------
// Outputs

/// A command's output files, one batch: all of them replace the previous run's at Commit(), or
/// (a full disk, an interrupt) none does.
class CommandOutputs {
 public:
  void Add(const std::filesystem::path& path, std::string_view contents);
  /// The HTML report of document() (built only when the page can be rendered); without the
  /// plotting libraries a note says how to install them instead.
  void AddReport(const std::filesystem::path& path, const std::function<nlohmann::json()>& document);
  void Commit() { batch_.Commit(); }

  const std::vector<std::string>& written() const { return written_; }
  const std::vector<std::string>& notes() const { return notes_; }
  /// Without --json: "wrote: PATH ..." on stdout when a file was written, the notes on stderr.
  void Print(const CliIo& io) const;

 private:
  AtomicWriteBatch batch_;
  std::vector<std::string> written_, notes_;
};

}  // namespace identify::cli
