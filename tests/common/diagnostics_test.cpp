#include "identify/common/diagnostics.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "identify/common/atomic_file.hpp"
#include "identify/common/json_reader.hpp"

namespace identify {
namespace {

TEST(Diagnostics, FormatsLikeACompiler) {
  Diagnostic d{Severity::kError, "measurements/x.csv", 17, "Hxx_im", "\"1,2e-7\" is not a number"};
  EXPECT_EQ(d.ToString(), "measurements/x.csv:17: error: field 'Hxx_im': \"1,2e-7\" is not a number");
  Diagnostic w{Severity::kWarning, "m.json", 0, "", "something"};
  EXPECT_EQ(w.ToString(), "m.json: warning: something");
}

TEST(Diagnostics, ValueOrThrowCarriesTheFindings) {
  Diagnostics d;
  d.Error("f", 2, "k", "bad");
  try {
    ValueOrThrow(std::optional<int>(3), d);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.diagnostics().num_errors(), 1);
    EXPECT_STREQ(e.what(), "f:2: error: field 'k': bad");
  }
}

TEST(AtomicFile, WritesAndReplacesWholeFiles) {
  const auto dir = std::filesystem::temp_directory_path() / "identify_atomic_test";
  std::filesystem::remove_all(dir);
  const auto path = dir / "sub" / "out.txt";
  WriteFileAtomically(path, "first");
  EXPECT_EQ(ReadFileToString(path), "first");
  WriteFileAtomically(path, "second, longer");
  EXPECT_EQ(ReadFileToString(path), "second, longer");
  // No temporary file is left behind.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "sub")) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(dir);
}

TEST(AtomicFile, RefusesToOverwriteAnInput) {
  const auto dir = std::filesystem::temp_directory_path() / "identify_refuse_test";
  std::filesystem::create_directories(dir);
  const auto input = dir / "in.csv";
  std::ofstream(input) << "data";
  EXPECT_THROW(RefuseOverwritingInputs(input, {input}, "-o"), InputError);
  EXPECT_THROW(RefuseOverwritingInputs(dir / "." / "in.csv", {input}, "-o"), InputError);
  EXPECT_NO_THROW(RefuseOverwritingInputs(dir / "out.csv", {input}, "-o"));
  std::filesystem::remove_all(dir);
}

TEST(AtomicFile, UnwritableDirectoryIsAnInputError) {
  EXPECT_THROW(WriteFileAtomically("/proc/identify_cannot_write_here/x", "x"), InputError);
}

TEST(JsonReader, SuggestsTheNearestKnownKey) {
  Diagnostics d;
  const auto j = nlohmann::json::parse(R"({"mass": 1, "cgo": [0, 0, 0]})");
  JsonObject o(j, "bodies[0]", "m.json", &d);
  o.GetNumber("mass", true);
  o.GetVector3("cog", false);
  o.Finish();
  EXPECT_EQ(d.ToString(), "m.json: error: field 'bodies[0].cgo': unknown key; did you mean 'cog'?\n");
}

}  // namespace
}  // namespace identify
