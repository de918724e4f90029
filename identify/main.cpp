// `identify`: the command-line program. All of it lives in the library (src/cli), so that every
// subcommand can be tested in-process. Only the process-wide set-up is here: an interrupted run
// (Ctrl-C, kill) removes the temporary files of the writes in progress (common/atomic_file.hpp).
#include <iostream>
#include <string>
#include <vector>

#include "identify/cli/cli.hpp"
#include "identify/common/atomic_file.hpp"

int main(int argc, char** argv) {
  std::ios::sync_with_stdio(false);
  identify::InstallInterruptCleanup();
  return identify::RunCli(std::vector<std::string>(argv + 1, argv + argc), std::cout, std::cerr);
}
