// Comparing kinematic-chain variants: the paper "tested many kinematic chains" before it
// kept the five-rotation one. CompareModels fits each chain to the same measurement with the
// main job's fit (fit/fit.hpp), then asks of each what a reviewer would:
//
//   in sample     misfit per channel; AIC and BIC from the residual likelihood with the
//                 effective number of residuals (statistics.hpp);
//   held out      fits of a part of the data, each warm-started from the chain's full fit
//                 (fit/refine.hpp), predicting the rest: the excitation splits and the band
//                 folds of data_splits.hpp; the held-out misfit and loss;
//   identifiable  the worst 95 % interval of a parameter and the fit's verdict;
//   robust        the share of the multistart's starts that reached the best optimum;
//   step (ii)     how the chain's G reproduces the measured tip patterns (tip_patterns.hpp);
//
// and ranks them (ranking.hpp). The fits run in parallel: every full fit and every held-out fit
// is one task of a TaskGroup (common/parallel.hpp) of `threads` workers, a chain's held-out fits
// queued once its full fit is done; each full fit gets threads / (number of chains) threads of
// its own, at least one.
// All models must describe the same measurement point; each is fitted on the same FitData.
#pragma once

#include <string>
#include <vector>

#include "identify/common/progress.hpp"
#include "identify/compare/data_splits.hpp"
#include "identify/compare/ranking.hpp"
#include "identify/compare/statistics.hpp"
#include "identify/compare/tip_patterns.hpp"
#include "identify/fit/fit.hpp"

namespace identify {

/// The multistart size of each chain's full fit. Smaller than the main job's 64: a chain with a DOF
/// the data do not determine has a flat valley of optima that the multistart explores start by
/// start (a 12-parameter chain costs about four times a 10-parameter one), and the comparison
/// needs each chain's best optimum and the share of starts that reach it, which 16 starts of the
/// same space-filling design give on the shipped data (every variant reaches its best optimum
/// from most of them). `identify compare --starts 64` runs the main job's fit exactly.
inline constexpr int kCompareStarts = 16;

struct CompareOptions {
  CompareOptions() { fit.starts = kCompareStarts; }
  FitOptions fit;       ///< of every full fit; fit.threads: workers of the whole comparison (0: all cores)
  bool heldout = true;  ///< held-out fits (off: in-sample statistics only)
  bool excitation_splits = true;
  int max_band_folds = 8;        ///< 0: no band folds
  int heldout_iterations = 100;  ///< Levenberg-Marquardt iterations of each held-out fit
  double alpha = 0.025;          ///< one-sided significance level of the held-out test (ranking.hpp)

  /// Empty if valid, else which option breaks which rule.
  std::string Validate() const;
};

/// One held-out fit of one chain.
struct HeldOutFit {
  int split = -1;  ///< into Comparison::splits
  bool ok = false, converged = false;
  double misfit = 0;  ///< relative RMS of the predictions (coherence-weighted, as ChannelMisfit) [-]
  double chi2 = 0;    ///< mean |e|^2 / 2 over the predicted channel-lines [-]
  double seconds = 0;
};

struct ModelComparison {
  std::string label;  ///< as the tables print it (file stem)
  ChainModel model;
  FitResult fit;           ///< the full fit
  int parameters = 0;      ///< free parameters
  int unpaired_modes = 0;  ///< measured modes the fitted chain cannot produce
  InformationCriteria criteria;
  std::vector<HeldOutFit> heldout;  ///< one per split
  double heldout_misfit = 0;        ///< relative RMS of all held-out predictions, pooled over the cuts [-]
  double heldout_loss = 0;          ///< geometric mean over the cuts of HeldOutFit::chi2 (the ranked loss)
  bool identifiable = false;        ///< every free parameter identifiable and none at a bound
  std::vector<std::string> not_identifiable;
  /// The widest 95 % interval: the parameter and its factor either way (exp(1.96 sd) for
  /// log-scaled parameters; +inf at a bound or undetermined).
  std::string worst_parameter;
  double worst_factor = 0;
  double start_share = 0;  ///< starts that reached the best optimum / starts
  TipReproduction tip;
  double seconds = 0;  ///< wall clock of the tasks of this chain (full fit, held-out fits), summed
};

struct Comparison {
  std::vector<ModelComparison> models;  ///< in the input order
  std::vector<DataSplit> splits;
  std::vector<MeasuredTipPattern> patterns;
  ResidualCorrelation correlation;  ///< of the best in-sample fit's residuals
  int correlation_model = -1;       ///< which model's residuals
  Ranking ranking;
  std::vector<std::string> notes;
  int threads = 1;
  double seconds = 0;      ///< wall clock
  double cpu_seconds = 0;  ///< CPU time of the process meanwhile (every thread; what the cores did)
};

/// Fits and ranks `models` (labels parallel). `data` holds the measured modes (AttachMeasuredModes).
/// Precondition: options.Validate() is empty, models.size() == labels.size() >= 1. Never throws
/// for numerical trouble: a chain that cannot be fitted ranks last with its warnings.
Comparison CompareModels(const std::vector<ChainModel>& models, const std::vector<std::string>& labels,
                         const FitData& data, const CompareOptions& options, Progress* progress);

/// Step (ii) alone (no fit): the measured patterns and each chain's reproduction.
Comparison CompareTipPatterns(const std::vector<ChainModel>& models, const std::vector<std::string>& labels,
                              const FitData& data);

/// The receptance of `model` at `values` on the lines of `data` (lines x channels, the channels of
/// `data`). Empty if the model is not physical there.
Eigen::MatrixXcd FittedReceptance(const ChainModel& model, const FitData& data, const Eigen::VectorXd& values);

/// Standardised receptance residuals (H_model - H_meas) / sigma of `model` at `values` against
/// `data` (lines x channels; channels of weight 0 included). Empty if the model is not physical there.
Eigen::MatrixXcd StandardisedResiduals(const ChainModel& model, const FitData& data, const Eigen::VectorXd& values);

}  // namespace identify
