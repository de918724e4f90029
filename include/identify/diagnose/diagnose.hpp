// The sim-to-real gap of a fitted model: where the misfit lies, which unmodelled effect explains
// it, how far it shrinks once that effect is added.
//
// The gap is the part of the fitted model's misfit that a data-driven description of the same
// FRFs explains: the modal estimate (pLSCF poles, LSFD residues per channel with residual
// terms) fits every channel with free residues, so its standardised misfit is what noise and
// the test leave; the physical model's misfit beyond it is structure the model lacks:
//   gap = sum_lines,channels ( |H_model - H_meas|^2 - |H_modal - H_meas|^2 ) / sigma^2 - noise floor,
// the floor being what the estimate's extra parameters fit of the noise (GapBreakdown::noise_floor).
//
// Each candidate effect (diagnose/effects.hpp) is refitted from the current fit and scored by
// its held-out misfit: the lines are cut into blocks of 8 (5 Hz) that alternate between two
// folds; the model is fitted on one fold and predicts the other, both ways, on the receptance
// alone. Extra parameters that only fit noise do not predict the other fold, so flexibility
// alone never wins; an effect is significant when its held-out gain over the model without it
// exceeds the noise of the held-out misfit by a margin per added parameter.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "identify/common/progress.hpp"
#include "identify/diagnose/disturbance.hpp"
#include "identify/diagnose/effects.hpp"
#include "identify/estimation/modal_estimation.hpp"
#include "identify/fit/fit.hpp"
#include "identify/fit/fit_data.hpp"

namespace identify {

struct GapBand {
  double f_lo_hz = 0, f_hi_hz = 0;
  std::string label;  ///< "mode 1 (36.0 Hz)", "31.2-45.1 Hz (between modes)"
  int mode = -1;      ///< measured mode the band is around, or -1 between modes
  double share = 0;   ///< of the total gap
};

/// How a mode fares between the measurement and the model.
enum class ModeMatch {
  kMatched,  ///< measured, and a model mode within 20 % of its frequency pairs with it
  kMissing,  ///< measured, no model mode pairs with it
  kExtra,    ///< a model mode in the band that no measured mode claims
};
const char* ToString(ModeMatch m);  ///< "matched", "missing", "extra"

/// What the diagnosis concludes.
enum class Verdict {
  kEffect,       ///< an effect of the library explains the gap (Diagnosis::verdict_effect names it)
  kNone,         ///< no significant gap: the model is as good as the data
  kUnexplained,  ///< a significant gap that no candidate explains
  kDisturbance,  ///< no structural gap, but the test was disturbed (Diagnosis::disturbances)
};
const char* ToString(Verdict v);  ///< "effect", "none", "unexplained", "disturbance"

struct GapMode {
  ModeMatch status = ModeMatch::kMatched;
  int measured = -1, model_pole = -1;
  double f_measured = 0, f_model = 0, zeta_measured = 0, zeta_model = 0;
  double amplitude_error = 0;  ///< |R_model| / |R_measured| - 1 over the channels
  double mac = 0;              ///< of the residue patterns (direction at P)
  double share = 0;            ///< of the gap, in the mode's band
};

struct GapBreakdown {
  double total = 0;           ///< the gap (standardised sum, >= 0)
  double model_chi2 = 0;      ///< the model's standardised misfit
  double reference_chi2 = 0;  ///< the modal estimate's
  /// What the modal estimate's extra parameters take from the noise: (p_estimate - p_model) s^2,
  /// s^2 its misfit per degree of freedom. Fitted to the same noise, a model with more free
  /// parameters misfits less by about one s^2 each even where both are right; that is not gap.
  double noise_floor = 0;
  /// The noise's long-run variance over its variance, 1 + 2 sum Re rho_k (line correlations of
  /// the modal estimate's residuals): the floor's factor, as extra smooth parameters fit the
  /// slow part of correlated noise.
  double noise_correlation_factor = 1;
  int residuals = 0;  ///< number of standardised residuals (2 per line and channel)
  std::vector<std::string> channel_names;
  std::vector<double> channel_share;  ///< per channel
  std::vector<GapBand> bands;         ///< in frequency order
  Eigen::MatrixXd map;                ///< channels x bands: share of the gap
  std::vector<GapMode> modes;         ///< by frequency
};

/// The gap of the model at x (receptance of every fit channel) against the modal estimate.
GapBreakdown AnalyseGap(const IdentificationProblem& problem, const Eigen::VectorXd& x, const ModalEstimate& estimate);

/// Normalised RMS difference of the noise-free observed receptances of two models (the six FRFs
/// of impacts x, y at P on 10-500 Hz, 0.625 Hz lines).
double ReceptanceDifference(const ChainModel& reference, const ChainModel& other);

/// Normalised RMS difference (as ReceptanceDifference) between `truth` and the best that `model`
/// can do: `model` (machine parameters and blows' tilts) fitted to the noise-free receptances of
/// `truth`, by the multistart fit (`starts`; 0: none) and by Levenberg-Marquardt from its start
/// values.
/// An effect that shifts a mode the model's own stiffnesses can shift back, or a spring in
/// series with a compliant joint about the same axis, is large in ReceptanceDifference and nil
/// here: no data can tell it from the model with other parameter values.
double IdentifiableDifference(const ChainModel& model, const ChainModel& truth, int starts = 16, int threads = 1);

/// One candidate effect after its refit.
struct EffectScore {
  EffectKind kind = EffectKind::kExtraRotation;
  std::string location;
  int extra_parameters = 0;
  double gap_before = 0, gap_after = 0;
  double reduction = 0;     ///< (gap_before - gap_after) / gap_before; 1 if both are 0
  double heldout = 0;       ///< held-out misfit (standardised, both folds)
  double heldout_gain = 0;  ///< held-out misfit of the model without the effect minus this one
  double threshold = 0;     ///< the gain it needs to be significant
  double score = 0;         ///< heldout_gain - threshold
  /// gap_after + ln(residuals) s^2 extra_parameters (Schwarz's criterion, s^2 the noise per
  /// residual): the ranking among significant effects. The held-out gain decides whether an
  /// effect counts; between effects that each remove nearly all of the held-out gap it is too
  /// blunt to tell which explains the data best, and its margin per parameter (for false
  /// alarms) would prefer a one-parameter stand-in to the effect itself.
  double information = 0;
  bool significant = false;
  Evidence evidence = Evidence::kFrf;
  std::string mounts;  ///< foundation only: EffectCandidate::mounts
  std::vector<std::string> new_parameters;
  /// The effect's own parameters, with 95 % intervals (the first candidate and the added effects
  /// only: each costs a covariance and a fit).
  std::vector<ParameterEstimate> size;
  /// IdentifiableDifference of the model without the effect (fitted to the data, Levenberg-Marquardt
  /// from there) from the fitted model with it: the share of the receptance the effect changes
  /// beyond what the model's parameters take up (the first candidate and the added effects only).
  double identifiable_size = 0;
  ChainModel fitted;  ///< the extended model at its fitted values
  Eigen::VectorXd x;
  bool ok = false;
  /// Refitted in full and scored on held-out lines; false: left at the end of its first look
  /// (a few iterations from each start set), as its gap there was not among the lowest.
  bool refitted = true;
  /// Refitted from the base fit's other optimum (its machine parameters there, not at the best):
  /// the effect reads better from there.
  bool from_other_optimum = false;
  /// Added effects only: the share of the base gap it removes on top of the effects added before it.
  double share = 0;
  /// Added effects only: the same model under other names ("kind (location)"; SamePhysicsNames:
  /// a foundation yaw mount at the root is a yaw compliance of the gantry).
  std::vector<std::string> equivalent;
  /// Added effects only: the significant candidates of other physics whose fitted models predict
  /// the measured receptance alike to within the margin one parameter must earn ("kind
  /// (location)"): the data cannot tell them apart from this one.
  std::vector<std::string> indistinguishable;
};

struct DiagnosisOptions {
  FitOptions fit;                 ///< for the base fit
  std::vector<EffectKind> kinds;  ///< effects to try; empty: all
  /// An effect is significant if its held-out gain exceeds `significance` times the held-out
  /// misfit's noise scale (its mean square per residual) times (1 + extra parameters), and
  /// removes at least `min_reduction` of the gap: both those of the model it is added to (the base
  /// fit, or the model with the effects added so far). A model that leaves no gap removes all of
  /// it, also of a gap of 0: where the modal estimate fits no better than the base model, the
  /// held-out gain alone decides. Calibrated by `identify blindtest` (false alarms on data without
  /// effect).
  double significance = 40.0;
  double min_reduction = 0.2;
  /// The gap is significant (verdict not "none") if it exceeds this fraction of the reference
  /// misfit and the significance margin of one parameter. The reference (free residues per
  /// channel, residual terms) also absorbs test artefacts that no machine model can: with the
  /// blows' tilts fitted and the noise floor taken off, the gap is 0.1 % of it on the plain
  /// droop_rein data (6.6 % without either), 0.6 % on the gravity_stiffness set.
  double gap_fraction = 0.1;
  /// After an effect is added, every candidate of the kinds not yet added is looked at again on top
  /// of it (the best of each kind, of this many kinds, best first, from all its start sets; the
  /// others from where their first look ended: an effect masked by the first can rank low before
  /// it is added), the lowest looks refitted; the best significant one is added in turn, up to
  /// `max_effects`.
  int second_candidates = kNumEffectKinds;
  int max_effects = 3;
  DisturbanceOptions disturbance;
  int threads = 0;
};

struct Diagnosis {
  /// The test's disturbances, found in the data (diagnose/disturbance.hpp). Their lines are set
  /// aside before the base fit: a disturbance neither hides a structural effect nor makes one.
  std::vector<Disturbance> disturbances;
  /// How far the base fit moves when the disturbed lines are fitted too: the largest shift of a
  /// parameter in units of its 95 % half-interval (below 1: the fit is not affected; 0 without
  /// disturbances).
  double disturbance_fit_shift = 0;
  FitResult base;
  GapBreakdown gap;                     ///< of the base fit
  std::vector<EffectScore> candidates;  ///< every candidate, best first
  /// The effects accepted, in the order they were added: the first the best candidate, each next
  /// one refitted on top of those before it and significant on held-out lines against them.
  std::vector<EffectScore> added;
  GapBreakdown gap_after;  ///< where the rest lies, after the added effects
  Verdict verdict = Verdict::kNone;
  int verdict_effect = -1;  ///< index in `candidates` of the effect the verdict names, or -1
  /// Why the modal estimate found no mode in the band (EstimationStatus' message); empty when
  /// it found some. Without modes the gap cannot be measured and no candidate is scored.
  std::string estimate_failure;
  double heldout_base = 0;
  double seconds = 0;
};

/// Fits `model` to `data` (measured modes attached) without what `disturbances` spoil (as
/// FindDisturbances finds them in `data`), then diagnoses the gap. `estimate` is the modal estimate
/// of the same measurement.
Diagnosis Diagnose(const ChainModel& model, const FitData& data, const ModalEstimate& estimate,
                   std::vector<Disturbance> disturbances, const DiagnosisOptions& options, Progress* progress);

/// The whole diagnosis of a measurement as the command runs it: the fit data (PrepareFitData
/// with `data_options`; throws InputError when the measurement cannot be fitted), the modal
/// estimate on the fit band, attached as the measured modes, then Diagnose. `data` and
/// `estimate`, if given, receive what was diagnosed.
Diagnosis DiagnoseMeasurement(const ChainModel& model, const FrfData& measured, const FitDataOptions& data_options,
                              const DiagnosisOptions& options, Progress* progress, FitData* data = nullptr,
                              ModalEstimate* estimate = nullptr);

}  // namespace identify
