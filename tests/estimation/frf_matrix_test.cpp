#include "identify/estimation/frf_matrix.hpp"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <numbers>

#include "support/synthetic_frf.hpp"

namespace identify {
namespace {

FrfData Channels(const std::vector<std::pair<std::string, std::string>>& dofs,
                 FrfQuantity q = FrfQuantity::kReceptance) {
  FrfData d;
  d.quantity = q;
  d.freq_hz = Eigen::VectorXd::LinSpaced(10, 1.0, 10.0);
  for (size_t c = 0; c < dofs.size(); ++c) {
    FrfChannel ch;
    ch.name = fmt::format("c{}", c);  // ("c" + std::to_string(c) trips GCC 12's -Wrestrict false positive)
    ch.response_dof = dofs[c].first;
    ch.excitation_dof = dofs[c].second;
    ch.values = Eigen::VectorXcd::Constant(10, std::complex<double>(1.0 + c, 0.5));
    d.channels.push_back(ch);
  }
  return d;
}

TEST(FrfMatrix, ArrangesThePointLayoutAsThreeOutputsByTwoReferences) {
  const FrfData data = testing::MakePointFrf(testing::ReferenceMachineModes(), testing::AnalyserLines(100));
  const FrfMatrix H = BuildFrfMatrix(data, 0.0, 0.0);
  ASSERT_EQ(H.num_outputs(), 3);
  ASSERT_EQ(H.num_references(), 2);
  EXPECT_FALSE(H.transposed);
  EXPECT_EQ(H.channel(1, 0), data.FindChannel('y', 'x'));
  EXPECT_EQ(H.channel(2, 1), data.FindChannel('z', 'y'));
  EXPECT_EQ(H.reference_labels[1], "P:y");
}

TEST(FrfMatrix, TransposesWhenThereAreMoreExcitationsThanResponses) {
  // One accelerometer, three hammer points (a roving-hammer test): references are the responses.
  const FrfMatrix H = BuildFrfMatrix(Channels({{"1:+X", "1:+X"}, {"1:+X", "2:+X"}, {"1:+X", "3:+X"}}), 0, 0);
  EXPECT_TRUE(H.transposed);
  EXPECT_EQ(H.num_outputs(), 3);
  EXPECT_EQ(H.num_references(), 1);
  EXPECT_EQ(H.channel(2, 0), 2);
}

TEST(FrfMatrix, FallsBackToOneCommonReferenceWhenTheGridIsIncomplete) {
  const FrfMatrix H = BuildFrfMatrix(Channels({{"1:+X", "1:+X"}, {"2:+X", "2:+X"}, {"", ""}}), 0, 0);
  EXPECT_EQ(H.num_outputs(), 3);
  EXPECT_EQ(H.num_references(), 1);
  EXPECT_EQ(H.output_labels[2], "c2");
}

TEST(FrfMatrix, ConvertsToReceptanceAndWeighsUniformNoiseInTheFilesQuantity) {
  const FrfData acc = Channels({{"", ""}}, FrfQuantity::kAccelerance);
  const FrfMatrix H = BuildFrfMatrix(acc, 2.0, 5.0);
  ASSERT_EQ(H.num_lines(), 4);
  const double w = 2.0 * std::numbers::pi * 3.0;
  EXPECT_NEAR(std::abs(H.H[0][1] - std::complex<double>(1.0, 0.5) / (-w * w)), 0.0, 1e-15);
  // sigma ~ |receptance per accelerance| * rms(accelerance): w^2 / rms.
  const double rms = std::abs(std::complex<double>(1.0, 0.5));
  EXPECT_NEAR(H.weight[0][1], w * w / rms, 1e-9 * w * w / rms);
  const FrfData mob = Channels({{"", ""}}, FrfQuantity::kMobility);
  const FrfMatrix M = BuildFrfMatrix(mob, 0, 0);
  EXPECT_NEAR(std::abs(M.H[0][0] - std::complex<double>(1.0, 0.5) / std::complex<double>(0, 2 * std::numbers::pi)), 0.0,
              1e-15);
}

TEST(FrfMatrix, WeighsByTheCoherence) {
  FrfData d = Channels({{"", ""}});
  d.channels[0].coherence = Eigen::VectorXd::Constant(10, 0.8);
  const FrfMatrix H = BuildFrfMatrix(d, 0, 0);
  // sigma^2 = |H|^2 (1 - g^2) / g^2 + 1e-6 rms^2, the same on every line here.
  const double h2 = std::norm(std::complex<double>(1.0, 0.5));
  const double expected = 1.0 / std::sqrt(h2 * 0.2 / 0.8 + 1e-6 * h2);
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(H.weight[0][k], expected, 1e-12 * expected);
}

TEST(FrfMatrix, FindsTheCoherentBandAndSlicesSubBands) {
  FrfData d = Channels({{"", ""}});
  d.freq_hz = Eigen::VectorXd::LinSpaced(100, 1.0, 100.0);
  d.channels[0].values = Eigen::VectorXcd::Constant(100, 1.0);
  d.channels[0].coherence = Eigen::VectorXd::Constant(100, 0.2);
  d.channels[0].coherence.segment(30, 40).setConstant(0.99);  // lines 31..70 Hz
  const auto [lo, hi] = CoherentBand(d, 0.9);
  // The 11-line mean reaches 0.9 once 10 of the 11 lines are coherent.
  EXPECT_EQ(lo, 35.0);
  EXPECT_EQ(hi, 66.0);
  const FrfMatrix H = BuildFrfMatrix(d, 0, 0);
  const FrfMatrix S = SubBand(H, 20.0, 29.5);
  ASSERT_EQ(S.num_lines(), 10);  // 20, 21, ..., 29 Hz
  EXPECT_EQ(S.freq_hz[0], 20.0);
  EXPECT_EQ(S.lines[0], 19);
  EXPECT_EQ(S.weight[0][3], H.weight[0][22]);
}

}  // namespace
}  // namespace identify
