// The fit is a function of its inputs: the same result to the last bit on any number of threads
// and from run to run. Its multistart runs the starts' searches in parallel; where two basins
// reach one optimum, which of them names it must not depend on which thread finished first.
#include <gtest/gtest.h>

#include "identify/fit/fit.hpp"
#include "identify/fit/fit_data.hpp"
#include "identify/measurement/frf_file.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

// A shipped measurement on which several basins of the DROOP & REIN fit meet at the best optimum
// (foundation mounts the model lacks).
FitData FoundationFitData(const ChainModel& model) {
  Diagnostics d;
  const auto read = ReadFrfFile(testing::SourcePath("measurements/effects/foundation/frf.csv"), &d);
  if (!read) throw std::runtime_error(d.ToString());
  const FrfData measured = ToReceptance(*read);
  auto prepared = PrepareFitData(measured, model, {}, &d);
  if (!prepared) throw std::runtime_error(d.ToString());
  FitData data = std::move(*prepared);
  EstimateAndAttachModes(measured, &data);
  return data;
}

TEST(FitDeterminism, SameResultToTheLastBitOnOneAndOnSeveralThreads) {
  const ChainModel model = testing::DroopRein();
  const FitData data = FoundationFitData(model);
  FitOptions one;
  one.threads = 1;
  const FitResult reference = Identify(model, data, one, nullptr);
  ASSERT_TRUE(reference.ok());
  FitOptions several;
  several.threads = 4;  // more workers than cores: the order in which starts finish varies most
  for (int run = 0; run < 4; ++run) {
    const FitResult r = Identify(model, data, several, nullptr);
    ASSERT_TRUE(r.ok());
    ASSERT_EQ(r.values.size(), reference.values.size());
    for (Eigen::Index i = 0; i < r.values.size(); ++i)
      EXPECT_EQ(r.values[i], reference.values[i]) << "parameter " << i << ", run " << run;
    EXPECT_EQ(r.objective, reference.objective) << "run " << run;
    EXPECT_EQ(r.starts_reached_best, reference.starts_reached_best) << "run " << run;
  }
}

}  // namespace
}  // namespace identify
