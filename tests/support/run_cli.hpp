// Runs `identify <args>` in-process and captures what it prints; skips a test that needs the HTML
// report where the build has none.
#pragma once

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "identify/cli/cli.hpp"
#include "identify/report/html_report.hpp"

/// Skips the running test where this build has no HTML report (its plotting libraries were not
/// installed before the build; tests/setup.sh installs them), saying how to install them.
#define IDENTIFY_SKIP_WITHOUT_HTML_REPORT() \
  if (::identify::HtmlReportAvailable()) {  \
  } else                                    \
    GTEST_SKIP() << ::identify::HtmlReportUnavailableMessage()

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
