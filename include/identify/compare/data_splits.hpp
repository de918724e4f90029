// Held-out data for comparing chains: ways of cutting one measurement into a part to fit and a
// part to predict, and the training data of each cut.
//
//   excitation splits  fit the channels of one impact direction, predict those of the others
//                      (fit Hxx Hyx Hzx, predict Hxy Hyy Hzy; and the other way round). The
//                      measured poles are common to every channel and stay; the residues of the
//                      predicted channels are not used.
//   band folds         k-fold over frequency bands, one band around each measured mode (edges at
//                      the geometric means of neighbouring modes' frequencies, the outer folds
//                      reach the band's edges): fit the other bands, predict this one. The
//                      measured modes inside the held-out band are left out with its lines, so
//                      the fold asks whether the chain predicts a resonance it has not seen.
//                      More modes than max_folds: neighbouring modes share a fold; fewer than
//                      two: equal bands in log frequency.
//
// A cut predicts the product of its predicted channels and predicted lines (indices into the
// whole FitData); every channel-line pair is predicted exactly once by each family of cuts.
#pragma once

#include <string>
#include <vector>

#include "identify/fit/fit_data.hpp"

namespace identify {

enum class SplitKind { kExcitation, kBand };

struct DataSplit {
  SplitKind kind = SplitKind::kBand;
  std::string name;                                     ///< "fit x-impacts, predict y-impacts", "band 41.4-60.1 Hz"
  std::vector<int> fit_channels, fit_lines, fit_modes;  ///< what the fit sees
  std::vector<int> predict_channels, predict_lines;     ///< what it must predict
  double lo_hz = 0, hi_hz = 0;                          ///< band folds: the held-out band [Hz]
};

/// The excitation directions of the channels (0 x, 1 y, 2 z), each once, in order.
std::vector<int> ExcitationDirections(const FitData& data);

/// One split per excitation direction present (none with a single direction).
std::vector<DataSplit> ExcitationSplits(const FitData& data);

/// The band folds (at most `max_folds`, at least 2 when the band has enough lines).
std::vector<DataSplit> BandFolds(const FitData& data, int max_folds);

/// The FitData a split's fit sees: its channels (residues of the modes restricted to them), its
/// lines, its modes. The notes say what was held out.
FitData TrainingData(const FitData& data, const DataSplit& split);

}  // namespace identify
