// libFuzzer target: the universal file dataset 58 / 58b reader (measurement/uff58.hpp).
// The checks are in fuzz_targets.hpp; a broken contract aborts, which libFuzzer reports as a
// crash, keeping the input.
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "fuzz/fuzz_targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string problem = identify::fuzz::Uff58Target(std::string_view(reinterpret_cast<const char*>(data), size));
  if (!problem.empty()) {
    std::fprintf(stderr, "contract broken: %s\n", problem.c_str());
    std::abort();
  }
  return 0;
}
