#include "identify/compare/data_splits.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "support/synthetic_fit_data.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

FitData Data() { return testing::MakeSyntheticFitData(testing::DroopRein(), 0.0); }

// How often each (channel, line) is predicted by a family of cuts.
std::vector<std::vector<int>> PredictionCounts(const FitData& d, const std::vector<DataSplit>& splits) {
  std::vector<std::vector<int>> n(static_cast<size_t>(d.num_channels()),
                                  std::vector<int>(static_cast<size_t>(d.num_lines()), 0));
  for (const auto& s : splits)
    for (int c : s.predict_channels)
      for (int l : s.predict_lines) ++n[static_cast<size_t>(c)][static_cast<size_t>(l)];
  return n;
}

TEST(DataSplits, ExcitationSplitsPredictEveryChannelOnceFromTheOtherImpact) {
  const FitData d = Data();
  const auto splits = ExcitationSplits(d);
  ASSERT_EQ(splits.size(), 2u);
  EXPECT_EQ(splits[0].name, "fit x-impacts, predict y-impacts");
  EXPECT_EQ(splits[1].name, "fit y-impacts, predict x-impacts");
  for (const auto& s : splits) {
    EXPECT_EQ(s.kind, SplitKind::kExcitation);
    for (int c : s.fit_channels)
      for (int p : s.predict_channels)
        EXPECT_NE(d.channels[static_cast<size_t>(c)].excitation, d.channels[static_cast<size_t>(p)].excitation);
    EXPECT_EQ(static_cast<int>(s.fit_lines.size()), d.num_lines());
    EXPECT_EQ(s.fit_modes.size(), d.modes.size());
  }
  for (const auto& row : PredictionCounts(d, splits))
    for (int n : row) EXPECT_EQ(n, 1);
}

TEST(DataSplits, OneExcitationDirectionGivesNoExcitationSplit) {
  FitData d = Data();
  d.channels.resize(3);
  EXPECT_TRUE(ExcitationSplits(d).empty());
}

TEST(DataSplits, BandFoldsSurroundEachModeAndPredictEveryLineOnce) {
  const FitData d = Data();
  ASSERT_EQ(d.modes.size(), 5u);
  const auto folds = BandFolds(d, 8);
  ASSERT_EQ(folds.size(), 5u);
  for (size_t k = 0; k < folds.size(); ++k) {
    const DataSplit& s = folds[k];
    EXPECT_EQ(s.kind, SplitKind::kBand);
    // The held-out band holds mode k and no other; the fit keeps the other four.
    EXPECT_GE(d.modes[k].f_hz, s.lo_hz);
    EXPECT_LT(d.modes[k].f_hz, s.hi_hz);
    EXPECT_EQ(s.fit_modes.size(), 4u);
    EXPECT_EQ(std::count(s.fit_modes.begin(), s.fit_modes.end(), static_cast<int>(k)), 0);
    // Edges at the geometric means of neighbouring modes.
    if (k > 0) {
      EXPECT_NEAR(s.lo_hz, std::sqrt(d.modes[k - 1].f_hz * d.modes[k].f_hz), 1e-9);
    }
    if (k + 1 < folds.size()) {
      EXPECT_NEAR(s.hi_hz, std::sqrt(d.modes[k].f_hz * d.modes[k + 1].f_hz), 1e-9);
    }
    EXPECT_EQ(s.fit_lines.size() + s.predict_lines.size(), static_cast<size_t>(d.num_lines()));
    for (int l : s.predict_lines) {
      EXPECT_GE(d.f_hz[l], s.lo_hz);
      EXPECT_LE(d.f_hz[l], s.hi_hz);
    }
  }
  EXPECT_EQ(folds.front().lo_hz, d.f_hz[0]);
  EXPECT_EQ(folds.back().hi_hz, d.f_hz[d.num_lines() - 1]);
  for (const auto& row : PredictionCounts(d, folds))
    for (int n : row) EXPECT_EQ(n, 1);
}

TEST(DataSplits, FewerFoldsThanModesGroupNeighbouringModes) {
  const FitData d = Data();
  const auto folds = BandFolds(d, 2);
  ASSERT_EQ(folds.size(), 2u);
  // Five modes in two groups: the first two, then three (edge between modes 2 and 3).
  EXPECT_NEAR(folds[0].hi_hz, std::sqrt(d.modes[1].f_hz * d.modes[2].f_hz), 1e-9);
  EXPECT_EQ(folds[0].fit_modes, (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(folds[1].fit_modes, (std::vector<int>{0, 1}));
  EXPECT_TRUE(BandFolds(d, 1).empty());
  EXPECT_TRUE(BandFolds(d, 0).empty());
}

TEST(DataSplits, WithoutModesTheFoldsAreEqualInLogFrequency) {
  FitData d = Data();
  d.modes.clear();
  const auto folds = BandFolds(d, 8);
  ASSERT_EQ(folds.size(), 4u);
  const double lo = d.f_hz[0], hi = d.f_hz[d.num_lines() - 1];
  for (size_t k = 1; k < folds.size(); ++k) EXPECT_NEAR(folds[k].lo_hz, lo * std::pow(hi / lo, k / 4.0), 1e-9);
}

TEST(DataSplits, TrainingDataKeepsWhatTheCutFits) {
  const FitData d = Data();
  const DataSplit ex = ExcitationSplits(d)[1];  // fit the y impacts
  const FitData t = TrainingData(d, ex);
  ASSERT_EQ(t.num_channels(), 3);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(t.channels[static_cast<size_t>(k)].name,
              d.channels[static_cast<size_t>(ex.fit_channels[static_cast<size_t>(k)])].name);
    EXPECT_EQ(t.channels[static_cast<size_t>(k)].excitation, 1);
  }
  ASSERT_EQ(t.modes.size(), d.modes.size());
  for (size_t i = 0; i < t.modes.size(); ++i) {
    ASSERT_EQ(t.modes[i].residues.size(), 3);
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(t.modes[i].residues[k], d.modes[i].residues[ex.fit_channels[static_cast<size_t>(k)]]);
  }
  EXPECT_EQ(t.notes.back(), "held out: fit y-impacts, predict x-impacts");

  const DataSplit band = BandFolds(d, 8)[2];
  const FitData b = TrainingData(d, band);
  EXPECT_EQ(b.num_channels(), d.num_channels());
  ASSERT_EQ(b.num_lines(), static_cast<int>(band.fit_lines.size()));
  for (int i = 0; i < b.num_lines(); ++i) {
    const int l = band.fit_lines[static_cast<size_t>(i)];
    EXPECT_EQ(b.f_hz[i], d.f_hz[l]);
    EXPECT_EQ(b.omega[i], d.omega[l]);
    EXPECT_EQ(b.channels[4].H[i], d.channels[4].H[l]);
    EXPECT_EQ(b.channels[4].sigma[i], d.channels[4].sigma[l]);
  }
  EXPECT_EQ(b.modes.size(), 4u);
}

}  // namespace
}  // namespace identify
