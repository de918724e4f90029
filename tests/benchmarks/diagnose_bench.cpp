// The diagnosis's cost (goal: one diagnosis of droop_rein in 10 s or less on this 2-core
// machine, candidates refitted in parallel): the whole of `identify diagnose` without its output.
#include <benchmark/benchmark.h>

#include "identify/diagnose/diagnose.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/model/model_io.hpp"

namespace identify {
namespace {

void BM_DiagnoseDroopRein(benchmark::State& state) {
  const ChainModel model = LoadChainModelOrThrow(IDENTIFY_SOURCE_DIR "/models/droop_rein.json");
  Diagnostics d;
  auto read = ReadFrfFile(IDENTIFY_SOURCE_DIR "/measurements/droop_rein/frf.csv", &d);
  const FrfData measured = ToReceptance(ValueOrThrow(std::move(read), d));
  DiagnosisOptions options;
  options.threads = static_cast<int>(state.range(0));
  Diagnosis result;
  for (auto _ : state) result = DiagnoseMeasurement(model, measured, {}, options, nullptr);
  state.counters["candidates"] = static_cast<double>(result.candidates.size());
  state.SetLabel(std::string("verdict ") + ToString(result.verdict));
}
BENCHMARK(BM_DiagnoseDroopRein)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

}  // namespace
}  // namespace identify
