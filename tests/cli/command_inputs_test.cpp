// The commands' shared plumbing (src/cli/command_inputs.hpp): options parsed with the option
// named in the error, the readers' findings printed or kept for --json, the outputs written as
// one batch with the list of what was written.
#include "cli/command_inputs.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "identify/report/html_report.hpp"
#include "support/cli_files.hpp"
#include "support/test_models.hpp"

namespace identify::cli {
namespace {

std::string FieldOfError(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.diagnostics().items().at(0).field;
  }
  return "(no error)";
}

TEST(CommandInputs, FitDataOptionsFromBandAndChannelWeights) {
  const FitDataOptions none = ParseFitDataOptions("", {});
  EXPECT_EQ(none.band_lo_hz, 0.0);
  EXPECT_EQ(none.band_hi_hz, 0.0);
  EXPECT_TRUE(none.channel_weights.empty());
  const FitDataOptions o = ParseFitDataOptions("20:200", {"Hzx=0", "Hxx=2.5"});
  EXPECT_EQ(o.band_lo_hz, 20.0);
  EXPECT_EQ(o.band_hi_hz, 200.0);
  EXPECT_EQ(o.channel_weights, (std::vector<std::pair<std::string, double>>{{"Hzx", 0.0}, {"Hxx", 2.5}}));
  EXPECT_EQ(FieldOfError([] { ParseFitDataOptions("200:20", {}); }), "--band");
  EXPECT_EQ(FieldOfError([] { ParseFitDataOptions("", {"Hzx"}); }), "--channel-weight");
}

TEST(CommandInputs, FindingsArePrintedWithoutJsonTheMeasurementsNotesLeftOut) {
  InputFindings findings;
  findings.model.Warning("m.json", 0, "dofs[0]", "model warning");
  findings.model.Note("m.json", 0, "", "model note");
  findings.measurement.Warning("f.csv", 3, "", "measurement warning");
  findings.measurement.Note("f.csv", 0, "", "measurement note");
  std::ostringstream out, err;
  CliIo io{out, err};
  findings.Print(io);
  EXPECT_EQ(out.str(), "");
  EXPECT_EQ(err.str(), findings.model.items()[0].ToString() + "\n" + findings.model.items()[1].ToString() + "\n" +
                           findings.measurement.items()[0].ToString() + "\n");
  EXPECT_EQ(findings.Warnings(), (std::vector<std::string>{findings.model.items()[0].ToString(),
                                                           findings.measurement.items()[0].ToString()}));
  std::ostringstream all;
  CliIo with_notes{out, all};
  PrintFindings(with_notes, findings.measurement);
  EXPECT_NE(all.str().find("measurement note"), std::string::npos);

  std::ostringstream json_out, json_err;
  CliIo json{json_out, json_err, true};
  findings.Print(json);
  PrintFindings(json, findings.model);
  EXPECT_EQ(json_out.str() + json_err.str(), "");
}

TEST(CommandInputs, ModelAndMeasurementAreReadOrRefusedNamingTheFile) {
  testing::TempDir dir;
  const nlohmann::json truth = testing::OneBodyModel(
      nlohmann::json::array({testing::Translation("tx", {1, 0, 0}, testing::Fixed(1e6), testing::Fixed(60.0))}));
  const ModelAndMeasurementFiles files{
      testing::WriteModel(dir / "model.json", truth),
      testing::WriteExactFrf(dir / "frf.csv", truth, testing::Lines(1, 50, 1), {"Hxx"})};
  std::ostringstream out, err;
  CliIo io{out, err};
  const ModelAndMeasurement in = files.Read(io);
  EXPECT_EQ(in.model.name, "one body");
  EXPECT_EQ(in.measured.quantity, FrfQuantity::kReceptance);
  EXPECT_EQ(in.measured.num_lines(), 50);
  EXPECT_EQ(files.Paths(), (std::vector<std::filesystem::path>{files.model, files.measurement}));
  EXPECT_EQ(CheckedStartMbk(in.model, files.model).M.rows(), 1);

  const ModelAndMeasurementFiles missing{files.model, dir / "missing.csv"};
  try {
    missing.Read(io);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.diagnostics().items().at(0).file, dir / "missing.csv");
  }

  // A DOF that moves no mass: the model file is named.
  const std::string massless = testing::WriteModel(
      dir / "massless.json",
      testing::OneBodyModel({testing::Translation("tx", {1, 0, 0}, testing::Fixed(1e6), testing::Fixed(60.0)),
                             testing::Translation("tx2", {1, 1e-9, 0}, testing::Fixed(1e6), testing::Fixed(60.0))}));
  Diagnostics d;
  const ChainModel model = LoadModel(massless, &d);
  try {
    CheckedStartMbk(model, massless);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.diagnostics().items().at(0).file, massless);
    EXPECT_NE(e.diagnostics().ToString().find("mass matrix is singular"), std::string::npos);
  }
}

TEST(CommandInputs, OutputsAreWrittenAtCommitAndListed) {
  testing::TempDir dir;
  CommandOutputs outputs;
  outputs.Add(dir / "a.txt", "a\n");
  outputs.Add(dir / "sub/b.txt", "b\n");
  EXPECT_FALSE(std::filesystem::exists(dir / "a.txt")) << "nothing replaced before the commit";
  outputs.AddReport(dir / "report.html", [] {
    nlohmann::json doc = NewReportDocument("t");
    doc["sections"].push_back(TextSection("x", "X", {"text"}));
    return doc;
  });
  outputs.Commit();
  EXPECT_EQ(testing::ReadText(dir / "a.txt"), "a\n");
  EXPECT_EQ(testing::ReadText(dir / "sub/b.txt"), "b\n");
  std::vector<std::string> written = {dir / "a.txt", dir / "sub/b.txt"};
  if (HtmlReportAvailable()) {
    written.push_back(dir / "report.html");
    EXPECT_TRUE(outputs.notes().empty());
  } else {
    EXPECT_EQ(outputs.notes(), std::vector<std::string>{"no HTML report: " + HtmlReportUnavailableMessage()});
  }
  EXPECT_EQ(outputs.written(), written);

  std::ostringstream out, err;
  CliIo io{out, err};
  outputs.Print(io);
  std::string line = "wrote:";
  for (const auto& w : written) line += " " + w;
  EXPECT_EQ(out.str(), line + "\n");
  EXPECT_EQ(err.str(), HtmlReportAvailable() ? "" : "note: no HTML report: " + HtmlReportUnavailableMessage() + "\n");

  std::ostringstream quiet;
  CliIo json{quiet, quiet, true};
  outputs.Print(json);
  CommandOutputs none;
  none.Print(io);
  EXPECT_EQ(quiet.str(), "");
  EXPECT_EQ(out.str(), line + "\n") << "nothing written, nothing said";
}

}  // namespace
}  // namespace identify::cli
