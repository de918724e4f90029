#include "identify/estimation/modal_estimation.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "identify/measurement/frf_file.hpp"
#include "support/synthetic_frf.hpp"

namespace identify {
namespace {

using testing::MakePointFrf;
using testing::SyntheticMode;

struct Expected {
  double f_hz, zeta;
};

FrfData Read(const std::filesystem::path& path) {
  Diagnostics d;
  auto data = ReadFrfFile(path, &d);
  EXPECT_TRUE(data) << d.ToString();
  return data ? *data : FrfData{};
}

// Every expected mode found within the tolerances, and no other mode.
void ExpectModes(const ModalEstimate& est, const std::vector<Expected>& expected, double f_tol, double zeta_tol,
                 const std::string& what) {
  ASSERT_EQ(est.modes.size(), expected.size()) << what;
  for (size_t j = 0; j < expected.size(); ++j) {
    EXPECT_NEAR(est.modes[j].f_hz, expected[j].f_hz, f_tol * expected[j].f_hz) << what << " mode " << j + 1;
    EXPECT_NEAR(est.modes[j].zeta, expected[j].zeta, zeta_tol * expected[j].zeta) << what << " mode " << j + 1;
  }
}

TEST(ModalEstimation, FindsTheExactPolesAndResiduesOfNoiseFreeData) {
  const auto modes = testing::ReferenceMachineModes();
  const double upper = 2e-10, lower = 3e-5;
  const FrfData data = MakePointFrf(modes, testing::AnalyserLines(), 0.0, 1, upper, lower);
  const ModalEstimate est = EstimateModes(data, ModalEstimationOptions{});
  ASSERT_TRUE(est.ok()) << est.message;
  EXPECT_EQ(est.num_references, 2);
  ASSERT_EQ(est.modes.size(), modes.size());
  for (size_t j = 0; j < modes.size(); ++j) {
    const auto s = testing::PoleOf(modes[j]);
    // Noise-free data: the refined poles are the true ones to near round-off of the misfit.
    EXPECT_LT(std::abs(est.modes[j].pole - s) / std::abs(s), 1e-7) << j;
    for (int c = 0; c < 6; ++c) {
      const auto& ch = data.channels[static_cast<size_t>(c)];
      const auto R = testing::ResidueOf(modes[j], ch.response - 'x', ch.excitation - 'x');
      EXPECT_LT(std::abs(est.modes[j].residues[c] - R),
                1e-6 * std::abs(testing::ResidueOf(modes[j], 0, 0)) + 1e-6 * std::abs(R))
          << "mode " << j << " channel " << ch.name;
    }
    EXPECT_LT(est.modes[j].residue_rank_ratio, 1e-6);
  }
  for (const auto& c : est.channels) {
    EXPECT_GT(c.correlation, 1.0 - 1e-10) << c.name;
    EXPECT_LT(c.relative_error, 1e-6) << c.name;
    EXPECT_NEAR(c.upper_residual, upper, 1e-6 * upper) << c.name;
    EXPECT_NEAR(c.lower_residual, lower, 1e-6 * lower) << c.name;
  }
}

TEST(ModalEstimation, FindsTheModesOfNoisyDataAndNoOthers) {
  // 2 % noise of each channel's RMS (so that the weak cross channels are noise-dominated between
  // the modes), with the coherence that noise gives.
  const auto modes = testing::ReferenceMachineModes();
  for (unsigned seed : {1u, 2u, 3u}) {
    const FrfData data = MakePointFrf(modes, testing::AnalyserLines(), 0.02, seed);
    const ModalEstimate est = EstimateModes(data, ModalEstimationOptions{});
    std::vector<Expected> expected;
    for (const auto& m : modes) expected.push_back({m.f_hz, m.zeta});
    ExpectModes(est, expected, 0.005, 0.05, "seed " + std::to_string(seed));
    for (const auto& m : est.modes) {
      EXPECT_GT(m.f_hz_std, 0.0);
      EXPECT_GT(m.num_stable_orders, 10);
    }
  }
}

TEST(ModalEstimation, ReportsNoModesInPureNoise) {
  FrfData data = MakePointFrf({}, testing::AnalyserLines(), 0.0);
  std::mt19937 rng(5);
  std::normal_distribution<double> n01;
  for (auto& ch : data.channels) {
    for (auto& v : ch.values) v = 1e-9 * std::complex<double>(n01(rng), n01(rng));
    ch.coherence = Eigen::VectorXd::Constant(data.num_lines(), 0.05);
  }
  const ModalEstimate est = EstimateModes(data, ModalEstimationOptions{});
  EXPECT_EQ(est.status, EstimationStatus::kNoModes);
  EXPECT_TRUE(est.modes.empty());
}

TEST(ModalEstimation, RefusesABandWithTooFewLines) {
  const FrfData data = MakePointFrf(testing::ReferenceMachineModes(), testing::AnalyserLines());
  ModalEstimationOptions o;
  o.band_lo_hz = 40;
  o.band_hi_hz = 50;
  const ModalEstimate est = EstimateModes(data, o);
  EXPECT_EQ(est.status, EstimationStatus::kNumericalIssue);
  EXPECT_EQ(est.message, "the band holds 17 lines of 6 channels: too few for order 40");
  o.band_lo_hz = 600;
  o.band_hi_hz = 700;
  EXPECT_EQ(EstimateModes(data, o).message, "the band holds 0 lines of 6 channels: too few for order 40");
}

TEST(ModalEstimation, ValidatesItsOptions) {
  ModalEstimationOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.max_order = 0;
  EXPECT_EQ(o.Validate(), "option max_order = 0: must be 1 to 200");
  o = {};
  o.band_lo_hz = 50;
  o.band_hi_hz = 20;
  EXPECT_EQ(o.Validate(), "option band_hi_hz = 20: must be greater than band_lo_hz");
  o = {};
  o.max_damping_ratio = 1.5;
  EXPECT_EQ(o.Validate(), "option max_damping_ratio = 1.5: must be in (0, 1)");
}

// shared/reference-machine.md, section 8.
const std::vector<Expected> kReferenceMachine = {
    {36.10, 0.0800}, {47.60, 0.0300}, {75.89, 0.0600}, {99.58, 0.0600}, {114.89, 0.0400}};

TEST(ModalEstimation, FindsTheFiveModesOfDroopRein) {
  const FrfData data = Read(IDENTIFY_SOURCE_DIR "/measurements/droop_rein/frf.csv");
  const ModalEstimate est = EstimateModes(data, ModalEstimationOptions{});
  ASSERT_TRUE(est.ok()) << est.message;
  // Acceptance: each within 0.5 % in frequency and 10 % in damping ratio, no extra mode.
  ExpectModes(est, kReferenceMachine, 0.005, 0.10, "droop_rein");
  // The direct FRFs are fitted to better than 0.99 where they are not noise (coherence >= 0.5).
  for (const char* name : {"Hxx", "Hyy", "Hyx", "Hxy"})
    EXPECT_GT(est.channels[static_cast<size_t>(data.FindChannel(name))].correlation, 0.98) << name;
}

// Each effect's table (its README): the modes of the machine with the effect, then its additional
// modes where they rise above the noise. foundation's 19.5 Hz mode lies in the noise-dominated
// lines below the band and its 47.1 Hz mode 4 % below the 49.09 Hz one: the pair is found as one
// mode between them (checked with a wider tolerance).
struct EffectCase {
  const char* name;
  std::vector<Expected> modes;
  double f_tol = 0.01, zeta_tol = 0.15;
};

TEST(ModalEstimation, GivesASensibleTableForEveryEffectDataset) {
  const std::vector<EffectCase> cases = {
      {"extra_rotation",
       {{36.09, 0.0800}, {47.60, 0.0300}, {59.9, 0.037}, {76.49, 0.0609}, {100.22, 0.0633}, {128.34, 0.0437}}},
      {"extra_translation",
       {{30.33, 0.0567}, {47.29, 0.0230}, {61.1, 0.097}, {76.42, 0.0643}, {102.64, 0.0670}, {115.06, 0.0418}}},
      {"foundation",
       {{31.87, 0.0551}, {49.09, 0.0735}, {76.06, 0.0608}, {100.44, 0.0619}, {115.81, 0.0403}},
       0.02,
       0.15},
      {"gravity_stiffness", kReferenceMachine},
      {"gravity_stiffness_x1000",
       {{36.23, 0.0789}, {47.16, 0.0311}, {75.96, 0.0601}, {100.15, 0.0596}, {115.43, 0.0398}}},
      // Structural damping at gamma: mode 1 of the viscous fit sits 2 % lower.
      {"hysteretic_damping",
       {{36.09, 0.0806}, {47.56, 0.0311}, {75.80, 0.0663}, {100.16, 0.0765}, {114.90, 0.0407}},
       0.03,
       0.15},
      {"joint_coupling", {{34.22, 0.0888}, {47.64, 0.0291}, {75.14, 0.0576}, {100.92, 0.0591}, {115.15, 0.0411}}},
      {"missing_mass", {{34.26, 0.0749}, {47.46, 0.0313}, {74.01, 0.0600}, {98.35, 0.0590}, {114.31, 0.0380}}},
      {"sensor_misalignment", kReferenceMachine},
      {"tool_mode",
       {{36.01, 0.0799},
        {47.53, 0.0295},
        {75.27, 0.0589},
        {97.23, 0.0583},
        {111.74, 0.0403},
        {350.8, 0.032},
        {376.8, 0.031}}},
      // The window's decay left in: damping ratios are those of the README's "here" column.
      {"window_bias", {{36.13, 0.0909}, {47.62, 0.0384}, {75.92, 0.0652}, {99.61, 0.0640}, {114.91, 0.0435}}},
  };
  for (const auto& c : cases) {
    const FrfData data = Read(std::filesystem::path(IDENTIFY_SOURCE_DIR "/measurements/effects") / c.name / "frf.csv");
    const ModalEstimate est = EstimateModes(data, ModalEstimationOptions{});
    EXPECT_TRUE(est.ok()) << c.name;
    ExpectModes(est, c.modes, c.f_tol, c.zeta_tol, c.name);
  }
}

// The beam's peaks (real/pyuff_beam/README.md): 52, 142, 279, 460, 687, 959 Hz at 1 Hz lines.
TEST(ModalEstimation, FitsThePyuffBeam) {
  const FrfData data = Read(IDENTIFY_SOURCE_DIR "/measurements/real/pyuff_beam/frf.csv");
  const ModalEstimate est = EstimateModes(data, ModalEstimationOptions{});
  ASSERT_TRUE(est.ok());
  const std::vector<double> peaks = {52, 142, 279, 460, 687, 959};
  ASSERT_EQ(est.modes.size(), peaks.size());
  for (size_t j = 0; j < peaks.size(); ++j) {
    EXPECT_NEAR(est.modes[j].f_hz, peaks[j], 1.0) << j;  // within a line
    EXPECT_GT(est.modes[j].zeta, 0.0);
    EXPECT_LT(est.modes[j].zeta, 1e-3);  // "very light damping"
  }
  for (const auto& c : est.channels) EXPECT_GT(c.correlation, 0.99) << c.name;
}

TEST(ModalEstimation, ReadsAndFitsThePyuffUffExportLikeItsTextFiles) {
  const std::filesystem::path path = IDENTIFY_SHARED_DIR "/data/real/pyuff_beam/measurement.uff";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared data not present: " << path;
  const ModalEstimate uff = EstimateModes(Read(path), ModalEstimationOptions{});
  const ModalEstimate csv =
      EstimateModes(Read(IDENTIFY_SOURCE_DIR "/measurements/real/pyuff_beam/frf.csv"), ModalEstimationOptions{});
  ASSERT_EQ(uff.modes.size(), csv.modes.size());
  for (size_t j = 0; j < csv.modes.size(); ++j)
    EXPECT_NEAR(uff.modes[j].f_hz, csv.modes[j].f_hz, 1e-6 * csv.modes[j].f_hz);
}

// ModeLAB beam (real/modelab_beam/README.md): peaks 112.0, 306.9, 596.4, 974.1 Hz; half-power
// damping on run 4 0.01-0.03 %; analysis band 65-1000 Hz.
TEST(ModalEstimation, FitsTheModelabBeam) {
  const std::filesystem::path path = IDENTIFY_SHARED_DIR "/data/real/modelab_beam/frf.csv";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared data not present: " << path;
  ModalEstimationOptions o;
  o.band_lo_hz = 65;
  o.band_hi_hz = 1000;
  const ModalEstimate est = EstimateModes(Read(path), o);
  ASSERT_TRUE(est.ok());
  const std::vector<double> peaks = {112.0, 306.9, 596.4, 974.1};
  ASSERT_EQ(est.modes.size(), peaks.size());
  for (size_t j = 0; j < peaks.size(); ++j) {
    EXPECT_NEAR(est.modes[j].f_hz, peaks[j], 0.1) << j;
    EXPECT_GT(est.modes[j].zeta, 0.5e-4) << j;
    EXPECT_LT(est.modes[j].zeta, 3e-4) << j;
  }
  for (const auto& c : est.channels) EXPECT_GT(c.correlation, 0.95) << c.name;
}

}  // namespace
}  // namespace identify
