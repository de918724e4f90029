// The main job through the command line: the optimiser's failures reach the output and --json
// (never hidden), the outputs are written as one batch that a failure leaves as it was, and no
// input is ever overwritten.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>

#include "support/cli_files.hpp"
#include "support/run_cli.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::CliRun;
using testing::Fixed;
using testing::OneBodyModel;
using testing::Range;
using testing::RunIdentify;
using testing::Translation;

// A machine of known truth (k_tx = 1.2e6 N/m, k_ty = 4.4e6 N/m) and its exact FRFs.
class FitCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    const json truth = OneBodyModel({Translation("tx", {1, 0, 0}, Fixed(1.2e6), Fixed(60.0)),
                                     Translation("ty", {0, 1, 0}, Fixed(4.4e6), Fixed(90.0))});
    frf_ = testing::WriteExactFrf(dir_ / "frf.csv", truth, testing::Lines(1, 60, 0.25), {"Hxx", "Hyy"});
  }
  std::string Model(const json& k_tx, const json& k_ty) {
    return testing::WriteModel(dir_ / "model.json", OneBodyModel({Translation("tx", {1, 0, 0}, k_tx, Range(60.0)),
                                                                  Translation("ty", {0, 1, 0}, k_ty, Range(90.0))}));
  }
  static json Parameter(const json& fit, const std::string& name) {
    for (const auto& p : fit["parameters"])
      if (p["name"] == name) return p;
    ADD_FAILURE() << name;
    return {};
  }

  testing::TempDir dir_;
  std::string frf_;
};

TEST_F(FitCommand, BoundsThatExcludeTheTruthAreReported) {
  const std::string model = Model(Range(1e5, 1e4, 3e5), Range(4e6));  // k_tx <= 3e5 < 1.2e6
  const CliRun r = RunIdentify({model, frf_, "-o", dir_ / "out", "--starts", "4", "--no-report", "--json"});
  ASSERT_NE(r.out, "") << r.err;
  const json j = json::parse(r.out);
  const json k = Parameter(j, "k_tx");
  EXPECT_TRUE(k["at_bound"].get<bool>());
  EXPECT_FALSE(k["identifiable"].get<bool>());
  EXPECT_DOUBLE_EQ(k["value"].get<double>(), 3e5);
  bool warned = false;
  for (const auto& w : j["warnings"])
    warned = warned || w == "k_tx = 3e+05 N/m is at a bound of its range [1e+04, 3e+05]: widen the bound in the model, "
                            "or the model lacks what this parameter tries to make up for";
  EXPECT_TRUE(warned) << j["warnings"];
  const CliRun text = RunIdentify({model, frf_, "-o", dir_ / "out", "--starts", "4", "--no-report"});
  EXPECT_NE(text.out.find("AT BOUND"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("warning: k_tx = 3e+05 N/m is at a bound of its range"), std::string::npos) << text.out;
}

// One start, two simplex evaluations and one Levenberg-Marquardt iteration on the shipped
// measurement (whose noise puts the whole objective's optimum away from the modal one, where the
// refinement starts): no convergence, said in the text and in --json, exit status 1.
TEST_F(FitCommand, ABudgetTooSmallIsNoConvergenceAndExitOne) {
  const std::vector<std::string> args = {testing::SourcePath("models/droop_rein.json"),
                                         testing::SourcePath("measurements/droop_rein/frf.csv"),
                                         "-o",
                                         dir_ / "out",
                                         "--no-report",
                                         "--starts",
                                         "1",
                                         "--max-evaluations",
                                         "2",
                                         "--max-iterations",
                                         "1"};
  std::vector<std::string> json_args = args;
  json_args.push_back("--json");
  const CliRun r = RunIdentify(json_args);
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  const json j = json::parse(r.out);
  EXPECT_TRUE(j["ok"].get<bool>());
  EXPECT_FALSE(j["converged"].get<bool>());
  bool warned = false;
  for (const auto& w : j["warnings"])
    warned = warned || w == "the refinement stopped before meeting its tolerance: Levenberg-Marquardt used its budget "
                            "of 1 iterations";
  EXPECT_TRUE(warned) << j["warnings"];
  const CliRun text = RunIdentify(args);
  EXPECT_EQ(text.status, 1);
  EXPECT_NE(text.out.find("warning: the refinement stopped before meeting its tolerance: Levenberg-Marquardt used its "
                          "budget of 1 iterations"),
            std::string::npos)
      << text.out;
}

TEST_F(FitCommand, BadBudgetsAreBadOptions) {
  const std::string model = Model(Range(5e5), Range(2e6));
  for (const char* option : {"--max-iterations", "--starts"}) {
    const CliRun r = RunIdentify({model, frf_, option, "0", "--json"});
    EXPECT_EQ(r.status, 2) << option;
    EXPECT_NE(json::parse(r.out)["error"]["message"].get<std::string>().find(option), std::string::npos) << r.out;
  }
}

TEST_F(FitCommand, NeverOverwritesAnInput) {
  // The model is called fitted_model.json and lives in the output folder: the fit's first output.
  fs::create_directories(dir_ / "out");
  const std::string model = dir_ / "out/fitted_model.json";
  fs::copy_file(Model(Range(5e5), Range(2e6)), model);
  const std::string before = testing::ReadText(model);
  const CliRun r = RunIdentify({model, frf_, "-o", dir_ / "out", "--json"});
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(json::parse(r.out)["error"]["field"], "-o");
  EXPECT_EQ(json::parse(r.out)["error"]["message"],
            "output path '" + (dir_ / "out") + "/fitted_model.json' is the input '" + model +
                "': refusing to overwrite an input; choose another output path");
  EXPECT_EQ(testing::ReadText(model), before);

  // identify modal --stab onto its input.
  const CliRun stab = RunIdentify({"modal", frf_, "--stab", frf_, "--json"});
  EXPECT_EQ(stab.status, 2);
  EXPECT_EQ(json::parse(stab.out)["error"]["field"], "--stab");
  EXPECT_EQ(testing::ReadText(frf_).substr(0, 19), "# format: frf-csv/1");
}

TEST_F(FitCommand, NeverWritesTheReportOntoAnInputOrAnotherOutput) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();
  // The report onto the measurement, through a symbolic link, and onto another output.
  fs::create_symlink(frf_, dir_ / "link.csv");
  const CliRun report = RunIdentify({Model(Range(5e5), Range(2e6)), frf_, "--report", dir_ / "link.csv"});
  EXPECT_EQ(report.status, 2);
  EXPECT_NE(report.err.find("error: field '--report': output path '" + (dir_ / "link.csv") + "' is the input"),
            std::string::npos)
      << report.err;
  const CliRun clash =
      RunIdentify({Model(Range(5e5), Range(2e6)), frf_, "-o", dir_ / "o2", "--report", dir_ / "o2/frf_fit.csv"});
  EXPECT_EQ(clash.status, 2);
  EXPECT_NE(clash.err.find("error: field '--report': report path '" + (dir_ / "o2/frf_fit.csv") +
                           "' is where the fit writes 'frf_fit.csv'; choose another report path"),
            std::string::npos)
      << clash.err;
  EXPECT_EQ(testing::ReadText(frf_).substr(0, 19), "# format: frf-csv/1");
}

// A full disk while writing (simulated by a file-size limit that the report exceeds): the
// previous run's files stay together, no temporary is left, and the fit's result was printed.
TEST_F(FitCommand, AWriteFailureLeavesThePreviousOutputsAndPrintsTheResult) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();  // the report is the output too large to write
  const std::string model = Model(Range(5e5), Range(2e6));
  fs::create_directories(dir_ / "out");
  for (const char* name : {"fitted_model.json", "frf_fit.csv", "report.html"})
    testing::WriteText(dir_ / (std::string("out/") + name), std::string("old ") + name);
  rlimit old_limit{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old_limit;
  small.rlim_cur = 200000;  // the fitted model and FRF overlay fit, the report (MBs) does not
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const CliRun r = RunIdentify({model, frf_, "-o", dir_ / "out", "--starts", "2"});
  ::setrlimit(RLIMIT_FSIZE, &old_limit);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_EQ(r.status, 3);  // an output that cannot be written: kExitIoFailure
  EXPECT_NE(r.err.find(dir_ / "out/report.html" + ": error: cannot write: File too large (the previous file, if any, "
                                                  "is unchanged)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.out.find("k_tx"), std::string::npos) << "the fit's result is printed before writing";
  EXPECT_EQ(r.out.find("wrote:"), std::string::npos);
  for (const char* name : {"fitted_model.json", "frf_fit.csv", "report.html"})
    EXPECT_EQ(testing::ReadText(dir_ / (std::string("out/") + name)), std::string("old ") + name);
  EXPECT_EQ(dir_.Entries("out"), (std::vector<std::string>{"fitted_model.json", "frf_fit.csv", "report.html"}));
}

TEST_F(FitCommand, WritesItsOutputsAndNoTemporary) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();
  const CliRun r = RunIdentify({Model(Range(5e5), Range(2e6)), frf_, "-o", dir_ / "out", "--starts", "2"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(dir_.Entries("out"), (std::vector<std::string>{"fitted_model.json", "frf_fit.csv", "report.html"}));
  Diagnostics d;
  EXPECT_TRUE(LoadChainModel(dir_ / "out/fitted_model.json", &d)) << d.ToString();
}

// Every command's errors are one JSON object with --json, whatever the error: a bad option, a
// missing argument, a file that is not UTF-8 (exit status 2), an output that cannot be written
// (exit status 3).
TEST_F(FitCommand, ErrorsOfEveryCommandAreJsonWithJson) {
  const std::string model = Model(Range(5e5), Range(2e6));
  testing::WriteText(dir_ / "latin1.csv",
                     "# format: frf-csv/1\n# quantity: receptance\n# units: m/N\n# source: x\nfreq_hz,Hxx_re,Hxx_im\n"
                     "1,\xe9\xff,0\n");
  const std::vector<std::vector<std::string>> runs = {
      {"check", "--json"},
      {"check", model, "--frobnicate", "--json"},
      {"modal", "--json"},
      {"modal", frf_, "--band", "5", "--json"},
      {"modal", frf_, "--max-order", "0", "--json"},
      {"modal", dir_ / "latin1.csv", "--json"},
      {"--json"},
      {model, "--json"},
      {model, frf_, "--band", "60:5", "--json"},
      {model, frf_, "--weights", "1,2", "--json"},
      {model, frf_, "--channel-weight", "Hxx", "--json"},
      {model, dir_ / "latin1.csv", "--json"},
      {model, frf_, "-o", "/proc/cannot/write/here", "--starts", "1", "--no-report", "--json"},
  };
  for (const auto& args : runs) {
    std::string line;
    for (const auto& a : args) line += a + " ";
    const CliRun r = RunIdentify(args);
    EXPECT_EQ(r.status, args.size() > 2 && args[2] == "-o" ? 3 : 2) << line << r.out;
    json j;
    ASSERT_NO_THROW(j = json::parse(r.out)) << line << "\n" << r.out;
    ASSERT_TRUE(j.contains("error")) << line << r.out;
    EXPECT_EQ(j.size(), 1u) << line;
    for (const char* key : {"file", "line", "field", "message"}) EXPECT_TRUE(j["error"].contains(key)) << line << key;
    EXPECT_FALSE(j["error"]["message"].get<std::string>().empty()) << line;
  }
  const json latin1 = json::parse(RunIdentify({"modal", dir_ / "latin1.csv", "--json"}).out);
  EXPECT_EQ(latin1["error"]["message"], "\"\xef\xbf\xbd\xef\xbf\xbd\" is not a number");  // U+FFFD twice
}

}  // namespace
}  // namespace identify
