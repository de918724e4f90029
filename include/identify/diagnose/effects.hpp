// The library of unmodelled effects the diagnosis tries: each a parameterised extension of a
// model, built by the tool itself and placed wherever it can act on the chain (cf. the lathe
// thesis, shared seeds, sections 5.1 and 5.3.2: rubber mounts, missing components, contact
// damping, a local mode at the tool, ...).
//
// An effect is applied to a model whose start values are the current fit: the extension adds
// free parameters (and, for some, changes the structure); everything else keeps its fitted
// value as the start of the refit.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "identify/model/chain_model.hpp"

namespace identify {

enum class EffectKind {
  kExtraRotation,       ///< a new compliant rotation at a joint, about an axis not yet compliant there
  kExtraTranslation,    ///< a compliant translation of a body on its carrier
  kFoundation,          ///< compliant mounts under the moving part (DOFs carrying the root body)
  kGravityStiffness,    ///< the gravity stiffness Kp switched the other way
  kMissingMass,         ///< a lumped mass on a body (shifting its centre of gravity)
  kHystereticDamping,   ///< structural (hysteretic) instead of viscous damping at a joint
  kToolMode,            ///< a local tool/holder mode at the measurement point (two lateral springs, 0/30/60 deg)
  kSensorMisalignment,  ///< the accelerometer frame rotated by a few degrees
  kJointCoupling,       ///< an off-diagonal stiffness between two DOFs
  kWindowBias,          ///< exponential-window damping left in the data
};
inline constexpr int kNumEffectKinds = 10;

const char* EffectName(EffectKind kind);  ///< "extra_rotation", ..., "window_bias"
/// The kind named `name`, if any.
bool EffectFromName(const std::string& name, EffectKind* kind);
std::vector<EffectKind> AllEffectKinds();

/// What an effect rests on besides the fit.
enum class Evidence {
  kFrf,     ///< the FRFs alone: it must earn its place on held-out lines
  kHeader,  ///< the measurement's header declares it (an exponential window left uncorrected)
};

/// One effect at one place, ready to refit.
struct EffectCandidate {
  EffectKind kind;
  std::string location;                     ///< "saddle about x at K", "beta-alpha", "body saddle", "P", "sensor"
  ChainModel model;                         ///< the extended model; start values: the current fit, new ones below
  std::vector<std::string> new_parameters;  ///< names of the parameters the effect adds
  /// Alternative start values of the new parameters (each a full list of name = value); the
  /// refit keeps the best. Empty: the model's own start values.
  std::vector<std::vector<std::pair<std::string, double>>> start_sets;
  /// Change of the number of free parameters (a hysteretic joint adds eta to its b: 1).
  int extra_parameters = 0;
  Evidence evidence = Evidence::kFrf;
  /// Foundation only: the mounts, as MakeEffect's location names them after "mounts " (`tz+ry`).
  std::string mounts;
};

/// Hints for placing start values where the data show a gap.
struct EffectHints {
  std::vector<double> frequencies_hz;  ///< where new modes are wanted: measured modes the model lacks, gap peaks
  double band_lo_hz = 0, band_hi_hz = 0;
  /// Window decay the measurement's header declares [1/s] (FitData::header_window_decay); the
  /// window_bias candidate then uses it as known instead of fitting it.
  double header_window_decay = 0;
};

/// Every candidate of every kind (or of `kinds`, if not empty) at every place it can act on
/// `model` (whose start values are the current fit).
std::vector<EffectCandidate> EnumerateEffects(const ChainModel& model, const EffectHints& hints,
                                              const std::vector<EffectKind>& kinds = {});

/// Compliant mounts under the moving part: `mounts` lists them (`tz`, `tz+ry`, any of tx ty tz
/// rx ry rz joined by '+'); false if none can be placed.
bool MakeFoundation(const ChainModel& model, const EffectHints& hints, const std::string& mounts, EffectCandidate* out);

/// The same model under other names ("kind (location)"): a foundation's mounts are compliances
/// of the root body against the ground, so each is also an extra rotation or translation of that
/// body, along its fitted axis and about its fitted pivot in `fitted` (the candidates leave the
/// root body to the foundation). Empty for the other kinds.
std::vector<std::string> SamePhysicsNames(EffectKind kind, const std::string& mounts, const ChainModel& fitted);

/// One candidate of `kind` at `location` (as EnumerateEffects names it), or false.
bool MakeEffect(const ChainModel& model, const EffectHints& hints, EffectKind kind, const std::string& location,
                EffectCandidate* out);

}  // namespace identify
