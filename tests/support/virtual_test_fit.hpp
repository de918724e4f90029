// The main job on a virtual hammer test of known truth: the tool's own time-domain hammer test
// of a model (simulate/hammer_test.hpp, noise at the level of the shipped droop_rein data by
// default), then exactly what `identify MODEL FRF` does: fit data, modal estimation, Identify.
#pragma once

#include "identify/estimation/modal_estimation.hpp"
#include "identify/fit/fit.hpp"
#include "identify/fit/fit_data.hpp"
#include "identify/measurement/frf_data.hpp"
#include "identify/simulate/hammer_test.hpp"

namespace identify::testing {

/// Fit data of one virtual hammer test of `truth` (at its start values), prepared for `model`
/// as the fit command prepares a measurement (band, noise levels, measured modes).
inline FitData VirtualTestFitData(const ChainModel& truth, const ChainModel& model, const HammerTestOptions& test) {
  const FrfData measured = ToReceptance(SimulateHammerTest(truth, test));
  Diagnostics d;
  auto prepared = PrepareFitData(measured, model, {}, &d);
  if (!prepared) throw std::runtime_error("PrepareFitData: " + d.ToString());
  FitData data = std::move(*prepared);
  EstimateAndAttachModes(measured, &data);
  return data;
}

}  // namespace identify::testing
