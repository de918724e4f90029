// Modal estimation speed (goal: 800 lines x 6 channels up to model order 40 in <= 200 ms),
// and the parts: the pLSCF diagram alone, the readers and writers.
#include <benchmark/benchmark.h>

#include "identify/estimation/modal_estimation.hpp"
#include "identify/estimation/plscf.hpp"
#include "identify/measurement/frf_csv.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/measurement/uff58.hpp"
#include "support/synthetic_frf.hpp"

namespace identify {
namespace {

const FrfData& DroopRein() {
  static const FrfData data = [] {
    Diagnostics d;
    return ValueOrThrow(ReadFrfFile(IDENTIFY_SOURCE_DIR "/measurements/droop_rein/frf.csv", &d), d);
  }();
  return data;
}

// The whole estimate (three stabilisation diagrams of orders 1..40, selection, refinement, LSFD,
// significance, fit quality, CMIF) on the measured DROOP & REIN file: 800 lines x 6 channels,
// with the default options (the pLSCF orders on every core, as a diagnosis runs it): wall time.
void BM_EstimateModesDroopRein(benchmark::State& state) {
  ModalEstimationOptions o;
  o.max_order = static_cast<int>(state.range(0));
  o.band_lo_hz = 0.625;  // every line
  o.band_hi_hz = 500.0;
  size_t modes = 0;
  for (auto _ : state) {
    const ModalEstimate e = EstimateModes(DroopRein(), o);
    modes = e.modes.size();
    benchmark::DoNotOptimize(e.modes.data());
  }
  state.counters["lines"] = 800;
  state.counters["channels"] = 6;
  state.counters["modes"] = static_cast<double>(modes);
}
BENCHMARK(BM_EstimateModesDroopRein)->Arg(40)->Arg(20)->UseRealTime()->Unit(benchmark::kMillisecond);

// The same on synthetic data (five modes, 2 % noise, the coherence it implies).
void BM_EstimateModesSynthetic(benchmark::State& state) {
  const FrfData data = testing::MakePointFrf(testing::ReferenceMachineModes(),
                                             testing::AnalyserLines(static_cast<int>(state.range(0))), 0.02);
  ModalEstimationOptions o;
  o.band_lo_hz = data.freq_hz[0];
  o.band_hi_hz = data.freq_hz[data.num_lines() - 1];
  for (auto _ : state) benchmark::DoNotOptimize(EstimateModes(data, o).modes.data());
  state.counters["lines"] = static_cast<double>(state.range(0));
}
BENCHMARK(BM_EstimateModesSynthetic)->Arg(800)->Arg(3200)->Unit(benchmark::kMillisecond);

// One stabilisation diagram: pLSCF at orders 1..40 on 800 lines x (3 outputs x 2 references).
void BM_PlscfDiagram(benchmark::State& state) {
  const FrfMatrix H = BuildFrfMatrix(DroopRein(), 0.0, 0.0);
  for (auto _ : state) benchmark::DoNotOptimize(EstimatePolesPlscf(H, static_cast<int>(state.range(0))).data());
}
BENCHMARK(BM_PlscfDiagram)->Arg(40)->Unit(benchmark::kMillisecond);

void BM_ParseFrfCsv(benchmark::State& state) {
  const std::string text = FormatFrfCsv(DroopRein());
  for (auto _ : state) {
    Diagnostics d;
    benchmark::DoNotOptimize(ParseFrfCsv(text, "droop", &d));
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * text.size()));
}
BENCHMARK(BM_ParseFrfCsv)->Unit(benchmark::kMillisecond);

void BM_Uff58RoundTrip(benchmark::State& state) {
  const auto encoding = state.range(0) ? Uff58Encoding::kBinary : Uff58Encoding::kAscii;
  for (auto _ : state) {
    Diagnostics d;
    benchmark::DoNotOptimize(ParseUff58(FormatUff58(DroopRein(), encoding), "droop.uff", &d));
  }
}
BENCHMARK(BM_Uff58RoundTrip)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace identify
