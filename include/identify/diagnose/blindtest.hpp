// The diagnosis checked on data whose effect is withheld from it (`identify blindtest`).
//
// Each trial draws a class (an effect kind of the library, or no effect at all; the classes take
// turns, so that each gets the same number of trials), a random placement among those the
// library offers on the model, and a random plausible size; it makes data with the virtual
// hammer test of the model plus that effect (its own noise seed), and diagnoses them with the
// plain model, as a user would. The size of a trial is what the effects datasets' READMEs state
// for theirs: the noise-free receptance difference between the model with and without the
// effect, normalised RMS over all six FRFs (impacts x, y; responses x, y, z) on 10-500 Hz; and
// its identifiable size, the same difference to the model's best fit without the effect
// (IdentifiableDifference): what of it the data can show at all.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "identify/common/progress.hpp"
#include "identify/diagnose/diagnose.hpp"
#include "identify/diagnose/effects.hpp"
#include "identify/model/chain_model.hpp"
#include "identify/simulate/hammer_test.hpp"

namespace identify {

struct BlindTestOptions {
  int trials = 44;
  unsigned long long seed = 1;
  std::vector<EffectKind> kinds;  ///< effect classes (empty: the whole library); "none" is always one
  int threads = 0;                ///< trials run in parallel, one thread each (0: all cores)
  DiagnosisOptions diagnosis;     ///< its thread counts are set to 1
  FitDataOptions data;            ///< how each trial's data are prepared (settings: the model file's)
  HammerTestOptions hammer;       ///< its seed is set per trial
};

/// A withheld effect: the model with it, and what it is.
struct WithheldEffect {
  std::string truth = "none";  ///< effect name, or "none"
  std::string location;
  std::vector<std::pair<std::string, double>> values;  ///< its parameters' true values
  ChainModel model;                                    ///< the model plus the effect, at the true values
  double size = 0;                                     ///< normalised RMS receptance difference to the model [-]
  /// The same difference to the model's best fit to the noise-free data (IdentifiableDifference):
  /// the part of the effect no parameter of the model can take up, which is all the data can show.
  double identifiable_size = 0;
};

struct BlindTrial {
  int index = 0;
  WithheldEffect withheld;
  std::string verdict;         ///< "effect", "none", "unexplained" (or "error")
  std::string named = "none";  ///< the effect the verdict names, "none", or "unexplained"
  std::string named_location;
  bool correct = false;  ///< named == truth
  bool placed = false;   ///< and at the true location (effects that have one)
  // For calibrating the verdict's thresholds: the gap over the modal estimate's misfit, and the
  // strongest candidate's held-out gain over what it needs and share of the gap removed.
  double gap_ratio = 0;
  std::string strongest;
  double strongest_gain_over_need = 0, strongest_reduction = 0;
  double seconds = 0;
  std::string error;
};

struct BlindTestResult {
  std::vector<std::string> classes;  ///< effect names in library order, then "none"
  std::vector<BlindTrial> trials;
  double seconds = 0;
};

/// Draws the withheld effect of class `truth` ("none" or an effect name) for `model` at its start
/// values, with the random generator seeded by `seed`. Returns false if the library has no
/// placement of that kind on the model. `identifiable`: compute its identifiable size too (a
/// multistart fit; else it is left at 0).
bool DrawWithheldEffect(const ChainModel& model, const std::string& truth, unsigned long long seed, WithheldEffect* out,
                        bool identifiable = true);

/// Runs the blind test. Trials that fail (a simulation the model cannot run) keep their error.
BlindTestResult RunBlindTest(const ChainModel& model, const BlindTestOptions& options, Progress* progress);

/// The trials of effects whose size lies in [lo, hi).
struct SizeBin {
  double lo = 0, hi = 0;
  int trials = 0;
  int detected = 0;  ///< verdict not "none"
  int correct = 0;   ///< the true effect named
};

/// The figures of a blind test.
struct BlindTestSummary {
  /// classes x (classes + "unexplained" + "error"): trials of true class i named as j.
  Eigen::MatrixXi confusion;
  std::vector<std::string> named_classes;  ///< the columns
  int effect_trials = 0, correct = 0, placed = 0;
  int large_trials = 0, large_correct = 0;  ///< trials of size >= large_from
  double large_from = 0;
  /// Trials whose identifiable size is >= identifiable_from (that of the effects datasets' named
  /// effects, as their diagnosis reports it: EffectScore::identifiable_size).
  int identifiable_trials = 0, identifiable_correct = 0;
  double identifiable_from = 0;
  int none_trials = 0, false_alarms = 0;   ///< no-effect trials with a verdict other than "none"
  std::vector<SizeBin> bins;               ///< by size
  std::vector<SizeBin> identifiable_bins;  ///< by identifiable size
};

/// `large_from`: the size from which an effect counts as "as large as those of the effects
/// datasets" (their READMEs state 6.3 % to 91 %, gravity_stiffness at scale 1 aside).
BlindTestSummary SummariseBlindTest(const BlindTestResult& result, double large_from, double identifiable_from);

}  // namespace identify
