// The bad-input corpus, tests/data/bad/: each file holds one defect. Through the real command line
// (in-process, and the built binary for the exit status), each is exit status 2 and one error
// naming the file, the line or the JSON path, and what was expected; with --json the same error
// is the one JSON object {"error": {"file", "line", "field", "message"}} on stdout.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "support/run_cli.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using testing::CliRun;
using testing::RunIdentify;

struct BadInput {
  const char* file;     ///< in tests/data/bad/
  int line;             ///< 0: the finding has no line (JSON findings name a path instead)
  const char* field;    ///< "" if none
  const char* message;  ///< pinned
};

// Models: `identify check FILE` and the main job with the shipped measurement.
const BadInput kBadModels[] = {
    {"model_zero_mass.json", 0, "bodies[1].mass", "expected a mass > 0 kg, found 0"},
    {"model_negative_mass.json", 0, "bodies[3].mass", "expected a mass > 0 kg, found -1100"},
    {"model_inertia_not_positive_definite.json", 0, "bodies[1].inertia",
     "inertia tensor is not positive definite (principal moments -1021.47, 4098, 11007.5 kg m^2); expected the "
     "tensor about the COG, I_xy = -integral of x y dm"},
    {"model_axis_zero_length.json", 0, "dofs[2].axis", "axis has zero length; expected a direction such as [0, 1, 0]"},
    {"model_carried_by_nobody.json", 0, "bodies[2].carried_by",
     "no body named \"sliding_blok\" carries this body; expected \"ground\" or a body name"},
    {"model_carried_by_missing.json", 0, "bodies[3].carried_by", "missing; this field is required"},
    {"model_cycle.json", 0, "bodies[0].carried_by",
     "cycle in the kinematic chain (gantry -> spindle -> saddle -> sliding_block -> gantry -> spindle ...): every "
     "chain must end at \"ground\""},
    {"model_unknown_key.json", 0, "dofs[2].stiffness",
     "missing; this field is required (found 'stifness': a misspelling?)"},
    {"model_unknown_optional_key.json", 0, "bodies[3].descripton", "unknown key; did you mean 'description'?"},
    {"model_bounds_lower_above_upper.json", 0, "dofs[2].damping.lower", "lower bound 7.3e+06 is above upper bound 730"},
    {"model_number_overflow.json", 23, "",
     "not valid JSON: the number 7.8e400 is beyond the range of a double (magnitude up to 1.8e308)"},
    {"model_truncated.json", 32, "",
     "not valid JSON: syntax error while parsing object key - unexpected end of input; expected string literal"},
};

// Measurements: `identify modal FILE` and the main job with the shipped model.
const BadInput kBadMeasurements[] = {
    {"frf_truncated.csv", 30, "",
     "expected 19 comma-separated fields (as in the column header row), found 9 (the file ends inside this line: "
     "truncated file?)"},
    {"frf_truncated_lines.csv", 29, "lines",
     "the header says 800 lines but the file holds 3 data rows: truncated file?"},
    {"frf_wrong_column_count.csv", 29, "",
     "expected 19 comma-separated fields (as in the column header row), found 20"},
    {"frf_not_a_number.csv", 28, "Hyx_re", "\"1;2e-7\" is not a number"},
    {"frf_nan.csv", 31, "Hzx_re", "\"NaN\" is not a finite number (NaN and Inf are not allowed)"},
    {"frf_infinity.csv", 27, "Hxx_im", "\"-inf\" is not a finite number (NaN and Inf are not allowed)"},
    {"frf_frequency_decreasing.csv", 29, "freq_hz",
     "frequency 1 Hz is below the previous line's (1.875 Hz, line 28): frequencies must be strictly increasing"},
    {"frf_frequency_duplicated.csv", 29, "freq_hz",
     "frequency 1.875 Hz duplicates the previous line's (1.875 Hz, line 28): frequencies must be strictly increasing"},
    {"frf_channel_all_zeros.csv", 25, "Hzx_re", "channel 'Hzx' is zero on every line (a dead or unconnected channel?)"},
    {"uff_truncated.uff", 15, "record 12",
     "the dataset 58 that starts at line 1 holds 3 numbers, but record 7 announces 3 complex values (6 numbers): "
     "truncated file?"},
    {"uff_not_a_number.uff", 14, "record 12: value 3", "\"3.00000x-06\" is not a number"},
    {"uff_nan.uff", 14, "record 12: value 3", "\"NaN\" is not a finite number (NaN and Inf are not allowed)"},
};

std::string BadPath(const std::string& name) { return testing::SourcePath("tests/data/bad/" + name); }
const std::string kGoodModel = testing::SourcePath("models/droop_rein.json");
const std::string kGoodFrf = testing::SourcePath("measurements/droop_rein/frf.csv");

// The compiler-style line the text output must hold.
std::string ExpectedFirstError(const BadInput& b) {
  std::string s = BadPath(b.file);
  if (b.line > 0) s += ":" + std::to_string(b.line);
  s += ": error: ";
  if (*b.field) s += "field '" + std::string(b.field) + "': ";
  return s + b.message;
}

// The first error line that the text output holds.
std::string FirstError(const std::string& err) {
  const size_t at = err.find("error: ");
  if (at == std::string::npos) return "(no error in: " + err + ")";
  const size_t begin = err.rfind('\n', at);
  const size_t end = err.find('\n', at);
  return err.substr(begin == std::string::npos ? 0 : begin + 1,
                    end == std::string::npos ? std::string::npos : end - begin - 1);
}

void ExpectTextError(const std::vector<std::string>& args, const BadInput& b) {
  const CliRun r = RunIdentify(args);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(FirstError(r.err), ExpectedFirstError(b));
  EXPECT_EQ(r.out, "");  // nothing on stdout but results
}

void ExpectJsonError(std::vector<std::string> args, const BadInput& b) {
  args.push_back("--json");
  const CliRun r = RunIdentify(args);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "");
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out;
  ASSERT_EQ(j.size(), 1u) << r.out;
  const auto& e = j.at("error");
  EXPECT_EQ(e.at("file"), BadPath(b.file));
  EXPECT_EQ(e.at("line"), b.line > 0 ? nlohmann::json(b.line) : nlohmann::json(nullptr));
  EXPECT_EQ(e.at("field"), *b.field ? nlohmann::json(b.field) : nlohmann::json(nullptr));
  EXPECT_EQ(e.at("message"), b.message);
}

TEST(BadInput, EveryBadModelIsExitTwoWithItsMessage) {
  for (const BadInput& b : kBadModels) {
    SCOPED_TRACE(b.file);
    ExpectTextError({"check", BadPath(b.file)}, b);
    ExpectJsonError({"check", BadPath(b.file)}, b);
    ExpectTextError({BadPath(b.file), kGoodFrf, "-o", "/nonexistent/never-written"}, b);
    ExpectJsonError({BadPath(b.file), kGoodFrf, "-o", "/nonexistent/never-written"}, b);
  }
}

TEST(BadInput, EveryBadMeasurementIsExitTwoWithItsMessage) {
  for (const BadInput& b : kBadMeasurements) {
    SCOPED_TRACE(b.file);
    ExpectTextError({"modal", BadPath(b.file)}, b);
    ExpectJsonError({"modal", BadPath(b.file)}, b);
    ExpectTextError({kGoodModel, BadPath(b.file), "-o", "/nonexistent/never-written"}, b);
    ExpectJsonError({kGoodModel, BadPath(b.file), "-o", "/nonexistent/never-written"}, b);
  }
}

// The built program, as a shell or a script sees it: the exit status.
int BinaryStatus(const std::string& args) {
  const int status = std::system((std::string(IDENTIFY_BINARY) + " " + args + " >/dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST(BadInput, TheProgramExitsWithStatusTwo) {
  for (const BadInput& b : kBadModels) {
    EXPECT_EQ(BinaryStatus("check '" + BadPath(b.file) + "'"), 2) << b.file;
    EXPECT_EQ(BinaryStatus("check --json '" + BadPath(b.file) + "'"), 2) << b.file;
  }
  for (const BadInput& b : kBadMeasurements) {
    EXPECT_EQ(BinaryStatus("modal '" + BadPath(b.file) + "'"), 2) << b.file;
    EXPECT_EQ(BinaryStatus("'" + kGoodModel + "' '" + BadPath(b.file) + "' --json -o /nonexistent/x"), 2) << b.file;
  }
}

}  // namespace
}  // namespace identify
