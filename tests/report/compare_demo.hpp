// A small real comparison for the compare report's tests and browser demo: two chains (a
// reduction and the paper's five rotations) on the shipped model's own receptance with 1 % noise,
// few starts and three band folds, so that it runs in a few seconds.
#pragma once

#include <string>
#include <vector>

#include "identify/compare/compare.hpp"
#include "identify/report/compare_report.hpp"
#include "support/synthetic_fit_data.hpp"
#include "support/test_models.hpp"

namespace identify::testing {

struct CompareDemo {
  FitData data = MakeSyntheticFitData(DroopRein(), 0.01, 5);
  std::vector<std::string> labels = {"chain4_rigid_crossbeam", "chain5_paper"};
  std::vector<std::string> paths;
  std::vector<ChainModel> models;
  Comparison comparison;
  CompareRun run;
  CompareDemo() {
    for (const auto& l : labels) {
      paths.push_back("models/variants/" + l + ".json");
      models.push_back(LoadChainModelOrThrow(SourcePath(paths.back())));
    }
    CompareOptions o;
    o.fit.starts = 2;
    o.max_band_folds = 3;
    comparison = CompareModels(models, labels, data, o, nullptr);
    run.model_paths = paths;
    run.frf_path = "synthetic.csv";
    run.command = "identify compare ...";
    run.data = &data;
    run.comparison = &comparison;
    run.options = o;
  }
  CompareDemo(const CompareDemo&) = delete;  // run points into this object
  CompareDemo& operator=(const CompareDemo&) = delete;
};

}  // namespace identify::testing
