#include "identify/simulate/hammer_test.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "identify/common/diagnostics.hpp"
#include "identify/modal/receptance.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"
#include "identify/simulate/state_space.hpp"

#include "support/test_models.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

using testing::DroopRein;
ChainModel Calibration() {
  return LoadChainModelOrThrow(IDENTIFY_SOURCE_DIR "/tests/simulate/data/droop_rein_calibration.json");
}

HammerTestOptions NoiseFree() {
  HammerTestOptions o;
  o.force_noise_n = o.accel_noise = 0;
  o.blow_deviation_deg = 0;
  return o;
}

int Column(const FrfChannel& ch) { return ReceptanceColumn(ch.response - 'x', ch.excitation - 'x'); }

// Largest |H_test - H_ref| over lines at or above f_min, relative to the channel's peak |H_ref|.
double WorstError(const FrfData& d, const ReceptanceMatrix& H, double f_min) {
  double worst = 0;
  for (const auto& ch : d.channels) {
    const int c = Column(ch);
    const double peak = H.col(c).abs().maxCoeff();
    for (int l = 0; l < d.num_lines(); ++l)
      if (d.freq_hz[l] >= f_min) worst = std::max(worst, std::abs(ch.values[l] - H(l, c)) / peak);
  }
  return worst;
}

ReceptanceMatrix Observed(const ChainModel& m, const FrfData& d) {
  const Mbk mbk = testing::StartMbk(m);
  return ObservedReceptance(mbk, ComputePoles(mbk), AngularFrequencies(d.freq_hz));
}

TEST(HammerTest, NoiseFreePipelineIsExact) {
  // Without noise the whole chain (pulse, exact response, analog and digital anti-aliasing,
  // sampling, windows, H1, window correction, conversion) must give the model's receptance; what
  // is left is the FIR's 90 dB stop band and the record's end.
  const ChainModel model = DroopRein();
  HammerTestOptions o = NoiseFree();
  o.exp_window_tau_s = 0;  // no exponential window
  const FrfData plain = SimulateHammerTest(model, o);
  EXPECT_LT(WorstError(plain, Observed(model, plain), 2.0), 1e-5);
  const FrfData corrected = SimulateHammerTest(model, NoiseFree());  // tau 0.4 s, corrected
  EXPECT_LT(WorstError(corrected, Observed(model, corrected), 2.0), 1e-4);
  EXPECT_LT(WorstError(corrected, Observed(model, corrected), 10.0), 1e-5);
  EXPECT_EQ(corrected.HeaderValue("exp_window_correction").rfind("applied", 0), 0u);
  ASSERT_TRUE(corrected.point_layout);
  ASSERT_EQ(corrected.num_channels(), 6);
  EXPECT_EQ(corrected.channels[1].name, "Hyx");
  EXPECT_DOUBLE_EQ(corrected.freq_hz[0], 0.625);
  EXPECT_DOUBLE_EQ(corrected.freq_hz[799], 500.0);
}

TEST(HammerTest, ExtensionsAreSimulatedNotAssumed) {
  // Translations, an extra body, a coupling, gravity stiffness and a rotated accelerometer: the
  // noise-free test must see R^T H of that machine.
  ChainModel model = DroopRein();
  RigidBody tool;
  tool.name = "tool";
  tool.mass = 25;
  tool.cog = Eigen::Vector3d(2.12, 0.34, 2.58);
  tool.inertia = Eigen::Vector3d(0.3, 0.3, 0.05).asDiagonal();
  tool.parent = 3;
  model.bodies.push_back(tool);
  CompliantDof tx;
  tx.name = "tool_x";
  tx.kind = DofKind::kTranslation;
  tx.axis = Eigen::Vector3d::UnitX();
  tx.body = 4;
  tx.stiffness = {1.14e8, 1.14e8, 1.14e8, true};
  tx.damping = {3200, 3200, 3200, true};
  model.dofs.push_back(tx);
  model.points[static_cast<size_t>(model.measurement_point)].body = 4;
  StiffnessCoupling c;
  c.dof_i = 1, c.dof_j = 2, c.coefficient = {0.3, 0.3, 0.3, true};
  model.couplings.push_back(c);
  model.gravity.include_stiffness = true;
  model.observation.active = true;
  model.observation.sensor_angle_x = {0.035, 0.035, 0.035, true};
  model.observation.sensor_angle_z = {0.087, 0.087, 0.087, true};
  ASSERT_EQ(CheckMbk(model, testing::StartMbk(model)), "");
  HammerTestOptions o = NoiseFree();
  o.exp_window_tau_s = 0;
  const FrfData d = SimulateHammerTest(model, o);
  // 1e-4: the tool makes the accelerance above the band large (a 25 kg mass line), and the FIR's
  // 90 dB stop band lets 3e-5 of it alias.
  EXPECT_LT(WorstError(d, Observed(model, d), 2.0), 1e-4);
  EXPECT_NE(d.HeaderValue("simulation_sensor_rotation"), "");
}

TEST(HammerTest, WindowDecayInTheModelIsAnUncorrectedWindow) {
  ChainModel model = DroopRein();
  model.observation.active = true;
  model.observation.window_decay = {2.5, 2.5, 2.5, true};
  const FrfData d = SimulateHammerTest(model, NoiseFree());
  EXPECT_EQ(d.HeaderValue("exp_window_tau_s"), "0.4");
  EXPECT_EQ(d.HeaderValue("exp_window_correction").rfind("none", 0), 0u);
  // What such a test measures: accelerance (i w + sigma) / -(w^2) = ((s / i w)^2) H(s), s = i w + sigma.
  ReceptanceMatrix H = Observed(model, d);
  for (int l = 0; l < d.num_lines(); ++l) {
    const cd iw(0, 2 * std::numbers::pi * d.freq_hz[l]);
    H.row(l) *= std::pow((iw + 2.5) / iw, 2);
  }
  EXPECT_LT(WorstError(d, H, 2.0), 1e-5);
  // The fit's observed receptance (window power 2, from the header's accelerance conversion)
  // is the same thing.
  const Mbk mbk = testing::StartMbk(model);
  const ReceptanceMatrix Hfit = ObservedReceptance(mbk, ComputePoles(mbk), AngularFrequencies(d.freq_hz), 2);
  EXPECT_LT(WorstError(d, Hfit, 2.0), 1e-5);
}

TEST(HammerTest, HystereticJointIsTheLadderRealisation) {
  ChainModel model = DroopRein();
  model.dofs[4].damping_model = DampingModel::kHysteretic;
  model.dofs[4].loss_factor = {0.15, 0.15, 0.15, true};
  model.dofs[4].damping = {0, 0, 0, true};
  HammerTestOptions o = NoiseFree();
  o.exp_window_tau_s = 0;
  const FrfData d = SimulateHammerTest(model, o);
  const Mbk mbk = testing::StartMbk(model);
  const StateSpaceModel ss = RealiseStateSpace(model, mbk, o.hysteresis);
  const Eigen::VectorXd w = AngularFrequencies(d.freq_hz);
  const ReceptanceMatrix H = LadderReceptance(mbk, ss, (cd(0, 1) * w.cast<cd>()).eval());
  EXPECT_LT(WorstError(d, H, 2.0), 1e-5);
  EXPECT_NE(d.HeaderValue("simulation_hysteresis_gamma"), "");
}

TEST(HammerTest, DeterministicForASeed) {
  const ChainModel model = DroopRein();
  HammerTestOptions o;
  const FrfData a = SimulateHammerTest(model, o), b = SimulateHammerTest(model, o);
  o.seed = 2;
  const FrfData c = SimulateHammerTest(model, o);
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(a.channels[k].values, b.channels[k].values);
    EXPECT_EQ(a.channels[k].coherence, b.channels[k].coherence);
    EXPECT_NE(a.channels[k].values, c.channels[k].values);
  }
  // Adding an impact direction does not change the others' data (one random stream per impact).
  HammerTestOptions o3;
  o3.impacts = {'x', 'y', 'z'};
  const FrfData d = SimulateHammerTest(model, o3);
  EXPECT_FALSE(d.point_layout);
  ASSERT_EQ(d.num_channels(), 9);
  EXPECT_EQ(d.channels[8].name, "Hzz");
  EXPECT_EQ(d.channels[0].values, a.channels[0].values);
}

TEST(HammerTest, RecordsShowTheBlow) {
  HammerTestOptions o = NoiseFree();
  o.impacts = {'y'};
  o.averages = 2;
  o.blow_deviation_deg = 1.0;
  std::vector<ImpactRecord> rec;
  SimulateHammerTest(DroopRein(), o, &rec);
  ASSERT_EQ(rec.size(), 2u);
  for (const auto& r : rec) {
    EXPECT_EQ(r.direction, 'y');
    EXPECT_EQ(r.force.size(), 2048);
    // The sampled, filtered half-sine peaks near the trigger + T/2 at about P (2 ms = 2.56 samples).
    Eigen::Index kmax;
    const double fmax = r.force.maxCoeff(&kmax);
    EXPECT_NEAR(kmax / 1280.0, 0.02 + r.pulse_duration_s / 2, 1.0 / 1280);
    EXPECT_GT(fmax, 0.5 * r.peak_force_n);
    EXPECT_LT(fmax, 1.05 * r.peak_force_n);                          // band-limiting overshoots a little
    EXPECT_LT(r.force.head(10).cwiseAbs().maxCoeff(), 1e-6 * fmax);  // nothing before the blow
    const double angle = std::acos(std::clamp(r.hammer_axis.y(), -1.0, 1.0)) * 180 / std::numbers::pi;
    EXPECT_GT(angle, 0.0);
    EXPECT_LT(angle, 5.0);
  }
}

// The shipped measurement's coherence columns, by a small CSV reader (the format's own reader
// lives in measurement/ and is tested there).
std::vector<Eigen::VectorXd> ShippedCoherence(Eigen::VectorXd* f) {
  std::ifstream in(testing::SourcePath("measurements/droop_rein/frf.csv"));
  std::vector<std::vector<double>> rows;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#' || line[0] == 'f') continue;
    std::vector<double> r;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) r.push_back(std::stod(c));
    rows.push_back(r);
  }
  f->resize(static_cast<Eigen::Index>(rows.size()));
  std::vector<Eigen::VectorXd> coh(6, Eigen::VectorXd(rows.size()));
  for (size_t i = 0; i < rows.size(); ++i) {
    (*f)[static_cast<Eigen::Index>(i)] = rows[i][0];
    for (int c = 0; c < 6; ++c)
      coh[static_cast<size_t>(c)][static_cast<Eigen::Index>(i)] = rows[i][13 + static_cast<size_t>(c)];
  }
  return coh;
}

// Median coherence of each channel in 8 bands from 1 to 500 Hz (48 numbers).
std::vector<double> BandMedians(const Eigen::VectorXd& f, const std::vector<Eigen::VectorXd>& coh) {
  const double bands[][2] = {{1, 5}, {5, 10}, {10, 15}, {15, 25}, {25, 60}, {60, 150}, {150, 300}, {300, 500}};
  std::vector<double> out;
  for (const auto& c : coh)
    for (const auto& b : bands) {
      std::vector<double> v;
      for (Eigen::Index i = 0; i < f.size(); ++i)
        if (f[i] >= b[0] && f[i] < b[1]) v.push_back(c[i]);
      std::sort(v.begin(), v.end());
      out.push_back(v[v.size() / 2]);
    }
  return out;
}

double CoherenceMismatch(const ChainModel& model, HammerTestOptions o, const std::vector<double>& shipped) {
  double total = 0;
  int count = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    o.seed = seed;
    const FrfData d = SimulateHammerTest(model, o);
    std::vector<Eigen::VectorXd> coh;
    for (const auto& ch : d.channels) coh.push_back(ch.coherence);
    const auto m = BandMedians(d.freq_hz, coh);
    for (size_t k = 0; k < m.size(); ++k) total += std::abs(m[k] - shipped[k]), ++count;
  }
  return total / count;
}

TEST(HammerTest, DefaultNoiseReproducesTheShippedCoherence) {
  Eigen::VectorXd f;
  const auto coherence = ShippedCoherence(&f);
  const auto shipped = BandMedians(f, coherence);
  const ChainModel model = Calibration();
  const HammerTestOptions defaults;
  const double at_default = CoherenceMismatch(model, defaults, shipped);
  EXPECT_LT(at_default, 0.08);
  HammerTestOptions quieter = defaults, louder = defaults;
  quieter.accel_noise /= 2;
  louder.accel_noise *= 2;
  EXPECT_GT(CoherenceMismatch(model, quieter, shipped), at_default);
  EXPECT_GT(CoherenceMismatch(model, louder, shipped), at_default);
}

TEST(HammerTest, H1LiesWithinTheNoiseOfTheExactReceptance) {
  // The shipped data's settings and noise on the calibration model, 16 seeds. "Within the noise":
  // (1) one test's H1 is within 3 standard deviations (the scatter over seeds) of the exact
  // receptance at >= 95 % of all lines of every FRF, noise-dominated ones included; (2) no bias:
  // the mean of the 16 is within 3 standard errors at >= 95 % of the lines; (3) the coherence
  // tells the size of that noise: where it is >= 0.9, the scatter is the random error of an H1
  // from n averages, eps = sqrt(1 - gamma^2) / (|gamma| sqrt(2 n)) (Bendat & Piersol, Random
  // Data, eq. 9.90; about sqrt(2) eps |H| complex), times the correction's noise gain
  // g = sqrt(positive lags / sum_n exp(-2 t_n / tau)) = 2.45: multiplying the impulse response
  // by exp(+t / tau) undoes the window on the noise too, which the windowed coherence does not
  // see (the header says so).
  const ChainModel model = Calibration();
  HammerTestOptions o;
  constexpr int kSeeds = 16;
  std::vector<FrfData> runs;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    o.seed = static_cast<std::uint64_t>(seed);
    runs.push_back(SimulateHammerTest(model, o));
  }
  const ReceptanceMatrix H = Observed(model, runs[0]);
  double sum = 0;
  for (int n = 0; n < o.block_size; ++n) sum += std::exp(-2.0 * n / (o.sample_rate_hz * o.exp_window_tau_s));
  const double gain = std::sqrt(0.75 * o.block_size / sum);
  EXPECT_NEAR(gain, 2.45, 0.01);
  for (int c = 0; c < 6; ++c) {
    const int col = Column(runs[0].channels[static_cast<size_t>(c)]);
    int one_inside = 0, mean_inside = 0, lines = 0;
    std::vector<double> ratio;
    for (int l = 0; l < runs[0].num_lines(); ++l) {
      cd mean = 0;
      double coh = 0;
      for (const auto& r : runs) mean += r.channels[static_cast<size_t>(c)].values[l] / double(kSeeds);
      for (const auto& r : runs) coh += r.channels[static_cast<size_t>(c)].coherence[l] / kSeeds;
      double var = 0;
      for (const auto& r : runs) var += std::norm(r.channels[static_cast<size_t>(c)].values[l] - mean) / (kSeeds - 1);
      const double sd = std::sqrt(var);
      ++lines;
      one_inside += std::abs(runs[0].channels[static_cast<size_t>(c)].values[l] - H(l, col)) <= 3 * sd;
      mean_inside += std::abs(mean - H(l, col)) <= 3 * sd / std::sqrt(double(kSeeds));
      if (coh >= 0.9) {
        const double eps = std::sqrt((1 - coh) / (coh * 2 * o.averages));
        ratio.push_back(sd / (std::sqrt(2.0) * gain * eps * std::abs(H(l, col))));
      }
    }
    const std::string name = runs[0].channels[static_cast<size_t>(c)].name;
    EXPECT_GE(one_inside, 0.95 * lines) << name;
    EXPECT_GE(mean_inside, 0.95 * lines) << name;
    if (ratio.size() >= 10) {
      std::sort(ratio.begin(), ratio.end());
      const double median = ratio[ratio.size() / 2];
      EXPECT_GT(median, 0.5) << name << " (" << ratio.size() << " lines)";
      EXPECT_LT(median, 2.0) << name << " (" << ratio.size() << " lines)";
    }
  }
}

TEST(HammerTestOptions, ValidateNamesFieldValueAndRule) {
  HammerTestOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.averages = 0;
  EXPECT_EQ(o.Validate(), "averages = 0 violates 1 <= averages <= 10000");
  o = {};
  o.impacts = {'x', 'w'};
  EXPECT_EQ(o.Validate(), "impacts[1] = 'w' violates impacts in {x, y, z}");
  o = {};
  o.lines = 1024;
  EXPECT_EQ(o.Validate(),
            "lines = 1024 violates 1 <= lines < block_size / 2 (room for the anti-aliasing filter's transition)");
  o = {};
  o.accel_noise = -1;
  EXPECT_EQ(o.Validate(), "accel_noise = -1 violates accel_noise >= 0");
  try {
    SimulateHammerTest(DroopRein(), o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.diagnostics().first_error().message, "accel_noise = -1 violates accel_noise >= 0");
  }
}

// An amplitude-dependent joint: each blow's records are those of the linear machine whose joint has
// that blow's k s^-a and b s^a (s its peak force over the nominal), the model edited and assembled
// anew; blows of another force differ from that machine's.
TEST(HammerTest, AnAmplitudeDependentJointMeetsEachBlowAsItsOwnLinearMachine) {
  const ChainModel model = DroopRein();
  HammerTestOptions o = NoiseFree();
  o.seed = 3;
  o.disturbance.amplitude_dof = model.FindDof("gamma");
  o.disturbance.amplitude_exponent = 0.7;
  ASSERT_GE(o.disturbance.amplitude_dof, 0);
  std::vector<ImpactRecord> rec;
  SimulateHammerTest(model, o, &rec);
  ASSERT_EQ(rec.size(), 10u);
  HammerTestOptions linear = o;
  linear.disturbance = {};
  for (size_t i : {size_t{1}, size_t{7}}) {
    const double s = rec[i].peak_force_n / o.peak_force_n;
    ChainModel edited = model;
    CompliantDof& joint = edited.dofs[static_cast<size_t>(o.disturbance.amplitude_dof)];
    joint.stiffness.start *= std::pow(s, -0.7);
    joint.damping.start *= std::pow(s, 0.7);
    std::vector<ImpactRecord> same;
    SimulateHammerTest(edited, linear, &same);
    ASSERT_EQ(same.size(), rec.size());
    EXPECT_NEAR(same[i].peak_force_n, rec[i].peak_force_n, 1e-9);
    EXPECT_LT((same[i].response - rec[i].response).norm(), 1e-9 * rec[i].response.norm()) << i;
    for (size_t k = 0; k < rec.size(); ++k)
      if (std::abs(rec[k].peak_force_n / o.peak_force_n - s) > 0.02)
        EXPECT_GT((same[k].response - rec[k].response).norm(), 1e-3 * rec[k].response.norm()) << i << " " << k;
  }
  o.disturbance.amplitude_exponent = 0;
  EXPECT_EQ(o.Validate(), "disturbance.amplitude_exponent = 0 violates 0 < exponent <= 3");
  o.disturbance.amplitude_exponent = 1;
  o.disturbance.amplitude_dof = 5;
  try {
    SimulateHammerTest(model, o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.diagnostics().first_error().message, "amplitude-dependent DOF 5 violates DOF < 5 (the model's DOFs)");
  }
}

TEST(AntiAliasingFilter, FlatPassBandAndDeepStopBand) {
  const double fs = 20480;
  const Eigen::VectorXd h = AntiAliasingFilter(fs, 500, 780, 90);
  auto gain = [&](double f) {
    cd g = 0;
    const int H = static_cast<int>(h.size() - 1) / 2;
    for (int m = -H; m <= H; ++m) g += h[m + H] * std::exp(cd(0, -2 * std::numbers::pi * f * m / fs));
    return std::abs(g);
  };
  for (double f : {0.0, 100.0, 300.0, 500.0}) EXPECT_NEAR(gain(f), 1.0, 1e-4) << f;
  for (double f : {780.0, 1000.0, 5000.0, 10000.0}) EXPECT_LT(gain(f), 3.2e-5) << f;  // -90 dB
}

}  // namespace
}  // namespace identify
