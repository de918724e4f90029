// Runs `identify <args>` in-process and captures what it prints.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "identify/cli/cli.hpp"

namespace identify::testing {

struct CliRun {
  int status;
  std::string out, err;
};

inline CliRun RunIdentify(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  const int status = RunCli(args, out, err);
  return {status, out.str(), err.str()};
}

}  // namespace identify::testing
