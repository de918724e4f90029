// The fit's costs: one objective evaluation (goal <= 100 us), the Jacobians, one local
// solve, and the whole identification on data of known truth.
#include <benchmark/benchmark.h>

#include "fit/local_solvers.hpp"
#include "identify/estimation/modal_estimation.hpp"
#include "identify/fit/fit.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/model/model_io.hpp"
#include "support/synthetic_fit_data.hpp"

namespace identify {
namespace {

const ChainModel& Model() {
  static const ChainModel m = LoadChainModelOrThrow(IDENTIFY_SOURCE_DIR "/models/droop_rein.json");
  return m;
}
ChainModel Truth() {
  ChainModel t = Model();
  const double k[5] = {1.15e11, 3.7e9, 4.0e8, 1.8e9, 1.16e9};
  const double b[5] = {1.5e7, 2.8e6, 1.07e5, 1.67e5, 2.05e5};
  for (int i = 0; i < 5; ++i)
    t.dofs[static_cast<size_t>(i)].stiffness.start = k[i], t.dofs[static_cast<size_t>(i)].damping.start = b[i];
  return t;
}
const FitData& Data() {
  static const FitData d = testing::MakeSyntheticFitData(Truth(), 0.01, 3);
  return d;
}

void BM_ObjectiveModal(benchmark::State& state) {
  const IdentificationProblem problem(Model(), Data(), {});
  FitWorkspace ws = problem.MakeWorkspace();
  const Eigen::VectorXd x = problem.StartX();
  for (auto _ : state) benchmark::DoNotOptimize(problem.Objective(x, false, &ws));
}
BENCHMARK(BM_ObjectiveModal)->Unit(benchmark::kMicrosecond);

void BM_ObjectiveFull(benchmark::State& state) {
  const IdentificationProblem problem(Model(), Data(), {});
  FitWorkspace ws = problem.MakeWorkspace();
  const Eigen::VectorXd x = problem.StartX();
  for (auto _ : state) benchmark::DoNotOptimize(problem.Objective(x, true, &ws));
  state.counters["lines"] = Data().num_lines();
  state.counters["channels"] = Data().num_channels();
}
BENCHMARK(BM_ObjectiveFull)->Unit(benchmark::kMicrosecond);

void BM_ModalJacobian(benchmark::State& state) {
  const IdentificationProblem problem(Model(), Data(), {});
  FitWorkspace ws = problem.MakeWorkspace();
  problem.Evaluate(problem.StartX(), &ws);
  const ModePairing p = problem.PairModes(ws);
  Eigen::VectorXd r(problem.num_modal_residuals());
  Eigen::MatrixXd J;
  for (auto _ : state) {
    problem.ModalResiduals(ws, p, r.data(), &J);
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_ModalJacobian)->Unit(benchmark::kMicrosecond);

void BM_ReceptanceJacobian(benchmark::State& state) {
  const IdentificationProblem problem(Model(), Data(), {});
  FitWorkspace ws = problem.MakeWorkspace();
  problem.Evaluate(problem.StartX(), &ws);
  Eigen::VectorXd r(problem.num_receptance_residuals());
  Eigen::MatrixXd J;
  for (auto _ : state) {
    problem.ReceptanceResiduals(ws, r.data(), &J);
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_ReceptanceJacobian)->Unit(benchmark::kMicrosecond);

void BM_ModalLevenbergMarquardt(benchmark::State& state) {
  const IdentificationProblem problem(Model(), Data(), {});
  for (auto _ : state) benchmark::DoNotOptimize(internal::LevenbergMarquardt(problem, problem.StartX(), false, 100));
}
BENCHMARK(BM_ModalLevenbergMarquardt)->Unit(benchmark::kMillisecond);

void BM_IdentifySynthetic(benchmark::State& state) {
  FitOptions o;
  o.starts = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(Identify(Model(), Data(), o, nullptr));
}
BENCHMARK(BM_IdentifySynthetic)->Arg(8)->Arg(64)->Unit(benchmark::kMillisecond)->Iterations(1);

// The shipped measurement as the fit command prepares it (band, noise, measured modes).
FitData ShippedFitData(const FrfData& measured) {
  Diagnostics d;
  FitData data = *PrepareFitData(measured, Model(), {}, &d);
  EstimateAndAttachModes(measured, &data);
  return data;
}
const FrfData& ShippedMeasurement() {
  static const FrfData m = [] {
    Diagnostics d;
    return ToReceptance(*ReadFrfFile(IDENTIFY_SOURCE_DIR "/measurements/droop_rein/frf.csv", &d));
  }();
  return m;
}

// One evaluation of the whole objective (modal terms and the receptance of 6 channels x 770
// lines) on measurements/droop_rein/frf.csv, at the model's start values (goal <= 100 us).
void BM_ObjectiveDroopReinShipped(benchmark::State& state) {
  static const FitData data = ShippedFitData(ShippedMeasurement());
  const IdentificationProblem problem(Model(), data, {});
  FitWorkspace ws = problem.MakeWorkspace();
  const Eigen::VectorXd x = problem.StartX();
  for (auto _ : state) benchmark::DoNotOptimize(problem.Objective(x, true, &ws));
  state.counters["lines"] = data.num_lines();
  state.counters["channels"] = data.num_channels();
}
BENCHMARK(BM_ObjectiveDroopReinShipped)->Unit(benchmark::kMicrosecond);

// The whole main job of `identify models/droop_rein.json measurements/droop_rein/frf.csv` from
// the read measurement: fit data, modal estimation, 64-start multistart, refinement, intervals
// (goal <= 2 s on the 2-core machine). Wall time (all threads) and the process's CPU time.
void BM_MainJobDroopRein(benchmark::State& state) {
  FitOptions o;  // the command's defaults
  for (auto _ : state) {
    const FitData data = ShippedFitData(ShippedMeasurement());
    const FitResult r = Identify(Model(), data, o, nullptr);
    benchmark::DoNotOptimize(r.objective);
    state.counters["reached_best"] = r.starts_reached_best;
  }
}
BENCHMARK(BM_MainJobDroopRein)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime()->MeasureProcessCPUTime();

}  // namespace
}  // namespace identify
