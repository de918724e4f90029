#include "identify/simulate/force_history.hpp"

#include <gtest/gtest.h>

#include "identify/simulate/time_response.hpp"
#include "reference/single_dof_time_response.hpp"

namespace identify {
namespace {

std::optional<ForceHistory> Parse(const std::string& text, Diagnostics* d) {
  return ParseForceHistory(text, "force.csv", d);
}

TEST(ForceHistory, ReadsColumnsInAnyOrderAndMissingOnesAreZero) {
  Diagnostics d;
  const auto h = Parse("# a cutting force\r\ntime_s, F_z ,F_x\r\n0.5,1,2\r\n0.5001,3,4\r\n0.5002,5,6\r\n", &d);
  ASSERT_TRUE(h) << d.ToString();
  EXPECT_DOUBLE_EQ(h->t0, 0.5);
  EXPECT_NEAR(h->dt, 1e-4, 1e-15);
  ASSERT_EQ(h->force.rows(), 3);
  EXPECT_EQ(h->force.row(2), Eigen::RowVector3d(6, 0, 5));
}

TEST(ForceHistory, BadInputIsReportedWithLineAndColumn) {
  struct Case {
    const char* text;
    const char* message;
  };
  const Case cases[] = {
      {"t,F_x\n0,1\n",
       "force.csv:1: error: expected the header row 'time_s,F_x,F_y,F_z' (time_s first, then one or "
       "more of F_x, F_y, F_z), found \"t,F_x\""},
      {"time_s,F_q\n", "force.csv:1: error: field 'F_q': unknown column; expected F_x, F_y or F_z"},
      {"time_s,F_x,F_x\n", "force.csv:1: error: field 'F_x': column appears twice"},
      {"time_s,F_x\n0,1\n0.1,1;2\n", "force.csv:3: error: field 'F_x': value \"1;2\" is not a number"},
      {"time_s,F_x\n0,1\n0.1,2,3\n", "force.csv:3: error: expected 2 fields as in the header row, found 3"},
      {"time_s,F_x\n0,1\n0.1,2\n0.25,3\n",
       "force.csv:4: error: field 'time_s': value 0.25 breaks the uniform sampling: expected 0.2 (t_0 + k dt, dt = 0.1 "
       "s)"},
      {"time_s,F_x\n0,1\n", "force.csv: error: expected at least two samples"},
      {"# nothing\n", "force.csv: error: no header row 'time_s,F_x,F_y,F_z' found"},
  };
  for (const auto& c : cases) {
    Diagnostics d;
    EXPECT_FALSE(Parse(c.text, &d)) << c.text;
    ASSERT_TRUE(d.has_errors()) << c.text;
    EXPECT_EQ(d.first_error().ToString(), c.message);
  }
}

TEST(ForceHistory, ResponseFileHasHeaderColumnsAndTheExactResponse) {
  const reference::SingleDofTimeResponse osc{{50.0, 2 * 0.05 * 50 * 200, 50.0 * 200 * 200}};  // w0 = 200 rad/s
  const ChainModel model = osc.AsChainModel();
  const StateSpaceModel ss = RealiseStateSpace(model);
  Diagnostics d;
  std::string text = "time_s,F_x\n";
  for (int k = 0; k < 400; ++k) text += std::to_string(k * 1e-3) + ",1\n";
  const auto h = Parse(text, &d);
  ASSERT_TRUE(h) << d.ToString();
  const Eigen::MatrixXd y = SimulateForceHistory(ss, h->force, h->dt);
  for (int k = 0; k < 400; ++k) EXPECT_NEAR(y(k, 0), osc.StepDisplacement(k * 1e-3), 1e-9 * 2 / osc.osc.k);
  const std::string out = FormatResponseHistory(model, ss, *h, y);
  EXPECT_EQ(out.rfind("# format: response-history/1\n", 0), 0u);
  EXPECT_NE(out.find("\ntime_s,u_x,u_y,u_z,v_x,v_y,v_z,a_x,a_y,a_z\n"), std::string::npos);
  EXPECT_NE(out.find("# parameter: k_x = 2000000 N/m\n"), std::string::npos);
  EXPECT_NE(out.find("# units: time_s s, u_* m, v_* m/s, a_* m/s^2\n"), std::string::npos);
}

}  // namespace
}  // namespace identify
