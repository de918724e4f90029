// `identify`: the command-line program. All of it lives in the library (src/cli), so that every
// subcommand can be tested in-process.
#include <iostream>
#include <string>
#include <vector>

#include "identify/cli/cli.hpp"

int main(int argc, char** argv) {
  std::ios::sync_with_stdio(false);
  return identify::RunCli(std::vector<std::string>(argv + 1, argv + argc), std::cout, std::cerr);
}
