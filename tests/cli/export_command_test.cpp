#include <gtest/gtest.h>

#include <filesystem>

#include "identify/common/atomic_file.hpp"
#include "support/run_cli.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using testing::RunIdentify;

std::string Temp(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("identify_export_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

TEST(ExportCommand, EveryFormatWritesItsFile) {
  const std::string model = testing::SourcePath("models/droop_rein.json");
  struct Case {
    const char* format;
    const char* file;
    const char* starts_with;
  };
  const Case cases[] = {{"statespace", "ss.json", "{"},
                        {"statespace", "ss.mat", "MATLAB 5.0 MAT-file"},
                        {"modal", "modal.csv", "# format: identify-modal-csv/1\n"},
                        {"modal", "modal.json", "{"},
                        {"uff", "model.uff", "    -1\n   151\n"},
                        {"mbdyn", "model.mbd", "# MBDyn input file"}};
  for (const auto& c : cases) {
    const std::string out = Temp(c.file);
    const auto r = RunIdentify({"export", model, "--format", c.format, "-o", out, "--json"});
    ASSERT_EQ(r.status, 0) << c.file << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["format"], c.format);
    EXPECT_EQ(ReadFileToString(out).rfind(c.starts_with, 0), 0u) << c.file;
  }
}

TEST(ExportCommand, BadOptionsAndUnexportableModelsExitTwo) {
  const std::string model = testing::SourcePath("models/droop_rein.json");
  auto r = RunIdentify({"export", model, "--format", "step", "-o", Temp("x")});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--format: step not in {statespace,modal,uff,mbdyn}"), std::string::npos) << r.err;
  r = RunIdentify({"export", model, "--format", "modal", "-o", model});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("refusing to overwrite an input"), std::string::npos) << r.err;
  // A coupling across two bodies has no MBDyn joint: a message, exit 2, no file.
  std::string text = ReadFileToString(model);
  text.insert(text.rfind("\"fit\""), R"("couplings": [{"dofs": ["beta", "alpha"], "coefficient": 0.3}],
  )");
  const std::string coupled = Temp("coupled.json");
  WriteFileAtomically(coupled, text);
  const std::string out = Temp("coupled.mbd");
  r = RunIdentify({"export", coupled, "--format", "mbdyn", "-o", out, "--json"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("joins two different joints"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace identify
