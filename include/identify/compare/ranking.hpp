// The ranking rule of `identify compare`: which chain the data support, and one plain sentence
// that says why, written from the numbers.
//
//  1. Prediction first. The reference is the model with the smallest held-out loss (geometric
//     mean over data_splits.hpp's cuts of the mean squared standardised prediction error). Every
//     other model is tested against it cut by cut (statistics.hpp: paired t test on the log
//     ratios of the cuts' losses, k - 1 degrees of freedom): it predicts significantly worse when
//     the one-sided p-value is below alpha (0.025). A richer model must so beat a simpler one by
//     more than the spread of the cuts, that is by more than noise.
//  2. Among the models that predict as well as the reference (the difference is within noise),
//     those whose every parameter is identifiable come first; one with a parameter that the data
//     do not determine (95 % interval wider than the fit's factor, or at a bound) is demoted:
//     its structure is not supported by the data even if it fits.
//  3. Near-ties (same group) are broken by BIC (with the effective number of residuals), whose
//     penalty p ln N_eff is the "more than noise" a richer model must gain in sample.
//  4. Then the models that predict significantly worse, by held-out loss; then those without an
//     estimate.
// Without held-out results (one excitation direction and too few lines), step 1 is skipped and
// the rule is identifiability, then BIC.
#pragma once

#include <string>
#include <vector>

#include "identify/compare/statistics.hpp"

namespace identify {

/// What the rule needs of one model.
struct RankingCandidate {
  std::string label;
  int parameters = 0;
  bool ok = false;            ///< the fit gave an estimate
  double misfit = 0;          ///< in-sample relative RMS [-]
  double heldout_misfit = 0;  ///< relative RMS of the held-out predictions [-]
  double heldout_loss = 0;    ///< geometric mean of heldout_cut_loss (the ranked held-out loss)
  /// Held-out loss of each cut: mean |e|^2 / 2 over the channel-lines it predicts (> 0); empty
  /// without held-out results. Same cuts, same order, for every candidate.
  std::vector<double> heldout_cut_loss;
  double bic = 0;
  bool identifiable = false;
  std::vector<std::string> not_identifiable;  ///< free parameters not identifiable (or at a bound)
  int unpaired_modes = 0;                     ///< measured modes the chain cannot produce
};

struct RankingOptions {
  double alpha = 0.025;  ///< one-sided significance level of the held-out test
};

enum class RankTier {
  kSupported = 0,        ///< predicts as well as the best, identifiable
  kNotIdentifiable = 1,  ///< predicts as well as the best, some parameter not identifiable
  kWorsePrediction = 2,  ///< predicts significantly worse than the best
  kNoEstimate = 3,
};

/// Where a model ranks and what decided it: the table's verdict ("best prediction", "worse
/// prediction (2.1 x, p = 0.002)", "not identifiable: k_z"; written by report/) in numbers.
struct RankedModel {
  int index = -1;  ///< into the candidates
  RankTier tier = RankTier::kNoEstimate;
  PairedTest vs_best;                         ///< this model's held-out losses against the reference's (t > 0: worse)
  bool reference = false;                     ///< the reference itself (Ranking::reference)
  std::vector<std::string> not_identifiable;  ///< the candidate's, for the verdict of kNotIdentifiable
  int unpaired_modes = 0;                     ///< the candidate's measured modes it cannot produce (0 for kNoEstimate)
};

struct Ranking {
  std::vector<RankedModel> order;  ///< best first
  int reference = -1;              ///< the candidate with the smallest held-out loss
  bool heldout = false;            ///< step 1 was used (every candidate with an estimate has 2 or more cuts)
  std::string recommendation;      ///< one plain sentence
};

Ranking RankModels(const std::vector<RankingCandidate>& candidates, const RankingOptions& options);

/// A p-value as the ranking writes it: "p = 0.15", "p < 0.001".
std::string PValueText(double p);
/// "a, b and c", "a, b, c and 2 more": at most `max` names.
std::string JoinNames(const std::vector<std::string>& names, size_t max = 3);

}  // namespace identify
