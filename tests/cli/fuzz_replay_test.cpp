// Replays the fuzzing corpus (tests/fuzz/corpus/<target>/) and the inputs that once broke a reader
// (tests/fuzz/regressions/<target>/) through the same checks as the libFuzzer targets
// (tests/fuzz/fuzz_targets.hpp), in every build: a fixed reader stays fixed without clang or
// libFuzzer, and under the sanitizer build the whole corpus runs under ASan and UBSan.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "fuzz/fuzz_targets.hpp"
#include "identify/common/atomic_file.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> Inputs(const std::string& folder) {
  std::vector<fs::path> out;
  const fs::path dir = testing::SourcePath("tests/fuzz/" + folder);
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

template <typename Target>
int Replay(const std::string& folder, Target target) {
  int n = 0;
  for (const fs::path& input : Inputs(folder)) {
    const std::string problem = target(ReadFileToString(input));
    EXPECT_EQ(problem, "") << input;
    ++n;
  }
  return n;
}

TEST(FuzzReplay, FrfCsvCorpusAndRegressions) {
  EXPECT_GT(Replay("corpus/frf_csv", fuzz::FrfCsvTarget), 0);
  Replay("regressions/frf_csv", fuzz::FrfCsvTarget);
}

TEST(FuzzReplay, Uff58CorpusAndRegressions) {
  EXPECT_GT(Replay("corpus/uff58", fuzz::Uff58Target), 0);
  Replay("regressions/uff58", fuzz::Uff58Target);
}

TEST(FuzzReplay, ModelJsonCorpusAndRegressions) {
  EXPECT_GT(Replay("corpus/model_json", fuzz::ModelJsonTarget), 0);
  Replay("regressions/model_json", fuzz::ModelJsonTarget);
}

// The shipped files pass the same checks (they are the seeds' origin).
TEST(FuzzReplay, ShippedFilesKeepTheReadersContracts) {
  EXPECT_EQ(fuzz::ModelJsonTarget(ReadFileToString(testing::SourcePath("models/droop_rein.json"))), "");
  EXPECT_EQ(fuzz::FrfCsvTarget(ReadFileToString(testing::SourcePath("measurements/droop_rein/frf.csv"))), "");
  EXPECT_EQ(
      fuzz::Uff58Target(ReadFileToString(testing::SourcePath("measurements/real/pyuff_beam/non_ascii_header.uff"))),
      "");
}

}  // namespace
}  // namespace identify
