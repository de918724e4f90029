// identify modal --report: the HTML report of a modal estimate (report/modal_report.hpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "identify/report/html_report.hpp"
#include "support/cli_files.hpp"
#include "support/run_cli.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using testing::CliRun;
using testing::RunIdentify;
using testing::SourcePath;

TEST(ModalCommand, ReportOfTheShippedMeasurement) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();
  testing::TempDir dir;
  const std::string frf = SourcePath("measurements/droop_rein/frf.csv");
  const CliRun r = RunIdentify({"modal", frf, "--report", dir / "modal.html", "--stab", dir / "stab.csv", "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["report_file"], dir / "modal.html");
  EXPECT_EQ(j["written"], (nlohmann::json{dir / "stab.csv", dir / "modal.html"}));
  const std::string page = testing::ReadText(dir / "modal.html");
  EXPECT_LT(page.size(), 5u * 1000 * 1000);
  for (const char* id : {"\"id\":\"stabilisation\"", "\"id\":\"frf\"", "\"id\":\"modes\"", "\"id\":\"channels\"",
                         "\"type\":\"stabilisation\"", "\"cmif\":", "LSFD modal model"})
    EXPECT_NE(page.find(id), std::string::npos) << id;
  const CliRun text = RunIdentify({"modal", frf, "--report", dir / "again.html"});
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("report written to " + (dir / "again.html")), std::string::npos) << text.out;
}

TEST(ModalCommand, ReportRefusesInputsAndTheStabFile) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();
  testing::TempDir dir;
  const std::string frf = SourcePath("measurements/droop_rein/frf.csv");
  const CliRun onto_input = RunIdentify({"modal", frf, "--report", frf});
  EXPECT_EQ(onto_input.status, 2);
  EXPECT_NE(onto_input.err.find("--report"), std::string::npos) << onto_input.err;
  const CliRun same = RunIdentify({"modal", frf, "--report", dir / "x.html", "--stab", dir / "x.html"});
  EXPECT_EQ(same.status, 2);
  EXPECT_NE(same.err.find("is the --stab file"), std::string::npos) << same.err;
  EXPECT_TRUE(dir.Entries().empty());
}

}  // namespace
}  // namespace identify
