// Forced lines found in the data: a vibration uncorrelated with the hammer, put into the virtual
// hammer test's records (simulate/hammer_test.hpp, TestDisturbance), is found at its frequency with
// its harmonic and the channels it reaches; a rebound the force window cut off, at its delay in the
// channels of its blow; a joint softer under a harder blow, at the mode it moves; the shipped
// measurements, which have none, show none.
#include "identify/diagnose/disturbance.hpp"
#include "identify/report/diagnose_report.hpp"

#include <gtest/gtest.h>

#include <fmt/format.h>
#include <algorithm>
#include <complex>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "identify/dynamics/mbk.hpp"
#include "identify/estimation/modal_estimation.hpp"
#include "identify/fit/fit_data.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/modal/poles.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"
#include "identify/simulate/hammer_test.hpp"

namespace identify {
namespace {

FitData Prepared(const FrfData& measured, const ChainModel& model) {
  Diagnostics d;
  FitData data = ValueOrThrow(PrepareFitData(measured, model, {}, &d), d);
  EstimateAndAttachModes(measured, &data, nullptr);
  return data;
}

FitData Shipped(const std::string& file) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  Diagnostics d;
  auto read = ReadFrfFile(file, &d);
  return Prepared(ToReceptance(ValueOrThrow(std::move(read), d)), model);
}

FitData Disturbed(const TestDisturbance& z, std::uint64_t seed) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  HammerTestOptions o;
  o.seed = seed;
  o.disturbance = z;
  return Prepared(SimulateHammerTest(model, o), model);
}

// What a pump at f (with a harmonic) leaves in the test: one forced line, found at f with its
// harmonic at 2 f. The found line, for further checks.
Disturbance FoundPump(double f, const Eigen::Vector3d& amplitude, double harmonic_ratio) {
  TestDisturbance z;
  z.forced_hz = f;
  z.forced_amplitude = amplitude;
  z.harmonic_ratio = harmonic_ratio;
  const std::vector<Disturbance> found = FindDisturbances(Disturbed(z, 7));
  EXPECT_EQ(found.size(), 1u) << f << " Hz";
  if (found.empty()) return {};
  EXPECT_EQ(found[0].kind, DisturbanceKind::kForcedLine);
  EXPECT_NEAR(found[0].f_hz, f, 0.5);
  EXPECT_FALSE(found[0].harmonics_hz.empty()) << f << " Hz";
  if (!found[0].harmonics_hz.empty()) EXPECT_NEAR(found[0].harmonics_hz[0], 2 * f, 1.0);
  return found[0];
}

TEST(Disturbance, AForcedLineAndItsHarmonicAreFoundAtTheirFrequencies) {
  // Amplitudes a few times the sensor noise (0.022 m/s^2 per sample): an ordinary pump.
  for (const double f : {47.3, 118.9, 203.4}) {
    const Disturbance line = FoundPump(f, {0.05, 0.02, 0.08}, 0.5);
    EXPECT_GE(line.channels.size(), 2u);
    EXPECT_GT(line.excess, 10.0);
  }
}

// A pump whose frequency a mode hides (NearMode leaves a mode's band unsearched: the blows'
// scatter raises it) shows at its harmonic; its fundamental is then looked for at half that,
// where it counts at the harmonic's lower factor, and named with the harmonic. A line no mode
// hides keeps its frequency (the test above).
TEST(Disturbance, AForcedLineAtAModeIsFoundFromItsHarmonic) {
  const FitData clean = Disturbed(TestDisturbance{}, 7);
  ASSERT_GE(clean.modes.size(), 3u);
  for (size_t m = 1; m < 3; ++m) FoundPump(clean.modes[m].f_hz + 0.2, {0.1, 0.05, 0.1}, 0.6);
}

// A pump without a harmonic inside a mode's half-power band: narrower than the mode makes the
// blows' scatter (the window's leakage falls within a line or two, a mode's within its half-width),
// it is found at its own frequency (before, only a harmonic's fundamental was looked for there),
// and the incoherence it raises in the mode's band is the vibration's, not a joint's.
TEST(Disturbance, AForcedLineUnderAModeIsFoundWhereItIsNarrowerThanTheMode) {
  const FitData clean = Disturbed(TestDisturbance{}, 7);
  ASSERT_GE(clean.modes.size(), 3u);
  for (size_t m = 0; m < 3; ++m) {
    const double f = clean.modes[m].f_hz + 0.5 * clean.modes[m].zeta * clean.modes[m].f_hz;
    TestDisturbance z;
    z.forced_hz = f;
    z.forced_amplitude = {0.1, 0.05, 0.1};
    const std::vector<Disturbance> found = FindDisturbances(Disturbed(z, 7));
    ASSERT_EQ(found.size(), 1u) << f << " Hz";
    EXPECT_EQ(found[0].kind, DisturbanceKind::kForcedLine) << f << " Hz";
    EXPECT_NEAR(found[0].f_hz, f, 0.5);
  }
}

// A strong vibration a few half-widths off a mode, found as a line: its leakage raises the
// incoherent power of every record of its sensor alike, the mode's band too, where a joint not
// linear in the force raises the driving point's alone (with its |H|^2). Not named a mode not
// linear in the force.
TEST(Disturbance, AStrongLineBesideAModeIsNoAmplitudeDependence) {
  const FitData clean = Disturbed(TestDisturbance{}, 7);
  ASSERT_GE(clean.modes.size(), 3u);
  for (size_t m = 0; m < 3; ++m) {
    const MeasuredMode& mode = clean.modes[m];
    TestDisturbance z;
    z.forced_hz = mode.f_hz - 2.0 * mode.zeta * mode.f_hz;
    z.forced_amplitude = {0.4, 0.4, 0.1};
    for (const Disturbance& found : FindDisturbances(Disturbed(z, 7)))
      EXPECT_NE(found.kind, DisturbanceKind::kAmplitudeDependence)
          << "line at " << z.forced_hz << " Hz, named at " << found.f_hz << " Hz";
  }
}

// A pump below the fit's band (its coherence dip is what moves an automatic band's start above
// it), its harmonic inside: searched on every line of the file, it is named at its own frequency;
// searched in the band alone, only its harmonic shows, and that was named as the line.
TEST(Disturbance, AForcedLineBelowTheBandIsFoundOnTheFilesOtherLines) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  HammerTestOptions o;
  o.seed = 7;
  o.disturbance.forced_hz = 28.0;  // below the first mode's band (36.1 Hz, zeta 8 %)
  o.disturbance.forced_amplitude = {0.1, 0.05, 0.1};
  o.disturbance.harmonic_ratio = 0.7;
  const FrfData measured = SimulateHammerTest(model, o);
  Diagnostics diagnostics;
  FitDataOptions band, every;
  band.band_lo_hz = 31.25;
  every.band_lo_hz = measured.freq_hz[0];
  FitData data = ValueOrThrow(PrepareFitData(measured, model, band, &diagnostics), diagnostics);
  EstimateAndAttachModes(measured, &data, nullptr);
  const FitData record = ValueOrThrow(PrepareFitData(measured, model, every, &diagnostics), diagnostics);
  const std::vector<Disturbance> found = FindDisturbances(data, {}, &record);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].kind, DisturbanceKind::kForcedLine);
  EXPECT_NEAR(found[0].f_hz, 28.0, 0.5);
  ASSERT_FALSE(found[0].harmonics_hz.empty());
  EXPECT_NEAR(found[0].harmonics_hz[0], 56.0, 1.0);
}

TEST(Disturbance, ALineInOneResponseAxisIsFoundInItsChannelsOnly) {
  TestDisturbance z;
  z.forced_hz = 98.3;  // 11 Hz above the nearest mode: lines within zeta f of one are not searched
  z.forced_amplitude = {0.0, 0.05, 0.0};
  const std::vector<Disturbance> found = FindDisturbances(Disturbed(z, 3));
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR(found[0].f_hz, 98.3, 0.5);
  for (const std::string& c : found[0].channels) EXPECT_EQ(c[1], 'y') << c;
}

// A line raised 100 times in the incoherent power of some channels at one line (their coherence
// lowered there). In Hxx and Hyy alone, two sensors' responses to two blows, it is chance (such
// pairs were false alarms of the blind test on tests without any disturbance); in every channel,
// as a pump shows, it is a vibration.
FitData WithIncoherentBump(FitData d, double f, const std::vector<std::string>& channels) {
  const auto l =
      static_cast<Eigen::Index>(std::lower_bound(d.f_hz.data(), d.f_hz.data() + d.num_lines(), f) - d.f_hz.data());
  for (FitChannel& ch : d.channels)
    if (channels.empty() || std::ranges::count(channels, ch.name) > 0) {
      const double g = ch.coherence[l], ratio = 100.0 * (1.0 - g) / g;  // (1 - g^2) / g^2, 100 times
      ch.coherence[l] = 1.0 / (1.0 + ratio);
    }
  return d;
}

TEST(Disturbance, ALineInTwoSensorsAtOnceIsChanceAndInEveryRecordOfOneAVibration) {
  const FitData clean = Disturbed(TestDisturbance{}, 7);
  ASSERT_TRUE(FindDisturbances(clean).empty());
  EXPECT_TRUE(FindDisturbances(WithIncoherentBump(clean, 150.0, {"Hxx", "Hyy"})).empty());
  const std::vector<Disturbance> found = FindDisturbances(WithIncoherentBump(clean, 150.0, {}));
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR(found[0].f_hz, 150.0, 1.0);
}

// The x and y axes: at this point z responds little, its channels are noise below the first mode
// and a clipped z is not seen there (nor does it weigh in the fit).
TEST(Disturbance, AClippedAxisIsFoundInBothItsChannels) {
  for (const int axis : {0, 1}) {
    TestDisturbance z;
    z.clip_channel = axis;
    z.clip_level = 0.5;
    const std::vector<Disturbance> found = FindDisturbances(Disturbed(z, 4));
    ASSERT_EQ(found.size(), 1u) << "axis " << axis;
    EXPECT_EQ(found[0].kind, DisturbanceKind::kClipping);
    for (const std::string& c : found[0].channels) EXPECT_EQ(c[1], "xyz"[axis]) << c;
    EXPECT_GT(found[0].excess, 1.0);
    EXPECT_TRUE(found[0].bands_hz.empty());
  }
}

// A y sensor cut at 39 % of its peak, on a machine whose joints are off the model's (a blind
// trial's: eval8's 26, answered as a tool mode before). Below the first mode the coherence is too
// low to judge the receptance's slope; the blow response that the analyser's lines give back (to
// 500 Hz) keeps its cut half-cycles within 2-9 % of one level, in the sensor's channel of the
// other direction's blows above all (there the largest peak is not the blow's own sharp first).
TEST(Disturbance, ASensorCutAtTwoFifthsOfItsPeakIsClippingOnAMachineOffTheModel) {
  nlohmann::json j = nlohmann::json::parse(std::ifstream("models/droop_rein.json"));
  const std::map<std::string, std::pair<double, double>> kb = {{"theta", {1.714e11, 3.501e7}},
                                                               {"beta", {8.269e9, 5.174e6}},
                                                               {"alpha", {3.879e8, 1.085e5}},
                                                               {"zeta", {1.11e9, 3.157e5}},
                                                               {"gamma", {1.197e9, 1.596e5}}};
  for (auto& dof : j["dofs"]) {
    dof["stiffness"]["start"] = kb.at(dof["name"]).first;
    dof["damping"]["start"] = kb.at(dof["name"]).second;
  }
  Diagnostics diagnostics;
  const ChainModel machine = ValueOrThrow(ParseChainModel(j.dump(), "trial_26.json", &diagnostics), diagnostics);
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  HammerTestOptions o;
  o.seed = 919172171;
  o.disturbance.clip_channel = 1;
  o.disturbance.clip_level = 0.386;
  const FrfData measured = SimulateHammerTest(machine, o);
  FitDataOptions every;
  every.band_lo_hz = measured.freq_hz[0];
  const FitData data = Prepared(measured, model);
  const FitData record = ValueOrThrow(PrepareFitData(measured, model, every, &diagnostics), diagnostics);
  const std::vector<Disturbance> found = FindDisturbances(data, {}, &record);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].kind, DisturbanceKind::kClipping);
  for (const std::string& c : found[0].channels) EXPECT_EQ(c[1], 'y') << c;
}

// The x axis's channels (Hxx driving point, Hxy cross) with the given magnitudes on the lines from
// 16.25 Hz (0.625 Hz apart; below half a first mode at 46.6 Hz), then flat up to 53 Hz, at one
// coherence.
FitData LowBand(std::vector<double> hxx, std::vector<double> hxy, double coherence) {
  FitData d;
  const int n = 60;
  hxx.resize(n, hxx.back()), hxy.resize(n, hxy.back());
  d.f_hz = Eigen::VectorXd::LinSpaced(n, 16.25, 16.25 + 0.625 * (n - 1));
  d.omega = 2 * std::numbers::pi * d.f_hz;
  for (int c = 0; c < 2; ++c) {
    FitChannel ch;
    ch.name = c == 0 ? "Hxx" : "Hxy";
    ch.response = 0;
    ch.excitation = c;
    ch.H = Eigen::Map<const Eigen::VectorXd>((c == 0 ? hxx : hxy).data(), n).cast<std::complex<double>>();
    ch.sigma = Eigen::VectorXd::Constant(n, 1e-9);
    ch.coherence = Eigen::VectorXd::Constant(n, coherence);
    d.channels.push_back(ch);
  }
  MeasuredMode m;
  m.f_hz = 46.6;
  m.residues = Eigen::VectorXcd::Zero(2);  // one per channel, as the estimator gives them
  d.modes.push_back(m);
  return d;
}

bool Clipped(const FitData& d) {
  for (const Disturbance& z : FindDisturbances(d))
    if (z.kind == DisturbanceKind::kClipping) return true;
  return false;
}

TEST(Disturbance, ANoisyFallBelowTheFirstModeIsNoClipping) {
  // A blind trial's driving-point receptance (forced line at 142 Hz, no clipping) at coherence
  // 0.55-0.8: its least-squares slope is -1.26, its scatter a factor of two.
  const std::vector<double> noisy = {2.14e-08, 8.78e-09, 1.47e-08, 1.22e-08, 8.63e-09, 1.07e-08,
                                     1.24e-08, 1.23e-08, 9.93e-09, 1.45e-08, 4.26e-09, 1.38e-08};
  const std::vector<double> flat(noisy.size(), 1e-8);
  EXPECT_FALSE(Clipped(LowBand(noisy, flat, 0.6)));
  // The same lines falling cleanly as 1/f^2 (a clipped sensor's mean, integrated twice): clipped.
  std::vector<double> mass_line;
  for (int l = 0; l < 12; ++l) mass_line.push_back(1e-8 * std::pow(16.25 / (16.25 + 0.625 * l), 2));
  EXPECT_TRUE(Clipped(LowBand(mass_line, flat, 0.99)));
  // A cross channel falling into an antiresonance while the driving point rises: not clipped.
  std::vector<double> rising;
  for (int l = 0; l < 12; ++l) rising.push_back(1e-8 * (1 + 0.02 * l));
  EXPECT_FALSE(Clipped(LowBand(rising, mass_line, 0.99)));
}

// One response axis (x), its two channels the receptance of one decaying record per unit blow:
// a(t) = exp(-zeta w t) sin(w t) at 50 Hz, cut at +-level (a sensor at its limit), on the
// analyser's grid (2048 samples at 1280 Hz, lines 0.625 .. 500 Hz, H = A / -w^2, the DFT summed
// here by hand). Below 30 Hz, noise (coherence 0.2) hides the lines: no slope to judge there.
// The measured mode is the record's own.
FitData ClippedRecord(double zeta, double level) {
  constexpr int kSamples = 2048, kLines = 800;
  constexpr double kRate = 1280.0, kHz = 50.0;
  const double w0 = 2 * std::numbers::pi * kHz;
  std::vector<double> a(kSamples);
  for (int n = 0; n < kSamples; ++n) {
    const double t = n / kRate;
    a[static_cast<size_t>(n)] = std::clamp(std::exp(-zeta * w0 * t) * std::sin(w0 * t), -level, level);
  }
  FitData d;
  d.f_hz = Eigen::VectorXd::LinSpaced(kLines, 0.625, 0.625 * kLines);
  d.omega = 2 * std::numbers::pi * d.f_hz;
  Eigen::VectorXcd H(kLines);
  for (int l = 0; l < kLines; ++l) {
    std::complex<double> A = 0;
    for (int n = 0; n < kSamples; ++n) A += a[static_cast<size_t>(n)] * std::polar(1.0, -d.omega[l] * n / kRate);
    H[l] = A / kRate / -(d.omega[l] * d.omega[l]);
  }
  for (int c = 0; c < 2; ++c) {
    FitChannel ch;
    ch.name = c == 0 ? "Hxx" : "Hxy";
    ch.response = 0;
    ch.excitation = c;
    ch.H = H;
    ch.sigma = Eigen::VectorXd::Constant(kLines, 1e-12);
    ch.coherence = (d.f_hz.array() < 30.0).select(0.2, Eigen::VectorXd::Constant(kLines, 0.99));
    d.channels.push_back(ch);
  }
  MeasuredMode m;
  m.f_hz = kHz, m.zeta = zeta;
  m.residues = Eigen::VectorXcd::Zero(2);
  d.modes.push_back(m);
  return d;
}

// A record cut at 40 % of its peak holds 10 half-cycles at the limit (at zeta = 3 %: exp(-pi
// zeta k) > 0.4 for k < 9.7); uncut, it decays from its first. A record of a lightly damped mode
// (zeta = 0.2 %) has eight half-cycles within 3 % of its first peak uncut (exp(-pi zeta k) >= 0.97
// for k <= 4.8, each sign): the mode's own decay allows them.
TEST(Disturbance, ARecordCutFlatAtItsPeaksIsClippingWhereNoiseHidesTheLowLines) {
  EXPECT_TRUE(Clipped(ClippedRecord(0.03, 0.4)));
  EXPECT_FALSE(Clipped(ClippedRecord(0.03, 10.0)));
  EXPECT_FALSE(Clipped(ClippedRecord(0.002, 10.0)));
  EXPECT_TRUE(Clipped(ClippedRecord(0.002, 0.4)));  // 460 half-cycles at the limit
}

TEST(Disturbance, TheFitDataWithoutAChannelKeepTheRestAndTheirResidues) {
  FitData data = Shipped("measurements/droop_rein/frf.csv");
  const FitData out = WithoutChannels(data, {"Hyx", "Hyy"});
  ASSERT_EQ(out.num_channels(), data.num_channels() - 2);
  for (const FitChannel& ch : out.channels) EXPECT_NE(ch.name[1], 'y');
  ASSERT_EQ(out.modes.size(), data.modes.size());
  for (size_t m = 0; m < out.modes.size(); ++m) {
    ASSERT_EQ(out.modes[m].residues.size(), out.num_channels());
    EXPECT_EQ(out.modes[m].residues[0], data.modes[m].residues[0]);          // Hxx
    EXPECT_EQ(out.modes[m].residues.tail(1)[0], data.modes[m].residues[5]);  // Hzy
  }
}

TEST(Disturbance, NoneInAnUndisturbedTest) {
  for (std::uint64_t seed : {1, 2, 3}) EXPECT_TRUE(FindDisturbances(Disturbed({}, seed)).empty()) << seed;
}

TEST(Disturbance, NoneInTheShippedMeasurements) {
  for (const char* set : {"droop_rein", "effects/tool_mode", "effects/foundation", "effects/missing_mass",
                          "effects/extra_rotation", "effects/extra_translation", "effects/joint_coupling",
                          "effects/hysteretic_damping", "effects/sensor_misalignment", "effects/window_bias",
                          "effects/gravity_stiffness", "effects/gravity_stiffness_x1000"}) {
    const std::vector<Disturbance> found = FindDisturbances(Shipped(std::string("measurements/") + set + "/frf.csv"));
    EXPECT_TRUE(found.empty()) << set << ": " << (found.empty() ? 0.0 : found[0].f_hz) << " Hz";
  }
}

// A joint softer under a harder blow (gamma, k s^-1 and b s^1): found at the mode it moves most,
// which the machine's own modes tell (each blow's machine solved apart: the model's joint edited),
// with about the scatter of that mode's frequency over the blows of the direction named; the
// same joint under blows of one force is linear and shows nothing.
TEST(Disturbance, AnAmplitudeDependentJointIsFoundAtTheModeItMovesWithItsScatter) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  const int joint = model.FindDof("gamma");
  HammerTestOptions o;
  o.seed = 1;
  o.disturbance.amplitude_dof = joint;
  o.disturbance.amplitude_exponent = 1.0;
  std::vector<ImpactRecord> records;
  const FitData data = Prepared(SimulateHammerTest(model, o, &records), model);
  // The modes of the machine a blow of s times the nominal force meets.
  auto modes_at = [&](double s) {
    ChainModel edited = model;
    edited.dofs[static_cast<size_t>(joint)].stiffness.start *= 1 / s;
    edited.dofs[static_cast<size_t>(joint)].damping.start *= s;
    const auto params = ListParameters(edited);
    const ModalSolution sol = ComputePoles(AssembleMbk(edited, params, StartValues(params)));
    std::vector<std::pair<double, double>> fz;
    for (int j : sol.modes) fz.emplace_back(NaturalFrequencyHz(sol.s[j]), DampingRatio(sol.s[j]));
    return fz;
  };
  const auto nominal = modes_at(1.0), harder = modes_at(1.1);
  size_t most = 0;  // the mode the joint moves most, in units of its damping
  for (size_t r = 0; r < nominal.size(); ++r)
    if (std::abs(harder[r].first / nominal[r].first - 1) / nominal[r].second >
        std::abs(harder[most].first / nominal[most].first - 1) / nominal[most].second)
      most = r;
  const std::vector<Disturbance> found = FindDisturbances(data);
  const auto named = std::find_if(found.begin(), found.end(), [&](const Disturbance& z) {
    return z.kind == DisturbanceKind::kAmplitudeDependence && std::abs(z.f_hz - nominal[most].first) < 1.0;
  });
  ASSERT_NE(named, found.end()) << "the mode at " << nominal[most].first << " Hz";
  EXPECT_TRUE(named->bands_hz.empty());  // its lines stay in the fit
  // That mode's frequency over the blows of the direction named: RMS of its relative deviation.
  std::vector<double> f;
  for (const ImpactRecord& r : records)
    if (r.direction == "xyz"[named->excitation]) {
      const auto at = modes_at(r.peak_force_n / o.peak_force_n);
      f.push_back(at[most].first);
    }
  ASSERT_EQ(f.size(), 5u);
  double mean = 0, var = 0;
  for (double v : f) mean += v / 5;
  for (double v : f) var += std::pow(v / mean - 1, 2) / 4;
  EXPECT_GT(named->frequency_scatter, 0.5 * std::sqrt(var));
  EXPECT_LT(named->frequency_scatter, 2.0 * std::sqrt(var));
  o.peak_force_spread = 0;  // every blow the same: one linear machine
  for (const Disturbance& z : FindDisturbances(Prepared(SimulateHammerTest(model, o), model)))
    ADD_FAILURE() << ToString(z.kind) << " at " << z.f_hz << " Hz";
}

// The double hits found in a measurement, the modes estimated again without their ripples as the
// diagnosis does.
std::vector<Disturbance> CutDoubleHitsIn(const FrfData& measured, const ChainModel& model) {
  Diagnostics diagnostics;
  FitData data = ValueOrThrow(PrepareFitData(measured, model, {}, &diagnostics), diagnostics);
  const ModalEstimate estimate = EstimateAndAttachModes(measured, &data, nullptr);
  const EstimateWithout without = [&](const std::vector<Disturbance>& hits) {
    FitData scratch = data;
    return EstimateAndAttachModes(WithoutRipples(measured, hits), &scratch, nullptr);
  };
  return FindCutDoubleHits(data, estimate, without);
}

// A test with a rebound `delay` after the blow, `ratio` times it, in impact 2 of each direction,
// and a force window closing `close` after the trigger; the double hits found in it, and per
// direction the ripple a cut rebound leaves: H1 = H (1 + a exp(-i w delay)) with a = ratio
// |F_2|^2 / sum |F_k|^2, the blow's share of the force power (a half-sine of peak P and duration T
// has |F| about P T below 1 / T).
struct DoubleHitTest {
  std::vector<Disturbance> hits;
  double expected[2] = {0, 0};
};

DoubleHitTest FoundDoubleHits(double delay, double ratio, double close, std::uint64_t seed) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  HammerTestOptions o;
  o.seed = seed;
  o.force_window_post_s = close;
  if (ratio > 0) {
    o.disturbance.double_hit_average = 2;
    o.disturbance.double_hit_delay_s = delay;
    o.disturbance.double_hit_ratio = ratio;
  }
  std::vector<ImpactRecord> records;
  const FrfData measured = SimulateHammerTest(model, o, &records);
  DoubleHitTest t;
  for (int b = 0; b < 2; ++b) {
    double all = 0, second = 0;
    for (int k = 0; k < o.averages; ++k) {
      const ImpactRecord& r = records[static_cast<size_t>(b * o.averages + k)];
      EXPECT_EQ(r.direction, "xy"[b]);
      all += std::pow(r.peak_force_n * r.pulse_duration_s, 2);
      if (k == 2) second = std::pow(r.peak_force_n * r.pulse_duration_s, 2);
    }
    t.expected[b] = ratio * second / all;
  }
  t.hits = CutDoubleHitsIn(measured, model);
  return t;
}

TEST(Disturbance, AReboundTheForceWindowCutIsFoundAtItsDelayInBothDirections) {
  for (const double delay : {0.008, 0.024}) {
    const DoubleHitTest t = FoundDoubleHits(delay, 0.2, 0.004, 5);
    ASSERT_EQ(t.hits.size(), 2u) << delay;
    for (int b = 0; b < 2; ++b) {
      const Disturbance& z = t.hits[static_cast<size_t>(b)];
      EXPECT_EQ(z.kind, DisturbanceKind::kDoubleHit);
      EXPECT_EQ(z.excitation, b);
      EXPECT_NEAR(z.delay_s, delay, 2e-4);
      EXPECT_NEAR(z.f_hz, 1 / z.delay_s, 1e-12);
      EXPECT_NEAR(std::abs(z.ripple), t.expected[b], 0.1 * t.expected[b]) << delay;
      EXPECT_EQ(z.channels.size(), 3u);
      EXPECT_TRUE(z.bands_hz.empty());  // no line is spoilt: the ripple is divided out
    }
  }
}

// The same rebound inside the force window leaves H1 unbiased: nothing to find in the FRFs.
TEST(Disturbance, AReboundTheForceWindowKeepsLeavesNoRipple) {
  EXPECT_TRUE(FoundDoubleHits(0.008, 0.2, 0.0324, 5).hits.empty());
  EXPECT_TRUE(FoundDoubleHits(0.0, 0.0, 0.004, 5).hits.empty());  // a short window alone
}

TEST(Disturbance, NoDoubleHitInTheShippedMeasurements) {
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  for (const char* set : {"droop_rein", "effects/tool_mode", "effects/foundation", "effects/missing_mass",
                          "effects/extra_rotation", "effects/extra_translation", "effects/joint_coupling",
                          "effects/hysteretic_damping", "effects/sensor_misalignment", "effects/window_bias",
                          "effects/gravity_stiffness", "effects/gravity_stiffness_x1000"}) {
    Diagnostics d;
    auto read = ReadFrfFile(std::string("measurements/") + set + "/frf.csv", &d);
    const std::vector<Disturbance> hits = CutDoubleHitsIn(ToReceptance(ValueOrThrow(std::move(read), d)), model);
    EXPECT_TRUE(hits.empty()) << set << ": " << (hits.empty() ? 0.0 : hits[0].delay_s) << " s";
  }
}

// Dividing out the ripple a double hit leaves undoes it exactly, on the channels of its blow only.
TEST(Disturbance, WithoutRipplesUndoesTheRippleOfItsDirection) {
  FrfData data;
  data.freq_hz = Eigen::VectorXd::LinSpaced(50, 1.0, 50.0);
  for (const char* name : {"Hxx", "Hxy"}) {
    FrfChannel ch;
    ch.name = name, ch.response = 'x', ch.excitation = name[2];
    ch.values = Eigen::VectorXcd::Constant(50, {2.0, -1.0});
    data.channels.push_back(ch);
  }
  Disturbance z;
  z.kind = DisturbanceKind::kDoubleHit;
  z.excitation = 0, z.delay_s = 0.013, z.ripple = {0.04, -0.01};
  FrfData rippled = data;
  for (int l = 0; l < 50; ++l)
    rippled.channels[0].values[l] *= 1.0 + z.ripple * std::polar(1.0, -2 * std::numbers::pi * data.freq_hz[l] * 0.013);
  const FrfData undone = WithoutRipples(rippled, {z});
  EXPECT_LT((undone.channels[0].values - data.channels[0].values).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_EQ(undone.channels[1].values, data.channels[1].values);
}

TEST(Disturbance, TheLinesSetAsideAreThoseAroundTheLineAndItsHarmonics) {
  FitData data;
  data.f_hz = Eigen::VectorXd::LinSpaced(100, 1.0, 100.0);
  Disturbance d;
  d.bands_hz = {{10.0, 12.0}, {20.5, 21.5}};
  const std::vector<int> kept = UndisturbedLines(data, {d});
  EXPECT_EQ(kept.size(), 100u - 3u - 1u);
  for (int l : kept) EXPECT_FALSE((data.f_hz[l] >= 10 && data.f_hz[l] <= 12) || data.f_hz[l] == 21.0);
}

// The JSON of a diagnosis of a test disturbed by z alone.
nlohmann::json JsonOfDisturbed(const Disturbance& z, double fit_shift, Diagnosis* d) {
  d->verdict = Verdict::kDisturbance;
  d->disturbances = {z};
  d->disturbance_fit_shift = fit_shift;
  const ChainModel model = LoadChainModelOrThrow("models/droop_rein.json");
  const FrfData measured;
  const FitData data;
  const DiagnoseRun run{"m.json", "frf.csv", "identify diagnose", &model, &measured, &data, nullptr, d};
  return DiagnosisJson(run);
}

// What a script reads of a disturbed test, and what the user is told.
TEST(Disturbance, TheVerdictNamesTheLineItsHarmonicsAndChannels) {
  Disturbance z;
  z.f_hz = 73.4;
  z.harmonics_hz = {146.8};
  z.channels = {"Hxx", "Hxy"};
  z.excess = 250;
  Diagnosis d;
  const nlohmann::json j = JsonOfDisturbed(z, 0.3, &d);
  EXPECT_EQ(j["verdict"], "disturbance");
  ASSERT_EQ(j["disturbances"].size(), 1u);
  EXPECT_EQ(j["disturbances"][0]["kind"], "forced_line");
  EXPECT_EQ(j["disturbances"][0]["f_hz"], 73.4);
  EXPECT_EQ(j["disturbances"][0]["harmonics_hz"], nlohmann::json::array({146.8}));
  EXPECT_EQ(j["disturbances"][0]["channels"], nlohmann::json::array({"Hxx", "Hxy"}));
  EXPECT_EQ(j["disturbances"][0]["excess"], 250.0);
  const std::string sentence = VerdictSentence(d);
  EXPECT_NE(sentence.find("forced_line at 73.4 Hz (harmonics 146.8 Hz)"), std::string::npos) << sentence;
  EXPECT_NE(sentence.find("not affected"), std::string::npos) << sentence;
}

// A double hit is told by its blow's direction and delay; scripts read its ripple as well.
TEST(Disturbance, TheVerdictNamesADoubleHitByItsDirectionAndDelay) {
  Disturbance z;
  z.kind = DisturbanceKind::kDoubleHit;
  z.excitation = 1, z.delay_s = 0.0125, z.f_hz = 80, z.ripple = {0.03, -0.04}, z.excess = 0.05;
  z.channels = {"Hxy", "Hyy", "Hzy"};
  Diagnosis d;
  const nlohmann::json j = JsonOfDisturbed(z, 2.5, &d);
  ASSERT_EQ(j["disturbances"].size(), 1u);
  EXPECT_EQ(j["disturbances"][0]["kind"], "double_hit");
  EXPECT_EQ(j["disturbances"][0]["delay_s"], 0.0125);
  EXPECT_EQ(j["disturbances"][0]["excitation"], "y");
  EXPECT_EQ(j["disturbances"][0]["ripple"], nlohmann::json::array({0.03, -0.04}));
  const std::string sentence = VerdictSentence(d);
  EXPECT_NE(sentence.find("double_hit along y, the second blow 12.5 ms after the first"), std::string::npos)
      << sentence;
}

// A clipped sensor has no frequency: the user is told its channels instead.
TEST(Disturbance, TheVerdictNamesAClippedSensorByItsChannels) {
  Diagnosis d;
  d.verdict = Verdict::kDisturbance;
  Disturbance z;
  z.kind = DisturbanceKind::kClipping;
  z.channels = {"Hyx", "Hyy"};
  z.excess = 12;
  d.disturbances = {z};
  const std::string sentence = VerdictSentence(d);
  EXPECT_NE(sentence.find("clipping in Hyx, Hyy, not a mode"), std::string::npos) << sentence;
  EXPECT_EQ(sentence.find("Hz"), std::string::npos) << sentence;
}

}  // namespace
}  // namespace identify
