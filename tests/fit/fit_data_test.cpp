// What the fit takes from a measurement: the band and its lines, each line's noise level (from
// the coherence, the averages and the hammer's scatter, in closed form on flat FRFs), what the
// header says, the channel weights, and the measured modes on the fit's channels.
#include "identify/fit/fit_data.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "identify/fit/identification_problem.hpp"

namespace identify {
namespace {

using cdouble = std::complex<double>;

// One body of 100 kg on free translations along `axes`: P moves along each of them, so the
// model predicts the channels along those axes and none other.
ChainModel TranslatingBody(const std::string& axes = "xyz") {
  ChainModel m;
  RigidBody b;
  b.name = "b";
  b.mass = 100;
  b.cog = Eigen::Vector3d(0, 0, 1);
  b.inertia = 10 * Eigen::Matrix3d::Identity();
  m.bodies.push_back(b);
  for (char a : axes) {
    CompliantDof d;
    d.name = std::string("t") + a;
    d.kind = DofKind::kTranslation;
    d.axis = Eigen::Vector3d::Unit(a - 'x');
    d.body = 0;
    d.stiffness = {1e6, 1e4, 1e8, false};
    d.damping = {200, 2, 2e4, false};
    m.dofs.push_back(d);
  }
  m.points.push_back({"P", "", 0, Eigen::Vector3d(0.1, 0.2, 1.0)});
  m.measurement_point = 0;
  return m;
}

struct ConstantChannel {
  const char* name;  // "Hab": response a, excitation b
  cdouble h;         // the same H at every line [m/N]
  double coherence;  // the same at every line; < 0: the file has none
};

// A receptance file with `lines` lines at 10, 11, 12, ... Hz, averaged 4 times.
FrfData ConstantReceptance(const std::vector<ConstantChannel>& channels, int lines = 40) {
  FrfData data;
  data.file = "flat.csv";
  data.header = {{"averages", "4"}};
  data.freq_hz = Eigen::VectorXd::LinSpaced(lines, 10.0, 10.0 + lines - 1);
  for (const ConstantChannel& c : channels) {
    FrfChannel ch;
    ch.name = c.name;
    ch.response = c.name[1];
    ch.excitation = c.name[2];
    ch.values = Eigen::VectorXcd::Constant(lines, c.h);
    if (c.coherence >= 0) ch.coherence = Eigen::VectorXd::Constant(lines, c.coherence);
    data.channels.push_back(ch);
  }
  return data;
}

// The whole measurement as the band, and no hammer scatter: the noise from the coherence alone.
FitDataOptions WholeBandNoScatter() {
  FitDataOptions o;
  o.band_lo_hz = 10;
  o.impact_scatter_deg = 0;
  return o;
}

FitData PrepareOrFail(const FrfData& data, const ChainModel& model, const FitDataOptions& options) {
  Diagnostics d;
  auto fit = PrepareFitData(data, model, options, &d);
  EXPECT_TRUE(fit) << d.ToString();
  return fit ? *fit : FitData{};
}

std::string PrepareError(const FrfData& data, const ChainModel& model, const FitDataOptions& options) {
  Diagnostics d;
  EXPECT_FALSE(PrepareFitData(data, model, options, &d));
  return d.ToString();
}

bool HasNoteContaining(const FitData& fit, const std::string& text) {
  for (const auto& n : fit.notes)
    if (n.find(text) != std::string::npos) return true;
  return false;
}

// sigma^2 = (noise + 1e-8 |H|^2) / (2 n): the noise power per line over twice the averages,
// plus a floor that keeps sigma > 0 at perfect coherence. Without coherence the noise power is
// taken as (1 % of the RMS)^2 2 n, so that sigma is 1 % of the RMS and the floor.
TEST(FitData, WithoutCoherenceTheNoiseIsOnePercentOfTheRms) {
  const cdouble h(3e-7, -4e-7);  // |H| = 5e-7
  const FitData fit = PrepareOrFail(ConstantReceptance({{"Hxx", h, -1.0}}), TranslatingBody(), WholeBandNoScatter());
  ASSERT_EQ(fit.num_channels(), 1);
  EXPECT_EQ(fit.averages, 4);
  const double expected = 5e-7 * std::sqrt(1e-4 + 1e-8 / 8);
  for (int l = 0; l < fit.num_lines(); ++l) EXPECT_NEAR(fit.channels[0].sigma[l], expected, 1e-12 * expected) << l;
  EXPECT_EQ(fit.channels[0].coherence, Eigen::VectorXd::Ones(fit.num_lines()));
}

// The H1 estimator's noise-to-signal power |H|^2 (1 - g^2) / g^2, with g^2 kept within
// [0.02, 0.9999] so that a perfect or a zero coherence still gives a finite, nonzero sigma.
TEST(FitData, TheNoiseFollowsTheCoherenceOverTheAverages) {
  const double a = 2e-7;
  const FitData fit = PrepareOrFail(ConstantReceptance({{"Hxx", a, 0.9}, {"Hyy", a, 1.0}, {"Hzz", a, 0.0}}),
                                    TranslatingBody(), WholeBandNoScatter());
  ASSERT_EQ(fit.num_channels(), 3);
  const double g2[3] = {0.9, 0.9999, 0.02};
  for (int c = 0; c < 3; ++c) {
    const double expected = a * std::sqrt(((1 - g2[c]) / g2[c] + 1e-8) / 8);
    EXPECT_NEAR(fit.channels[static_cast<size_t>(c)].sigma[7], expected, 1e-12 * expected)
        << fit.channels[static_cast<size_t>(c)].name;
  }
}

// The noise power is a running median over +-8 lines: one incoherent line among coherent ones
// (a scatter of a 5-average estimate) leaves the level where its neighbours put it.
TEST(FitData, ASingleIncoherentLineDoesNotRaiseTheNoiseLevel) {
  FrfData data = ConstantReceptance({{"Hxx", 2e-7, 0.9}});
  data.channels[0].coherence[20] = 0.05;
  const FitData fit = PrepareOrFail(data, TranslatingBody(), WholeBandNoScatter());
  EXPECT_EQ(fit.channels[0].sigma[20], fit.channels[0].sigma[0]);
  EXPECT_EQ(fit.channels[0].coherence[20], 0.05);  // the coherence itself is kept as measured
}

// A blow tilted by theta (RMS) from x leaks theta H_xy into H_xx; over n blows the mean tilt
// adds theta^2 |H_xy|^2 / (4 n) to sigma_xx^2, and the other way round. H_yy has no partner
// with response y in this file.
TEST(FitData, HammerScatterLeaksTheOtherExcitationOfTheSameResponse) {
  const double a_xx = 4e-7, a_xy = 1e-7, a_yy = 3e-7;
  FitDataOptions options = WholeBandNoScatter();
  options.impact_scatter_deg = 2.0;
  const FitData fit = PrepareOrFail(ConstantReceptance({{"Hxx", a_xx, 0.9}, {"Hxy", a_xy, 0.9}, {"Hyy", a_yy, 0.9}}),
                                    TranslatingBody(), options);
  ASSERT_EQ(fit.num_channels(), 3);
  const double theta = 2.0 * std::numbers::pi / 180.0;
  auto base2 = [](double a) { return a * a * (0.1 / 0.9 + 1e-8) / 8; };
  const double expected[3] = {std::sqrt(base2(a_xx) + theta * theta * a_xy * a_xy / 16),
                              std::sqrt(base2(a_xy) + theta * theta * a_xx * a_xx / 16), std::sqrt(base2(a_yy))};
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(fit.channels[static_cast<size_t>(c)].sigma[3], expected[c], 1e-12 * expected[c])
        << fit.channels[static_cast<size_t>(c)].name;
}

TEST(FitData, TheBandOptionOverridesTheModelsAndTakesTheLinesInside) {
  FrfData data = ConstantReceptance({{"Hxx", 2e-7, 0.9}});
  for (int l = 0; l < data.num_lines(); ++l) data.channels[0].values[l] = cdouble(l, -l);
  const ChainModel model = TranslatingBody();
  FitSettings settings;  // the model file's band
  settings.band_lo_hz = 15;
  settings.band_hi_hz = 40;
  FitDataOptions options;
  options.settings = settings;
  options.band_lo_hz = 20.5;  // between lines: the band starts at the next one
  options.band_hi_hz = 30;
  const FitData fit = PrepareOrFail(data, model, options);
  ASSERT_EQ(fit.num_lines(), 10);
  EXPECT_EQ(fit.band_lo_hz, 21);
  EXPECT_EQ(fit.band_hi_hz, 30);
  EXPECT_EQ(fit.f_hz[0], 21);
  EXPECT_DOUBLE_EQ(fit.omega[9], 2 * std::numbers::pi * 30);
  EXPECT_EQ(fit.channels[0].H[0], cdouble(11, -11));  // the measurement's line 11 is 21 Hz
  FitDataOptions by_file;
  by_file.settings = settings;
  const FitData by_model = PrepareOrFail(data, model, by_file);
  EXPECT_EQ(by_model.num_lines(), 26);  // 15 .. 40 Hz, both ends included
  EXPECT_EQ(by_model.band_lo_hz, 15);
  EXPECT_EQ(by_model.band_hi_hz, 40);
}

// A window of 16 lines must hold 15 (>= 90 %) coherent ones, so the band may begin on the last
// incoherent line before a coherent stretch.
TEST(FitData, TheAutomaticBandStartsWhereFifteenOfSixteenLinesAreCoherent) {
  FrfData data = ConstantReceptance({{"Hxx", 2e-7, 0.95}});
  for (int l = 0; l < 12; ++l) data.channels[0].coherence[l] = 0.3;
  EXPECT_EQ(AutomaticBandStart(data), data.freq_hz[11]);
  FitDataOptions options;
  options.impact_scatter_deg = 0;
  const FitData fit = PrepareOrFail(data, TranslatingBody(), options);
  EXPECT_EQ(fit.band_lo_hz, 21);
  EXPECT_EQ(fit.band_hi_hz, 49);  // no upper band anywhere: the last line
  EXPECT_TRUE(HasNoteContaining(fit, "band starts at 21 Hz")) << ::testing::PrintToString(fit.notes);
}

TEST(FitData, TheAutomaticBandStartTakesTheBestDrivingPointOnly) {
  FrfData data = ConstantReceptance({{"Hxx", 2e-7, 0.95}, {"Hyy", 2e-7, 0.95}, {"Hyx", 1e-7, 1.0}}, 60);
  for (int l = 0; l < 30; ++l) data.channels[0].coherence[l] = 0.3;
  for (int l = 0; l < 10; ++l) data.channels[1].coherence[l] = 0.3;
  EXPECT_EQ(AutomaticBandStart(data), data.freq_hz[9]);  // line by line the better of Hxx and Hyy
  data.channels[1].coherence.setConstant(0.3);
  EXPECT_EQ(AutomaticBandStart(data), data.freq_hz[29]);        // Hxx alone: the coherent cross channel does not count
  data.channels[2].response = data.channels[2].excitation = 0;  // nor does a channel of unknown direction
  EXPECT_EQ(AutomaticBandStart(data), data.freq_hz[29]);
  data.channels[0].coherence.setConstant(0.3);
  EXPECT_EQ(AutomaticBandStart(data), data.freq_hz[0]);                            // never coherent: the first line
  EXPECT_EQ(AutomaticBandStart(ConstantReceptance({{"Hxx", 2e-7, -1.0}})), 10.0);  // no coherence: the first line
}

TEST(FitData, TheHeaderGivesTheAveragesTheWindowAndTheConversion) {
  FrfData data = ConstantReceptance({{"Hxx", 2e-7, 0.9}});
  const ChainModel model = TranslatingBody();
  const FitDataOptions options = WholeBandNoScatter();
  {
    const FitData fit = PrepareOrFail(data, model, options);
    EXPECT_EQ(fit.averages, 4);
    EXPECT_EQ(fit.header_window_decay, 0.0);
  }
  data.header = {{"averages", "many"},
                 {"exp_window_correction", "none (the window is in the data)"},
                 {"exp_window_tau_s", "0.25"},
                 {"conversion", "accelerance / -(2 pi f)^2"}};
  {
    const FitData fit = PrepareOrFail(data, model, options);
    EXPECT_EQ(fit.averages, 1);
    EXPECT_EQ(fit.header_window_decay, 4.0);  // 1 / tau
    EXPECT_TRUE(HasNoteContaining(fit, "tau = 0.25 s")) << ::testing::PrintToString(fit.notes);
    EXPECT_EQ(fit.window_power, 2);
  }
  data.header = {{"averages", "0"},
                 {"exp_window_correction", "corrected"},
                 {"exp_window_tau_s", "0.25"},
                 {"conversion", "mobility / (i 2 pi f)"}};
  {
    const FitData fit = PrepareOrFail(data, model, options);
    EXPECT_EQ(fit.averages, 1);  // at least one
    EXPECT_EQ(fit.header_window_decay, 0.0);
    EXPECT_EQ(fit.window_power, 1);
  }
  data.header = {{"conversion", "none: measured as displacement"}};
  EXPECT_EQ(PrepareOrFail(data, model, options).window_power, 0);
}

// A header value the fit cannot read is a warning naming the file, the header line and the key;
// the fit goes on with what an absent key means (1 average, no window decay).
TEST(FitData, AMalformedAveragesOrWindowIsAWarningNamingFileLineAndKey) {
  FrfData data = ConstantReceptance({{"Hxx", 2e-7, 0.9}});
  data.header = {{"averages", "many"},
                 {"exp_window_correction", "none (the window is in the data)"},
                 {"exp_window_tau_s", "soon"}};
  data.header_lines = {3, 4, 5};
  Diagnostics d;
  const auto fit = PrepareFitData(data, TranslatingBody(), WholeBandNoScatter(), &d);
  ASSERT_TRUE(fit) << d.ToString();
  EXPECT_EQ(fit->averages, 1);
  EXPECT_EQ(fit->header_window_decay, 0.0);
  EXPECT_EQ(d.ToString(),
            "flat.csv:3: warning: field 'averages': averages \"many\" is not a positive integer; the noise estimate "
            "takes 1 average\n"
            "flat.csv:5: warning: field 'exp_window_tau_s': exp_window_tau_s \"soon\" is not a time >= 0 in s; the "
            "data are taken to carry no exponential window\n");
  // Zero or negative averages are as wrong; a tau of 0 is no window, and says nothing.
  data.header = {{"averages", "0"}, {"exp_window_correction", "none"}, {"exp_window_tau_s", "0"}};
  Diagnostics zero;
  ASSERT_TRUE(PrepareFitData(data, TranslatingBody(), WholeBandNoScatter(), &zero));
  EXPECT_EQ(zero.ToString(),
            "flat.csv:3: warning: field 'averages': averages \"0\" is not a positive integer; the noise estimate takes "
            "1 average\n");
  // Well-formed values, or none: no finding.
  data.header = {{"averages", "5"}, {"exp_window_correction", "none"}, {"exp_window_tau_s", "0.4"}};
  Diagnostics good;
  const auto read = PrepareFitData(data, TranslatingBody(), WholeBandNoScatter(), &good);
  ASSERT_TRUE(read);
  EXPECT_EQ(read->averages, 5);
  EXPECT_EQ(read->header_window_decay, 2.5);
  EXPECT_TRUE(good.items().empty()) << good.ToString();
}

// The model file's fit settings ride with the data they prepared: their objective weights are
// the fit's unless a command line overrides them, and a subset of the lines keeps them.
TEST(FitData, CarriesTheModelFilesSettingsAndTheirObjectiveWeights) {
  FitDataOptions options = WholeBandNoScatter();
  options.settings.weight_frequency = 2.0;
  options.settings.weight_damping = 0.5;
  options.settings.weight_receptance = 3.0;
  options.settings.weight_residue = 0.0;
  options.settings.band_hi_hz = 40;
  const FitData fit = PrepareOrFail(ConstantReceptance({{"Hxx", 2e-7, 0.9}}), TranslatingBody(), options);
  EXPECT_EQ(fit.settings.band_hi_hz, 40);
  EXPECT_EQ(fit.band_hi_hz, 40);
  const ObjectiveWeights w = ObjectiveWeightsOf(fit);
  EXPECT_EQ(w.frequency, 2.0);
  EXPECT_EQ(w.damping, 0.5);
  EXPECT_EQ(w.receptance, 3.0);
  EXPECT_EQ(w.residue, 0.0);
  EXPECT_EQ(ObjectiveWeightsOf(fit, ObjectiveWeights{1, 1, 1, 1}).frequency, 1.0);  // the command line's
  EXPECT_EQ(ObjectiveWeightsOf(SelectLines(fit, {0, 1, 2}, false)).receptance, 3.0);
  EXPECT_EQ(ObjectiveWeightsOf(FitData{}).frequency, 1.0);  // no settings: every weight 1
}

TEST(FitData, ChannelWeightsComeFromTheOptionsThenTheModelAndZeroLeavesAChannelOut) {
  const FrfData data =
      ConstantReceptance({{"Hxx", 2e-7, 0.9}, {"Hxy", 1e-7, 0.9}, {"Hyy", 2e-7, 0.9}, {"Hzx", 1e-7, 0.9}});
  const ChainModel model = TranslatingBody();
  FitDataOptions options = WholeBandNoScatter();
  options.settings.channel_weights = {{"Hxx", 2.0}, {"Hyy", 0.5}, {"Hzx", 0.0}};  // the model file's
  options.channel_weights = {{"Hxx", 3.0}};
  const FitData fit = PrepareOrFail(data, model, options);
  ASSERT_EQ(fit.num_channels(), 3);
  EXPECT_EQ(fit.channels[0].name, "Hxx");
  EXPECT_EQ(fit.channels[0].weight, 3.0);
  EXPECT_EQ(fit.channels[1].name, "Hxy");
  EXPECT_EQ(fit.channels[1].weight, 1.0);
  EXPECT_EQ(fit.channels[1].response, 0);
  EXPECT_EQ(fit.channels[1].excitation, 1);
  EXPECT_EQ(fit.channels[2].name, "Hyy");
  EXPECT_EQ(fit.channels[2].weight, 0.5);
  EXPECT_TRUE(HasNoteContaining(fit, "channel Hzx left out (weight 0)")) << ::testing::PrintToString(fit.notes);
  options.channel_weights = {{"Hxx", 0.0}, {"Hxy", 0.0}, {"Hyy", 0.0}};
  EXPECT_NE(PrepareError(data, model, options).find("no channel left to fit"), std::string::npos);
}

TEST(FitData, ANonReceptanceOrTooShortMeasurementIsRefused) {
  const ChainModel model = TranslatingBody();
  FrfData mobility = ConstantReceptance({{"Hxx", 2e-7, 0.9}});
  mobility.quantity = FrfQuantity::kMobility;
  EXPECT_NE(PrepareError(mobility, model, {}).find("the fit needs receptance data"), std::string::npos);
  EXPECT_NE(PrepareError(ConstantReceptance({{"Hxx", 2e-7, 0.9}}, 3), model, {}).find("3 frequency lines: too few"),
            std::string::npos);
  FitDataOptions narrow;
  narrow.band_lo_hz = 20;
  narrow.band_hi_hz = 22.5;
  const std::string band = PrepareError(ConstantReceptance({{"Hxx", 2e-7, 0.9}}), model, narrow);
  EXPECT_NE(band.find("the band 20-22.5 Hz holds 3 lines of the measurement (10-49 Hz)"), std::string::npos) << band;
}

// A model without a DOF along z predicts Hzx = 0. Measured at a coherence of 0.01 (clamped to
// 0.02) the channel is noise: sigma^2 = |H|^2 (49 + 1e-8) / 8, so |H| / sigma = sqrt(8 / 49)
// = 0.404 at every line; it is kept, with a note, not refused.
TEST(FitData, AChannelTheModelCannotPredictIsKeptWithANoteWhileAtItsNoiseLevel) {
  const FrfData data = ConstantReceptance({{"Hxx", 2e-7, 0.95}, {"Hzx", 1e-8, 0.01}});
  const FitData fit = PrepareOrFail(data, TranslatingBody("xy"), WholeBandNoScatter());
  ASSERT_EQ(fit.num_channels(), 2);
  EXPECT_TRUE(HasNoteContaining(fit,
                                "channel Hzx: the model predicts zero (no DOF of the model moves P along the "
                                "sensor's z axis); the measurement is at its noise level there (0.404 times, RMS)"))
      << ::testing::PrintToString(fit.notes);
}

FitData ThreeChannelFitData() {
  FitData d;
  d.f_hz = Eigen::VectorXd::LinSpaced(8, 10, 17);
  d.omega = 2 * std::numbers::pi * d.f_hz;
  d.band_lo_hz = 10;
  d.band_hi_hz = 17;
  const char* names[3] = {"Hxx", "Hxy", "Hyy"};
  for (int c = 0; c < 3; ++c) {
    FitChannel ch;
    ch.name = names[c];
    ch.H.resize(8);
    ch.sigma.resize(8);
    ch.coherence.resize(8);
    for (int l = 0; l < 8; ++l) {
      ch.H[l] = cdouble(c, l);
      ch.sigma[l] = 1.0 + l + 10 * c;
      ch.coherence[l] = 0.5 + 0.01 * l;
    }
    d.channels.push_back(ch);
  }
  d.modes.resize(2);
  return d;
}

TEST(FitData, SelectLinesKeepsTheChosenLinesOfEveryChannel) {
  const FitData d = ThreeChannelFitData();
  const std::vector<int> lines = {6, 1, 3};
  const FitData s = SelectLines(d, lines, false);
  ASSERT_EQ(s.num_lines(), 3);
  ASSERT_EQ(s.num_channels(), 3);
  for (int i = 0; i < 3; ++i) {
    const int l = lines[static_cast<size_t>(i)];
    EXPECT_EQ(s.f_hz[i], d.f_hz[l]);
    EXPECT_EQ(s.omega[i], d.omega[l]);
    for (int c = 0; c < 3; ++c) {
      const FitChannel& a = s.channels[static_cast<size_t>(c)];
      const FitChannel& b = d.channels[static_cast<size_t>(c)];
      EXPECT_EQ(a.H[i], b.H[l]);
      EXPECT_EQ(a.sigma[i], b.sigma[l]);
      EXPECT_EQ(a.coherence[i], b.coherence[l]);
    }
  }
  EXPECT_TRUE(s.modes.empty());  // they summarise lines no longer there
  EXPECT_EQ(SelectLines(d, lines, true).modes.size(), 2u);
}

// The estimator's channels in another order and without Hxy: residues follow the fit's
// channels by name, 0 for the missing one; modes outside the band are not taken.
TEST(FitData, MeasuredModesInTheBandTakeTheirResiduesByChannelName) {
  FitData d = ThreeChannelFitData();
  ModalEstimate e;
  e.channel_names = {"Hyy", "Hxx"};
  const double freqs[3] = {9.0, 12.5, 17.5};
  for (double f : freqs) {
    EstimatedMode m;
    m.f_hz = f;
    m.zeta = 0.02;
    m.f_hz_std = 0.01 * f;
    m.zeta_std = 0.001;
    m.pole = std::polar(2 * std::numbers::pi * f, std::numbers::pi / 2 + std::asin(0.02));
    m.residues.resize(2);
    m.residues << cdouble(1, f), cdouble(2, f);
    e.modes.push_back(m);
  }
  AttachMeasuredModes(e, &d);
  ASSERT_EQ(d.modes.size(), 1u);
  const MeasuredMode& m = d.modes[0];
  EXPECT_EQ(m.f_hz, 12.5);
  EXPECT_EQ(m.zeta, 0.02);
  EXPECT_EQ(m.f_hz_std, e.modes[1].f_hz_std);
  EXPECT_EQ(m.zeta_std, 0.001);
  EXPECT_EQ(m.pole, e.modes[1].pole);
  ASSERT_EQ(m.residues.size(), 3);
  EXPECT_EQ(m.residues[0], cdouble(2, 12.5));  // Hxx
  EXPECT_EQ(m.residues[1], cdouble(0, 0));     // Hxy: not estimated
  EXPECT_EQ(m.residues[2], cdouble(1, 12.5));  // Hyy
}

}  // namespace
}  // namespace identify
