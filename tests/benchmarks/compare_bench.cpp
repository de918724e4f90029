// The comparison's costs (goal: the whole comparison of the six shipped variants on
// droop_rein in 10 s or less, the fits of the variants in parallel on both cores): the whole
// `identify compare` run in-process (reading, modal estimation, six multistart fits, the nested
// check, the held-out fits, the tables), its parts, and step (ii) alone.
#include <benchmark/benchmark.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "identify/cli/cli.hpp"
#include "identify/compare/compare.hpp"
#include "identify/estimation/modal_estimation.hpp"
#include "identify/fit/refine.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/model/model_io.hpp"

namespace identify {
namespace {

const std::vector<std::string>& VariantPaths() {
  static const std::vector<std::string> v = [] {
    std::vector<std::string> p;
    for (const char* n : {"chain3_rigid_spindle", "chain4_rigid_crossbeam", "chain5_paper", "chain6_saddle_z",
                          "chain6_column_twist", "chain6_saddle_rx"})
      p.push_back(std::string(IDENTIFY_SOURCE_DIR "/models/variants/") + n + ".json");
    return p;
  }();
  return v;
}
const char* kDroopRein = IDENTIFY_SOURCE_DIR "/measurements/droop_rein/frf.csv";

const std::vector<ChainModel>& Variants() {
  static const std::vector<ChainModel> m = [] {
    std::vector<ChainModel> out;
    for (const auto& p : VariantPaths()) out.push_back(LoadChainModelOrThrow(p));
    return out;
  }();
  return m;
}

const FitData& Data() {
  static const FitData d = [] {
    Diagnostics diagnostics;
    const FrfData measured = ToReceptance(*ReadFrfFile(kDroopRein, &diagnostics));
    FitData data = *PrepareFitData(measured, Variants()[2], {}, &diagnostics);
    ModalEstimationOptions eo;
    eo.band_lo_hz = data.band_lo_hz;
    eo.band_hi_hz = data.band_hi_hz;
    AttachMeasuredModes(EstimateModes(measured, eo), &data);
    return data;
  }();
  return d;
}

std::vector<std::string> Labels() {
  std::vector<std::string> l;
  for (const auto& m : Variants()) l.push_back(m.name);
  return l;
}

// The goal's run: `identify compare models/variants/*.json measurements/droop_rein/frf.csv`.
void BM_CompareSixVariantsCommand(benchmark::State& state) {
  std::vector<std::string> args = {"compare"};
  for (const auto& p : VariantPaths()) args.push_back(p);
  args.push_back(kDroopRein);
  args.push_back("--json");
  for (auto _ : state) {
    std::ostringstream out, err;
    const int status = RunCli(args, out, err);
    if (status != 0) state.SkipWithError(err.str().c_str());
    const nlohmann::json j = nlohmann::json::parse(out.str());
    // CPU of every thread: what the run costs whatever else the machine is doing; over the
    // threads it is the wall time of the run on an otherwise idle machine.
    state.counters["cpu_s"] = j["cpu_seconds"].get<double>();
    state.counters["threads"] = j["threads"].get<double>();
    state.counters["cpu_per_thread_s"] = j["cpu_seconds"].get<double>() / j["threads"].get<double>();
  }
  state.counters["variants"] = static_cast<double>(VariantPaths().size());
}
BENCHMARK(BM_CompareSixVariantsCommand)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// The same comparison from prepared data, with per-stage counters: the full fits' CPU and the
// held-out fits' CPU (summed over the tasks), on every core or on one.
void BM_CompareModels(benchmark::State& state) {
  CompareOptions o;
  o.fit.threads = static_cast<int>(state.range(0));
  double fits = 0, heldout = 0, cpu = 0;
  for (auto _ : state) {
    const Comparison c = CompareModels(Variants(), Labels(), Data(), o, nullptr);
    cpu = c.cpu_seconds;
    fits = heldout = 0;
    for (const auto& m : c.models) {
      fits += m.fit.seconds;
      for (const auto& h : m.heldout) heldout += h.seconds;
    }
    benchmark::DoNotOptimize(c.ranking.order.data());
  }
  state.counters["full_fit_task_s"] = fits;
  state.counters["heldout_task_s"] = heldout;
  state.counters["cpu_s"] = cpu;
}
BENCHMARK(BM_CompareModels)->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// One held-out fit: a warm-started refinement of the five-rotation chain on a band fold.
void BM_HeldOutFit(benchmark::State& state) {
  const ChainModel& model = Variants()[2];
  FitOptions fo;
  fo.starts = 16;
  const FitResult full = Identify(model, Data(), fo, nullptr);
  const auto folds = BandFolds(Data(), 8);
  const FitData train = TrainingData(Data(), folds[1]);
  RefineOptions ro;
  ro.with_covariance = false;
  ro.max_iterations = 100;
  for (auto _ : state) benchmark::DoNotOptimize(RefineFit(model, train, full.values, {}, ro).objective);
}
BENCHMARK(BM_HeldOutFit)->Unit(benchmark::kMillisecond);

// Step (ii) for the six chains: the measured patterns and each G's least squares.
void BM_TipPatterns(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(CompareTipPatterns(Variants(), Labels(), Data()).models.size());
}
BENCHMARK(BM_TipPatterns)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace identify
