// Stability lobes (goals: the zero-order lobes at 2000 speeds in at most 20 ms; semi-discretization
// at 200 speeds in at most 5 s on two cores). Both on the DROOP & REIN model (5 joints, 10 states),
// slotting with four teeth, 500-6000 rpm; the zero-order figure includes the tip receptance on
// the chatter-frequency grid, not the model's poles.
#include <benchmark/benchmark.h>

#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"
#include "identify/simulate/state_space.hpp"
#include "identify/stability/semi_discretization.hpp"
#include "identify/stability/zero_order.hpp"

namespace identify {
namespace {

const MillingConditions kSlotting{4, 7e8, 0.3, 0, 180};

struct Machine {
  Mbk mbk;
  ModalSolution solution;
  Eigen::VectorXd omega;
};

Machine DroopRein() {
  const ChainModel model = LoadChainModelOrThrow(IDENTIFY_SOURCE_DIR "/models/droop_rein.json");
  const auto params = ListParameters(model);
  Machine m{AssembleMbk(model, params, StartValues(params)), {}, {}};
  m.solution = ComputePoles(m.mbk);
  m.omega = ChatterFrequencyGrid(m.solution);
  return m;
}

void BM_ZeroOrderLobes2000Speeds(benchmark::State& state) {
  const Machine m = DroopRein();
  const std::vector<double> rpm = SpeedGrid(500, 6000, 2000);
  for (auto _ : state) {
    TipReceptance tip;
    tip.omega = m.omega;
    tip.G = ModelTipReceptance(m.mbk, m.solution, m.omega);
    benchmark::DoNotOptimize(ZeroOrderLobes(kSlotting, tip, rpm));
  }
  state.counters["chatter_lines"] = static_cast<double>(m.omega.size());
}
BENCHMARK(BM_ZeroOrderLobes2000Speeds)->Unit(benchmark::kMillisecond);

void BM_SemiDiscretization200Speeds(benchmark::State& state) {
  const ChainModel model = LoadChainModelOrThrow(IDENTIFY_SOURCE_DIR "/models/droop_rein.json");
  const Machine m = DroopRein();
  const CuttingStructure s = CuttingStructureOf(RealiseStateSpace(model, m.mbk));
  const std::vector<double> rpm = SpeedGrid(500, 6000, 200);
  TipReceptance tip;
  tip.omega = m.omega;
  tip.G = ModelTipReceptance(m.mbk, m.solution, m.omega);
  const StabilityBoundary zoa = ZeroOrderLobes(kSlotting, tip, rpm);
  SemiDiscretizationOptions o;
  o.threads = 2;
  for (auto _ : state)
    benchmark::DoNotOptimize(SemiDiscretizationLobes(s, kSlotting, rpm, zoa.depth_m, zoa.chatter_hz, o));
  state.counters["states"] = s.num_states();
  state.counters["intervals"] = o.intervals;
}
BENCHMARK(BM_SemiDiscretization200Speeds)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace identify
