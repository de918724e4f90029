#include "identify/common/diagnostics.hpp"

#include <gtest/gtest.h>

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

TEST(Diagnostics, IoErrorNamesThePathItCouldNotWrite) {
  try {
    throw IoError("out/report.html", "cannot write: No space left on device");
  } catch (const IoError& e) {
    ASSERT_EQ(e.diagnostics().num_errors(), 1);
    EXPECT_EQ(e.diagnostics().first_error().file, "out/report.html");
    EXPECT_EQ(e.diagnostics().first_error().line, 0);
    EXPECT_STREQ(e.what(), "out/report.html: error: cannot write: No space left on device");
  }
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
