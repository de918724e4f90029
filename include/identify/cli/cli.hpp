// The command line as a library call, so that every subcommand can be tested in-process.
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace identify {

/// Exit statuses of every command (the error rule: common/diagnostics.hpp).
enum ExitCode : int {
  kExitSuccess = 0,
  kExitNumericalFailure = 1,  ///< no convergence, singular matrix, a result that cannot be trusted
  kExitBadInput = 2,          ///< malformed file, missing field, impossible value, bad option
  kExitIoFailure = 3,         ///< an output could not be written (read-only or missing folder, full disk)
};

/// Runs `identify <args...>` (args excludes the program name). Writes results to `out`,
/// progress, warnings and errors to `err`. Never throws.
int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace identify
