// Every command (the main job, check, modal, diagnose, simulate, export, compare, stability) meets bad input
// the same way: exit status 2, one error naming the file, the line or JSON path and what was
// expected (with --json the one object {"error": {"file", "line", "field", "message"}} on stdout,
// nothing on stderr), nothing written, and an output path equal to an input refused. The
// readers' warnings reach --json too.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "support/cli_files.hpp"
#include "support/run_cli.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::CliRun;
using testing::RunIdentify;
using testing::SourcePath;

const std::string kModel = SourcePath("models/droop_rein.json");
const std::string kChain5 = SourcePath("models/variants/chain5_paper.json");
const std::string kChain4 = SourcePath("models/variants/chain4_rigid_crossbeam.json");
const std::string kFrf = SourcePath("measurements/droop_rein/frf.csv");
const std::string kBadModel = SourcePath("tests/data/bad/model_negative_mass.json");
const std::string kBadFrf = SourcePath("tests/data/bad/frf_nan.csv");
const std::string kBadUff = SourcePath("tests/data/bad/uff_truncated.uff");

struct Expected {
  std::string file;
  int line;  // 0: none
  std::string field, message;
};
const Expected kModelError{kBadModel, 0, "bodies[3].mass", "expected a mass > 0 kg, found -1100"};
const Expected kFrfError{kBadFrf, 31, "Hzx_re", "\"NaN\" is not a finite number (NaN and Inf are not allowed)"};
const Expected kUffError{kBadUff, 15, "record 12",
                         "the dataset 58 that starts at line 1 holds 3 numbers, but record 7 announces 3 complex "
                         "values (6 numbers): truncated file?"};

// `identify stability MODEL` with a half-immersion down-milling cut and EXTRA after it.
std::vector<std::string> Stability(const std::string& model, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"stability", model,       "--teeth",     "2",  "--kt",       "6e8",
                                   "--kr",      "0.3",       "--entry-deg", "90", "--exit-deg", "180",
                                   "--speeds",  "2000:8000", "--points",    "20"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

std::string Line(const std::vector<std::string>& args) {
  std::string s = "identify";
  for (const auto& a : args) s += " " + a;
  return s;
}

// Text and --json, both: exit 2, the compiler-style line on stderr, the error object on stdout.
void ExpectBadInput(std::vector<std::string> args, const Expected& e) {
  SCOPED_TRACE(Line(args));
  const CliRun text = RunIdentify(args);
  EXPECT_EQ(text.status, 2) << text.err;
  EXPECT_EQ(text.out, "");
  std::string where = e.file + (e.line > 0 ? ":" + std::to_string(e.line) : "") + ": error: ";
  if (!e.field.empty()) where += "field '" + e.field + "': ";
  EXPECT_NE(text.err.find(where + e.message), std::string::npos) << text.err;

  args.push_back("--json");
  const CliRun r = RunIdentify(args);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "");
  json j;
  ASSERT_NO_THROW(j = json::parse(r.out)) << r.out;
  ASSERT_EQ(j.size(), 1u) << r.out;
  EXPECT_EQ(j["error"]["file"], json(e.file));
  EXPECT_EQ(j["error"]["line"], e.line > 0 ? json(e.line) : json(nullptr));
  EXPECT_EQ(j["error"]["field"], e.field.empty() ? json(nullptr) : json(e.field));
  EXPECT_EQ(j["error"]["message"], e.message);
}

// A run that must refuse to write onto an input: the option and the paths its error names.
struct OverwriteRun {
  std::vector<std::string> args;
  std::string field, output, input;
};

class EveryCommand : public ::testing::Test {
 protected:
  // The inputs of the overwrite tests: model.json, frf.csv and force.csv, and out/diagnosis.json
  // (the model where diagnose writes).
  void WriteInputs() {
    fs::copy_file(kModel, dir_ / "model.json");
    fs::copy_file(kFrf, dir_ / "frf.csv");
    fs::create_directories(dir_ / "out");
    fs::copy_file(kModel, dir_ / "out/diagnosis.json");
    testing::WriteText(dir_ / "force.csv", "time_s,F_x\n0,0\n0.001,100\n0.002,0\n");
  }

  // Each run refused with its error, every input as it was, nothing else written.
  void ExpectRefused(const std::vector<OverwriteRun>& runs) {
    const std::string model_text = testing::ReadText(dir_ / "model.json"),
                      frf_text = testing::ReadText(dir_ / "frf.csv");
    const std::string force_text = testing::ReadText(dir_ / "force.csv");
    for (const auto& run : runs) {
      std::vector<std::string> args = run.args;
      args.push_back("--json");
      SCOPED_TRACE(Line(args));
      const CliRun r = RunIdentify(args);
      EXPECT_EQ(r.status, 2) << r.out;
      json j;
      ASSERT_NO_THROW(j = json::parse(r.out)) << r.out;
      EXPECT_EQ(j["error"]["field"], run.field);
      EXPECT_EQ(j["error"]["message"], "output path '" + run.output + "' is the input '" + run.input +
                                           "': refusing to overwrite an input; choose another output path");
    }
    EXPECT_EQ(testing::ReadText(dir_ / "model.json"), model_text);
    EXPECT_EQ(testing::ReadText(dir_ / "frf.csv"), frf_text);
    EXPECT_EQ(testing::ReadText(dir_ / "out/diagnosis.json"), model_text);
    EXPECT_EQ(testing::ReadText(dir_ / "force.csv"), force_text);
    EXPECT_EQ(dir_.Entries(), (std::vector<std::string>{"force.csv", "frf.csv", "model.json", "out"}));
  }

  testing::TempDir dir_;
};

TEST_F(EveryCommand, ABadModelIsExitTwoWithFileAndPath) {
  const std::string out = dir_ / "out";
  const std::vector<std::vector<std::string>> runs = {
      {kBadModel, kFrf, "-o", out},
      {"check", kBadModel},
      {"diagnose", kBadModel, kFrf, "-o", out},
      {"simulate", kBadModel, "-o", dir_ / "sim.csv"},
      {"export", kBadModel, "--format", "modal", "-o", dir_ / "modal.json"},
      {"export", kBadModel, "--format", "statespace", "-o", dir_ / "ss.json"},
      {"compare", kBadModel, kChain5, kFrf},
  };
  for (const auto& args : runs) ExpectBadInput(args, kModelError);
  EXPECT_TRUE(dir_.Entries().empty()) << "a bad input writes nothing";
}

// The same with a report to write (stability's -o writes one).
TEST_F(EveryCommand, ABadModelIsExitTwoWithFileAndPathWithAReport) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();
  const std::vector<std::vector<std::string>> runs = {
      {"compare", kChain5, kBadModel, kFrf, "--report", dir_ / "compare.html"},
      Stability(kBadModel, {"-o", dir_ / "out"}),
  };
  for (const auto& args : runs) ExpectBadInput(args, kModelError);
  EXPECT_TRUE(dir_.Entries().empty()) << "a bad input writes nothing";
}

TEST_F(EveryCommand, ABadMeasurementIsExitTwoWithFileAndLine) {
  const std::string out = dir_ / "out";
  for (const auto& [bad, expected] : {std::pair{kBadFrf, kFrfError}, std::pair{kBadUff, kUffError}}) {
    const std::vector<std::vector<std::string>> runs = {
        {kModel, bad, "-o", out},
        {"modal", bad, "--stab", dir_ / "stab.html"},
        {"diagnose", kModel, bad, "-o", out},
        {"compare", kChain5, kChain4, bad},
        {"compare", kChain5, kChain4, bad, "--patterns-only"},
    };
    for (const auto& args : runs) ExpectBadInput(args, expected);
  }
  EXPECT_TRUE(dir_.Entries().empty()) << "a bad input writes nothing";
}

TEST_F(EveryCommand, ABadMeasurementIsExitTwoWithFileAndLineWithAReport) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();
  for (const auto& [bad, expected] : {std::pair{kBadFrf, kFrfError}, std::pair{kBadUff, kUffError}}) {
    ExpectBadInput(Stability(kModel, {"--frf", bad, "--no-band", "-o", dir_ / "out"}), expected);
  }
  EXPECT_TRUE(dir_.Entries().empty()) << "a bad input writes nothing";
}

TEST_F(EveryCommand, AnUnknownOptionOrAMissingFileIsExitTwoAsJson) {
  const std::vector<std::vector<std::string>> runs = {
      {kModel, kFrf, "--frobnicate"},
      {"check", kModel, "--frobnicate"},
      {"modal", kFrf, "--frobnicate"},
      {"diagnose", kModel, kFrf, "--frobnicate"},
      {"diagnose", kModel},
      {"diagnose", kModel, kFrf, "--effects", "gravity,teleportation", "-o", dir_ / "out"},
      {"simulate", kModel, "--frobnicate"},
      {"simulate", kModel, "--force", dir_ / "missing.csv", "-o", dir_ / "r.csv"},
      {"export", kModel, "--frobnicate"},
      {"export", dir_ / "missing.json", "--format", "modal", "-o", dir_ / "m.json"},
      {"compare", kChain5, kChain4, kFrf, "--frobnicate"},
      {"compare", kChain5, kChain4, dir_ / "missing.csv"},
      Stability(kModel, {"--frobnicate"}),
      Stability(kModel, {"--frf", dir_ / "missing.csv", "-o", dir_ / "out"}),
  };
  for (const auto& args : runs) {
    std::vector<std::string> with_json = args;
    with_json.push_back("--json");
    SCOPED_TRACE(Line(with_json));
    const CliRun r = RunIdentify(with_json);
    EXPECT_EQ(r.status, 2) << r.out;
    EXPECT_EQ(r.err, "");
    json j;
    ASSERT_NO_THROW(j = json::parse(r.out)) << r.out;
    ASSERT_EQ(j.size(), 1u) << r.out;
    for (const char* key : {"file", "line", "field", "message"}) EXPECT_TRUE(j["error"].contains(key)) << key;
    EXPECT_FALSE(j["error"]["message"].get<std::string>().empty());
    EXPECT_EQ(RunIdentify(args).status, 2);
  }
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(EveryCommand, NoCommandOverwritesAnInput) {
  WriteInputs();
  const std::string model = dir_ / "model.json", frf = dir_ / "frf.csv";
  ExpectRefused({
      {{"modal", frf, "--stab", frf}, "--stab", frf, frf},
      {{"diagnose", dir_ / "out/diagnosis.json", frf, "-o", dir_ / "out"},
       "-o",
       dir_ / "out/diagnosis.json",
       dir_ / "out/diagnosis.json"},
      {{"simulate", model, "-o", model}, "--output", model, model},
      {{"simulate", model, "--force", dir_ / "force.csv", "-o", dir_ / "force.csv"},
       "--output",
       dir_ / "force.csv",
       dir_ / "force.csv"},
      {{"export", model, "--format", "uff", "-o", model}, "--output", model, model},
  });
}

TEST_F(EveryCommand, NoReportOverwritesAnInput) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();
  WriteInputs();
  const std::string model = dir_ / "model.json", frf = dir_ / "frf.csv";
  ExpectRefused({
      {{model, frf, "--report", frf, "-o", dir_ / "fit"}, "--report", frf, frf},
      {{"diagnose", model, frf, "--report", model, "-o", dir_ / "d"}, "--report", model, model},
      {{"compare", kChain5, kChain4, frf, "--report", frf, "--patterns-only"}, "--report", frf, frf},
      {Stability(model, {"--no-band", "--report", model}), "--report", model, model},
  });
}

}  // namespace
}  // namespace identify
