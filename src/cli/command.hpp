// One subcommand of `identify`. Each lives in its own src/cli/<name>_command.cpp and is listed
// once in cli.cpp, with its name and summary.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "identify/common/diagnostics.hpp"

namespace identify::cli {

/// What every command shares: where to write, and whether the caller is a script.
struct CliIo {
  std::ostream& out;
  std::ostream& err;
  bool json = false;        ///< --json: one JSON document on `out`, nothing else there
  bool interactive = true;  ///< progress bars allowed (stderr is a terminal and not --json)
  /// Bytes of an input that are not UTF-8 (a Latin-1 header, a corrupted field quoted in a
  /// message) are printed as U+FFFD: JSON text must be UTF-8, and dump() would throw otherwise.
  void PrintJson(const nlohmann::json& j) const {
    out << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  }
};

/// The warnings among a reader's findings, as text: with --json they go into the document's
/// "warnings" (a script must see "truncated file?" too), without it to stderr with the notes.
inline std::vector<std::string> WarningTexts(const Diagnostics& diagnostics) {
  std::vector<std::string> out;
  for (const auto& d : diagnostics.items())
    if (d.severity == Severity::kWarning) out.push_back(d.ToString());
  return out;
}

/// What a subcommand does; cli.cpp names it, with its line in `identify --help`.
class Command {
 public:
  virtual ~Command() = default;
  /// Declares the options and positionals on `app` (which already has --json).
  virtual void AddOptions(CLI::App& app) = 0;
  /// Runs after parsing. Returns an exit status; bad input is thrown as InputError.
  virtual int Run(CliIo& io) = 0;
};

std::unique_ptr<Command> MakeCheckCommand();
std::unique_ptr<Command> MakeFitCommand();
std::unique_ptr<Command> MakeModalCommand();
std::unique_ptr<Command> MakeSimulateCommand();
std::unique_ptr<Command> MakeExportCommand();
std::unique_ptr<Command> MakeCompareCommand();
std::unique_ptr<Command> MakeDiagnoseCommand();
std::unique_ptr<Command> MakeBlindtestCommand();
std::unique_ptr<Command> MakeStabilityCommand();

}  // namespace identify::cli
