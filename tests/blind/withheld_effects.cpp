// identify_blind: the independent blind test of `identify diagnose`. Each trial perturbs the
// reference machine's joints, withholds an effect drawn by this program alone (model_edits.hpp;
// nothing of src/diagnose is included, linked or reused), simulates the hammer test with
// `identify simulate`, diagnoses it with `identify diagnose` (a black box) and scores the answer.
//   identify_blind --set dev|eval|eval2|...|eval22 --trials N --jobs J [--identify PATH] [--keep DIR] [--json]
#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "blind/interval.hpp"
#include "blind/model_edits.hpp"
#include "blind/trial.hpp"

namespace identify::blind {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct Tally {
  int n = 0, k = 0;
  json Json() const {
    const auto [lo, hi] = ClopperPearson(k, n);
    return {{"trials", n}, {"correct", k}, {"rate", n ? static_cast<double>(k) / n : 0.0}, {"ci95", {lo, hi}}};
  }
  std::string Text() const {
    if (n == 0) return "   0 trials";
    const auto [lo, hi] = ClopperPearson(k, n);
    return fmt::format("{:4d} trials {:4d} right  {:5.1f} %  [{:5.1f}, {:5.1f}] %", n, k, 100.0 * k / n, 100 * lo,
                       100 * hi);
  }
};

std::string SizeBin(double size) { return size < 0.01 ? "< 1 %" : size < 0.03 ? "1-3 %" : ">= 3 %"; }

/// The neutral frf-csv header: that of a test of the unedited model with the default options.
std::string NeutralHeader(const BlindOptions& o, const fs::path& work) {
  const fs::path out = work / "neutral.csv";
  if (RunCommand({o.identify, "simulate", o.model, "-o", out.string(), "--seed", "1"}, "/dev/null",
                 (work / "neutral.stderr").string()) != 0)
    throw std::runtime_error("identify simulate " + o.model + " failed (is --identify right?)");
  std::ifstream in(out);
  std::stringstream s;
  s << in.rdbuf();
  return SplitHeader(s.str(), nullptr);
}

std::vector<TrialResult> RunTrials(const BlindOptions& o, const fs::path& work, const std::string& header) {
  std::vector<TrialResult> results(static_cast<size_t>(o.trials));
  std::atomic<int> next{0}, done{0};
  std::mutex print;
  const bool progress = isatty(STDERR_FILENO);
  auto worker = [&] {
    for (int i = next++; i < o.trials; i = next++) {
      TrialResult t = RunTrial(o, i, (work / fmt::format("trial_{:04d}", i)).string(), header);
      const int d = ++done;
      if (progress) {
        const std::lock_guard<std::mutex> lock(print);
        std::cerr << fmt::format("[{}/{}] trial {} {}: {} ({}), size {:.2g} % (identifiable {:.2g} %), {:.1f} s\n", d,
                                 o.trials, i, t.cls, t.answered, t.correct ? "right" : "wrong", 100 * t.effect_size,
                                 100 * t.identifiable_size, t.seconds);
      }
      results[static_cast<size_t>(i)] = std::move(t);
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < std::max(1, std::min(o.jobs, o.trials)); ++j) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  return results;
}

struct Summary {
  std::map<std::string, Tally> by_class, by_size, by_raw_size, pairs_by_part;
  Tally structural, pairs, disturbances, false_alarms, all;
  std::map<std::string, std::map<std::string, int>> confusion;
  std::vector<const TrialResult*> slowest;
  int errors = 0;
};

Summary Summarise(const std::vector<TrialResult>& results) {
  Summary s;
  for (const auto& t : results) {
    s.errors += !t.error.empty();
    auto add = [&t](Tally* y) { ++y->n, y->k += t.correct; };
    add(&s.by_class[t.cls]);
    add(&s.all);
    ++s.confusion[t.cls][t.answered];
    if (t.cls == "none") {
      ++s.false_alarms.n, s.false_alarms.k += t.verdict != "none";
      continue;
    }
    if (IsDisturbance(t.cls)) {  // outside the model: their receptance change is no size of an effect
      add(&s.disturbances);
      continue;
    }
    add(&s.by_size[SizeBin(t.identifiable_size)]);
    add(&s.by_raw_size[SizeBin(t.effect_size)]);
    add(t.cls == "pair" ? &s.pairs : &s.structural);
    if (t.cls == "pair" && !t.part_sizes.empty())
      add(&s.pairs_by_part[SizeBin(*std::min_element(t.part_sizes.begin(), t.part_sizes.end()))]);
  }
  for (const auto& t : results) s.slowest.push_back(&t);
  std::sort(s.slowest.begin(), s.slowest.end(), [](auto* a, auto* b) { return a->seconds > b->seconds; });
  s.slowest.resize(std::min(s.slowest.size(), (results.size() + 9) / 10));
  return s;
}

void PrintText(const BlindOptions& o, const Summary& s, const std::vector<TrialResult>& results) {
  std::cout << fmt::format("independent blind test of identify diagnose: set {}, {} trials, model {}\n", o.set,
                           results.size(), o.model);
  std::cout << "\naccuracy per class (exact 95 % Clopper-Pearson interval):\n";
  for (const auto& c : AllClasses())
    if (s.by_class.count(c)) std::cout << fmt::format("  {:<20} {}\n", c, s.by_class.at(c).Text());
  std::cout << "\naccuracy of the model effects (singles, window bias, pairs) per identifiable size (relative RMS "
               "misfit of the model without the effect, refitted, to the noise-free receptance with it):\n";
  for (const char* b : {"< 1 %", "1-3 %", ">= 3 %"})
    if (s.by_size.count(b)) std::cout << fmt::format("  {:<20} {}\n", b, s.by_size.at(b).Text());
  std::cout << "per effect size (relative RMS change of the noise-free receptance, before any refit):\n";
  for (const char* b : {"< 1 %", "1-3 %", ">= 3 %"})
    if (s.by_raw_size.count(b)) std::cout << fmt::format("  {:<20} {}\n", b, s.by_raw_size.at(b).Text());
  std::cout << fmt::format("\n  {:<20} {}\n  {:<20} {}\n  {:<20} {}\n", "single effects", s.structural.Text(), "pairs",
                           s.pairs.Text(), "disturbances", s.disturbances.Text());
  std::cout << "  pairs by the identifiable size of their smaller part (alone):\n";
  for (const char* b : {"< 1 %", "1-3 %", ">= 3 %"})
    if (s.pairs_by_part.count(b)) std::cout << fmt::format("    {:<18} {}\n", b, s.pairs_by_part.at(b).Text());
  std::cout << fmt::format("  {:<20} {} (here 'right' = false alarms)\n", "false alarms", s.false_alarms.Text());
  std::cout << fmt::format("  {:<20} {}\n", "all", s.all.Text());
  std::cout << "\nconfusion (true class: answered kind x count):\n";
  for (const auto& [cls, row] : s.confusion) {
    std::string line;
    for (const auto& [answer, count] : row) line += fmt::format("  {} x{}", answer, count);
    std::cout << fmt::format("  {:<20}{}\n", cls, line);
  }
  std::cout << "\nslowest tenth of the diagnoses:\n";
  for (const auto* t : s.slowest)
    std::cout << fmt::format("  trial {:4d} {:<20} {:6.1f} s\n", t->index, t->cls, t->seconds);
  std::cout << "\ntrials:\n";
  for (const auto& t : results)
    std::cout << fmt::format("  {:4d} {:<20} size {:7.3f} % identifiable {:7.3f} %  {:<12} {:<22} {}{}\n", t.index,
                             t.cls, 100 * t.effect_size, 100 * t.identifiable_size, t.verdict, t.answered,
                             t.correct ? "right" : "wrong",
                             t.error.empty() ? "" : "  error: " + t.error.substr(0, 200));
  if (s.errors) std::cout << fmt::format("\n{} trials failed to run (counted as wrong)\n", s.errors);
}

json SummaryJson(const BlindOptions& o, const Summary& s, const std::vector<TrialResult>& results) {
  json j = {{"format", "identify-blind/1"}, {"set", o.set}, {"trials", results.size()}, {"model", o.model}};
  for (const auto& [c, y] : s.by_class) j["by_class"][c] = y.Json();
  for (const auto& [b, y] : s.by_size) j["by_identifiable_size"][b] = y.Json();
  for (const auto& [b, y] : s.by_raw_size) j["by_size"][b] = y.Json();
  for (const auto& [b, y] : s.pairs_by_part) j["pairs_by_smaller_part"][b] = y.Json();
  j["structural"] = s.structural.Json(), j["pairs"] = s.pairs.Json(), j["disturbances"] = s.disturbances.Json();
  j["false_alarms"] = s.false_alarms.Json(), j["all"] = s.all.Json();
  j["confusion"] = s.confusion;
  j["slowest"] = json::array();
  for (const auto* t : s.slowest)
    j["slowest"].push_back({{"trial", t->index}, {"class", t->cls}, {"seconds", t->seconds}});
  j["errors"] = s.errors;
  j["results"] = json::array();
  for (const auto& t : results)
    j["results"].push_back({{"trial", t.index},
                            {"class", t.cls},
                            {"effect_size", t.effect_size},
                            {"identifiable_size", t.identifiable_size},
                            {"part_sizes", t.part_sizes},
                            {"verdict", t.verdict},
                            {"answered", t.answered},
                            {"correct", t.correct},
                            {"seconds", t.seconds},
                            {"answer", t.answer},
                            {"error", t.error}});
  return j;
}

json AnswersJson(const BlindOptions& o, const std::vector<TrialResult>& results) {
  json j = {{"format", "identify-blind-answers/1"}, {"set", o.set}, {"answers", json::array()}};
  for (const auto& t : results)
    j["answers"].push_back({{"trial", t.index},
                            {"class", t.cls},
                            {"sim_seed", t.sim_seed},
                            {"effect_size", t.effect_size},
                            {"identifiable_size", t.identifiable_size},
                            {"part_sizes", t.part_sizes},
                            {"truth", t.truth}});
  return j;
}

int Run(BlindOptions o) {
  if (o.classes.empty()) o.classes = AllClasses();
  for (const auto& c : o.classes)
    if (std::find(AllClasses().begin(), AllClasses().end(), c) == AllClasses().end())
      throw std::invalid_argument("--classes: unknown class " + c);
  SeedBase(o.set);
  const bool temporary = o.keep.empty();
  const fs::path work =
      temporary ? fs::temp_directory_path() / fmt::format("identify_blind_{}", getpid()) : fs::path(o.keep);
  fs::create_directories(work);
  const std::vector<TrialResult> results = RunTrials(o, work, NeutralHeader(o, work));
  if (temporary) fs::remove_all(work);
  const Summary s = Summarise(results);
  const json summary = SummaryJson(o, s, results);
  fs::create_directories(o.out);
  std::ofstream(fs::path(o.out) / "results.json") << summary.dump(2) << "\n";
  std::ofstream(fs::path(o.out) / "answers.json") << AnswersJson(o, results).dump(2) << "\n";
  if (!temporary) {  // the slowest tenth's FRF files, for the benchmark (IDENTIFY_BENCH_FRF_LIST)
    std::ofstream list(fs::path(o.out) / "slowest.txt");
    for (const auto* t : s.slowest)
      list << fs::absolute(work / fmt::format("trial_{:04d}", t->index) / "frf.csv").string() << "\n";
  }
  if (o.json)
    std::cout << summary.dump(2) << "\n";
  else
    PrintText(o, s, results);
  return s.errors == static_cast<int>(results.size()) && !results.empty() ? 1 : 0;
}

}  // namespace
}  // namespace identify::blind

int main(int argc, char** argv) {
  identify::blind::BlindOptions o;
  CLI::App app{"identify_blind: the independent blind test of identify diagnose (withheld effects, black box)"};
  app.add_option("--set", o.set, "Seed set: dev (development), eval, eval2, ..., eval22 (evaluation)")
      ->capture_default_str();
  app.add_option("--trials", o.trials, "Number of trials")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--jobs", o.jobs, "Trials run at once")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--identify", o.identify, "The identify binary")->capture_default_str();
  app.add_option("--model", o.model, "The reference model (edited per trial, and diagnosed against)")
      ->capture_default_str();
  app.add_option("--keep", o.keep, "Keep every trial's files in this folder");
  app.add_option("-o,--out", o.out, "Folder of results.json and answers.json")->capture_default_str();
  app.add_option("--classes", o.classes, "Classes the trials cycle through (default: all)")->delimiter(',');
  app.add_option("--diagnose-starts", o.diagnose_starts, "identify diagnose --starts (0: its default)");
  app.add_flag("--json", o.json, "Print the report as JSON");
  CLI11_PARSE(app, argc, argv);
  try {
    return identify::blind::Run(o);
  } catch (const std::exception& e) {
    std::cerr << "identify_blind: " << e.what() << "\n";
    return 2;
  }
}
