// Bad cases of the fit get clear messages, not wrong numbers: a measured mode the model cannot
// produce, and channels the model cannot predict (a direction it does not know, a direction no
// DOF moves P along). A parameter stuck at a bound and no convergence are in fit_test.cpp and
// tests/cli/fit_command_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>

#include "identify/fit/fit.hpp"
#include "identify/modal/receptance.hpp"
#include "support/cli_files.hpp"
#include "support/synthetic_fit_data.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

bool HasWarningStartingWith(const FitResult& r, const std::string& prefix) {
  return std::any_of(r.warnings.begin(), r.warnings.end(),
                     [&](const std::string& w) { return w.rfind(prefix, 0) == 0; });
}

// Five DOFs give five modes; a sixth measured mode (here at 300 Hz, where the model has none) is
// left unpaired and said so, and the five the model can produce are fitted as without it.
TEST(FitMessages, AMeasuredModeTheModelCannotProduceIsUnpairedAndSaid) {
  const ChainModel model = testing::DroopRein();
  FitData data = testing::MakeSyntheticFitData(model, 0.0);
  ASSERT_EQ(data.modes.size(), 5u);
  MeasuredMode extra = data.modes.back();
  extra.f_hz = 300.0;
  extra.zeta = 0.02;
  extra.pole = std::polar(2 * M_PI * 300.0, M_PI / 2 + std::asin(0.02));
  data.modes.push_back(extra);
  FitOptions options;
  options.starts = 4;
  const FitResult r = Identify(model, data, options, nullptr);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(HasWarningStartingWith(r, "measured mode at 300.00 Hz")) << ::testing::PrintToString(r.warnings);
  int unpaired = 0;
  for (const ModeComparison& m : r.modes) {
    if (m.measured == 5) {
      EXPECT_EQ(m.model_pole, -1);
      EXPECT_EQ(m.f_fitted, 0.0);  // no number is made up for it
      ++unpaired;
    } else if (m.measured >= 0) {
      EXPECT_NEAR(m.f_fitted / m.f_measured, 1.0, 1e-4);
    }
  }
  EXPECT_EQ(unpaired, 1);
}

FrfData ReceptanceData(const ChainModel& truth, const std::vector<std::pair<char, char>>& channels) {
  const auto params = ListParameters(truth);
  const Mbk mbk = AssembleMbk(truth, params, StartValues(params));
  FrfData data;
  data.file = "frf.csv";
  data.header = {{"averages", "5"}};
  std::vector<double> f;
  for (double x = 20; x <= 200; x += 0.625) f.push_back(x);
  data.freq_hz = Eigen::Map<Eigen::VectorXd>(f.data(), static_cast<Eigen::Index>(f.size()));
  const ReceptanceMatrix H = DirectReceptance(mbk, AngularFrequencies(data.freq_hz));
  for (const auto& [a, b] : channels) {
    FrfChannel ch;
    ch.name = std::string("H") + a + b;
    ch.response = a;
    ch.excitation = b;
    ch.values = a >= 'x' && a <= 'z' ? Eigen::VectorXcd(H.col(ReceptanceColumn(a - 'x', b - 'x')))
                                     : Eigen::VectorXcd(H.col(ReceptanceColumn(0, b - 'x')));
    ch.coherence = Eigen::VectorXd::Constant(data.num_lines(), 0.99);
    data.channels.push_back(ch);
  }
  return data;
}

TEST(FitMessages, AChannelOfUnknownDirectionIsAnErrorNamingIt) {
  const ChainModel model = testing::DroopRein();
  const FrfData data = ReceptanceData(model, {{'x', 'x'}, {0, 'x'}});
  Diagnostics d;
  EXPECT_FALSE(PrepareFitData(data, model, {}, &d));
  EXPECT_NE(d.ToString().find(
                "the model cannot predict this channel: its response and excitation directions must be x, y or z"),
            std::string::npos)
      << d.ToString();
}

// A model whose DOFs move P along x and y only cannot predict Hzx: zero whatever its
// parameters. With Hzx measured on a machine that does move P along z (its first joint is
// inclined), that is an error naming the channel and the way out; at weight 0 the fit runs.
TEST(FitMessages, AChannelNoDofMovesPAlongIsAnErrorWhileItHoldsAResponse) {
  using testing::Fixed;
  using testing::Range;
  using testing::Translation;
  const ChainModel machine =
      testing::ParseOk(testing::OneBodyModel({Translation("tx", {1, 0, 0.5}, Fixed(1.2e6), Fixed(60.0)),
                                              Translation("ty", {0, 1, 0}, Fixed(4.4e6), Fixed(90.0))})
                           .dump());
  const ChainModel model =
      testing::ParseOk(testing::OneBodyModel({Translation("tx", {1, 0, 0}, Range(1e6), Range(60.0)),
                                              Translation("ty", {0, 1, 0}, Range(4e6), Range(90.0))})
                           .dump());
  const FrfData data = ReceptanceData(machine, {{'x', 'x'}, {'y', 'y'}, {'z', 'x'}});
  Diagnostics d;
  EXPECT_FALSE(PrepareFitData(data, model, {}, &d));
  const std::string text = d.ToString();
  EXPECT_NE(
      text.find("field 'Hzx': the model cannot predict this channel: no DOF of the model moves P along the sensor's z "
                "axis, so its Hzx is zero whatever the parameters, but the measured Hzx is"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("--channel-weight Hzx=0"), std::string::npos) << text;
  FitDataOptions without;
  without.channel_weights = {{"Hzx", 0.0}};
  Diagnostics d2;
  EXPECT_TRUE(PrepareFitData(data, model, without, &d2)) << d2.ToString();
}

}  // namespace
}  // namespace identify
