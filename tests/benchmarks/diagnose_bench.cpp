// The diagnosis's cost (goal: one diagnosis in 10 s or less on this 2-core machine, candidates
// refitted in parallel, on droop_rein and on every shipped effect set): the whole of
// `identify diagnose` without its output. And any FRF files listed, one per line, in the file that
// IDENTIFY_BENCH_FRF_LIST names: the independent blind test (tests/blind) writes the slowest tenth
// of its trials' files to slowest.txt (with --keep), BM_DiagnoseFile/<path> each.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "identify/diagnose/diagnose.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/model/model_io.hpp"

namespace identify {
namespace {

void DiagnosePath(benchmark::State& state, const std::string& path, int threads) {
  const ChainModel model = LoadChainModelOrThrow(IDENTIFY_SOURCE_DIR "/models/droop_rein.json");
  Diagnostics d;
  auto read = ReadFrfFile(path, &d);
  const FrfData measured = ToReceptance(ValueOrThrow(std::move(read), d));
  DiagnosisOptions options;
  options.threads = threads;
  Diagnosis result;
  for (auto _ : state) result = DiagnoseMeasurement(model, measured, {}, options, nullptr);
  state.counters["candidates"] = static_cast<double>(result.candidates.size());
  state.counters["effects"] = static_cast<double>(result.added.size());
  state.SetLabel(std::string("verdict ") + ToString(result.verdict));
}

void DiagnoseFile(benchmark::State& state, const std::string& measurement, int threads) {
  DiagnosePath(state, IDENTIFY_SOURCE_DIR "/measurements/" + measurement + "/frf.csv", threads);
}

// The files of IDENTIFY_BENCH_FRF_LIST, registered before main runs.
const int kListedFiles = [] {
  const char* list = std::getenv("IDENTIFY_BENCH_FRF_LIST");
  if (!list) return 0;
  std::ifstream in(list);
  int n = 0;
  for (std::string path; std::getline(in, path);) {
    if (path.empty()) continue;
    benchmark::RegisterBenchmark(("BM_DiagnoseFile/" + path).c_str(),
                                 [path](benchmark::State& state) { DiagnosePath(state, path, 2); })
        ->Unit(benchmark::kSecond)
        ->Iterations(1)
        ->UseRealTime();
    ++n;
  }
  return n;
}();

void BM_DiagnoseDroopRein(benchmark::State& state) {
  DiagnoseFile(state, "droop_rein", static_cast<int>(state.range(0)));
}

// Every shipped effect set, on both cores.
void BM_DiagnoseEffectSet(benchmark::State& state, const char* set) {
  DiagnoseFile(state, std::string("effects/") + set, 2);
}
#define IDENTIFY_EFFECT_SET(name) \
  BENCHMARK_CAPTURE(BM_DiagnoseEffectSet, name, #name)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime()
IDENTIFY_EFFECT_SET(extra_rotation);
IDENTIFY_EFFECT_SET(extra_translation);
IDENTIFY_EFFECT_SET(foundation);
IDENTIFY_EFFECT_SET(gravity_stiffness);
IDENTIFY_EFFECT_SET(gravity_stiffness_x1000);
IDENTIFY_EFFECT_SET(hysteretic_damping);
IDENTIFY_EFFECT_SET(joint_coupling);
IDENTIFY_EFFECT_SET(missing_mass);
IDENTIFY_EFFECT_SET(sensor_misalignment);
IDENTIFY_EFFECT_SET(tool_mode);
IDENTIFY_EFFECT_SET(window_bias);
BENCHMARK(BM_DiagnoseDroopRein)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

}  // namespace
}  // namespace identify
