// The fit's costs: one objective evaluation (issue goal <= 100 us), the Jacobians, one local
// solve, and the whole identification on data of known truth.
#include <benchmark/benchmark.h>

#include "fit/local_solvers.hpp"
#include "identify/fit/fit.hpp"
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
  for (int i = 0; i < 5; ++i) t.dofs[static_cast<size_t>(i)].stiffness.start = k[i], t.dofs[static_cast<size_t>(i)].damping.start = b[i];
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

}  // namespace
}  // namespace identify
