// An output that cannot be written (a missing folder that cannot be made, a read-only folder) is
// an I/O failure: exit status 3 (kExitIoFailure), one error naming the path (a JSON error object
// with --json), and no file, not even part of one, where the output should have been.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "identify/cli/cli.hpp"
#include "support/run_cli.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

namespace fs = std::filesystem;
using testing::RunIdentify;

class WriteFailure : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("identify_write_failure_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
            "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_ / "ro", fs::perms::owner_all, ec);
    fs::remove_all(dir_);
  }
  // Every entry under `folder`, hidden temporaries included.
  static std::vector<std::string> Entries(const fs::path& folder) {
    std::vector<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(folder)) out.push_back(e.path().lexically_relative(folder));
    std::sort(out.begin(), out.end());
    return out;
  }
  // The export of the shipped model to `out`, as text and as JSON; both must fail to write.
  void ExpectIoFailure(const std::string& format, const fs::path& out) {
    const std::string model = testing::SourcePath("models/droop_rein.json");
    const testing::CliRun text = RunIdentify({"export", model, "--format", format, "-o", out});
    EXPECT_EQ(text.status, kExitIoFailure) << text.err;
    EXPECT_NE(text.err.find(out.string() + ": error: "), std::string::npos) << text.err;
    const testing::CliRun json = RunIdentify({"export", model, "--format", format, "-o", out, "--json"});
    EXPECT_EQ(json.status, kExitIoFailure) << json.out;
    nlohmann::json j;
    ASSERT_NO_THROW(j = nlohmann::json::parse(json.out)) << json.out;
    ASSERT_EQ(j.size(), 1u) << json.out;
    EXPECT_EQ(j["error"]["file"], out.string());
    EXPECT_TRUE(j["error"]["line"].is_null());
    EXPECT_TRUE(j["error"]["field"].is_null());
    EXPECT_FALSE(j["error"]["message"].get<std::string>().empty());
    EXPECT_FALSE(fs::exists(out));
  }

  fs::path dir_;
};

TEST_F(WriteFailure, AFolderThatCannotBeMadeExitsThreeAndLeavesNothing) {
  std::ofstream(dir_ / "file") << "a file where a folder should be";
  for (const char* format : {"modal", "statespace"}) {
    const fs::path out =
        dir_ / "file" / "sub" / (std::string("model.") + (format == std::string("modal") ? "csv" : "mat"));
    ExpectIoFailure(format, out);
  }
  EXPECT_EQ(Entries(dir_), std::vector<std::string>{"file"});
  ExpectIoFailure("modal", "/proc/identify_no_such_folder/modal.csv");
}

TEST_F(WriteFailure, AReadOnlyFolderExitsThreeAndLeavesNothing) {
  fs::create_directories(dir_ / "ro");
  fs::permissions(dir_ / "ro", fs::perms::owner_read | fs::perms::owner_exec);
  if (std::ofstream(dir_ / "ro" / "probe")) {
    fs::remove(dir_ / "ro" / "probe");
    GTEST_SKIP() << "this user writes into read-only folders (root); the unreachable folder test covers the status";
  }
  ExpectIoFailure("modal", dir_ / "ro" / "modal.csv");
  ExpectIoFailure("statespace", dir_ / "ro" / "model.mat");
  EXPECT_EQ(Entries(dir_), std::vector<std::string>{"ro"});
}

}  // namespace
}  // namespace identify
