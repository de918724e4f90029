// One full evaluation of the model: M, B, K -> poles -> 3 x 3 receptance at P on the analyser's
// lines (goal: <= 50 us for DROOP & REIN at 800 lines), and how it grows with the number
// of DOFs (serial chains of 5..40) and of lines.
#include <benchmark/benchmark.h>

#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/modal/receptance.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"
#include "support/synthetic_chain.hpp"

namespace identify {
namespace {

Eigen::VectorXd Lines(int count) { return AngularFrequencies(Eigen::VectorXd::LinSpaced(count, 0.625, 0.625 * count)); }

void RunEvaluation(benchmark::State& state, const ChainModel& model, int lines) {
  const auto params = ListParameters(model);
  const Eigen::VectorXd values = StartValues(params);
  Mbk mbk = AssembleMbk(model, params, values);
  const Eigen::VectorXd omega = Lines(lines);
  const Eigen::VectorXcd s = (std::complex<double>(0, 1) * omega.cast<std::complex<double>>()).eval();
  ReceptanceMatrix H;
  for (auto _ : state) {
    UpdateMbk(model, params, values, &mbk);
    const ModalSolution sol = ComputePoles(mbk);
    ModalTransfer(sol, s, &H);
    benchmark::DoNotOptimize(H.data());
  }
  state.counters["dofs"] = model.num_dofs();
  state.counters["lines"] = lines;
}

void BM_DroopReinEvaluation(benchmark::State& state) {
  static const ChainModel model = LoadChainModelOrThrow(IDENTIFY_SOURCE_DIR "/models/droop_rein.json");
  RunEvaluation(state, model, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_DroopReinEvaluation)->Arg(800)->Arg(200)->Arg(1600)->Arg(3200)->Unit(benchmark::kMicrosecond);

void BM_SerialChainEvaluation(benchmark::State& state) {
  const ChainModel model = testing::MakeSerialChain(static_cast<int>(state.range(0)));
  RunEvaluation(state, model, 800);
}
BENCHMARK(BM_SerialChainEvaluation)->Arg(5)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMicrosecond);

void BM_DroopReinPolesOnly(benchmark::State& state) {
  static const ChainModel model = LoadChainModelOrThrow(IDENTIFY_SOURCE_DIR "/models/droop_rein.json");
  const auto params = ListParameters(model);
  Mbk mbk = AssembleMbk(model, params, StartValues(params));
  for (auto _ : state) benchmark::DoNotOptimize(ComputePoles(mbk));
}
BENCHMARK(BM_DroopReinPolesOnly)->Unit(benchmark::kMicrosecond);

void BM_DroopReinDirectReceptance(benchmark::State& state) {
  static const ChainModel model = LoadChainModelOrThrow(IDENTIFY_SOURCE_DIR "/models/droop_rein.json");
  const auto params = ListParameters(model);
  Mbk mbk = AssembleMbk(model, params, StartValues(params));
  const Eigen::VectorXd omega = Lines(800);
  for (auto _ : state) benchmark::DoNotOptimize(DirectReceptance(mbk, omega));
}
BENCHMARK(BM_DroopReinDirectReceptance)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace identify
