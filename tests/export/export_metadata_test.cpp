#include "identify/export/export_metadata.hpp"

#include <gtest/gtest.h>

#include "support/test_models.hpp"

namespace identify {
namespace {

TEST(ExportMetadata, NamesTheModelItsFileAndEveryParameterWithUnits) {
  ChainModel model = testing::DroopRein();
  model.dofs[4].damping_model = DampingModel::kHysteretic;
  model.dofs[4].loss_factor = {0.1, 0.1, 0.1, true};
  const auto j = ModelMetadataJson(model);
  EXPECT_EQ(j["name"], "DROOP & REIN no486/1");
  EXPECT_EQ(j["file"], testing::SourcePath("models/droop_rein.json"));
  ASSERT_EQ(j["parameters"].size(), 11u);  // gamma has eta and its (kept) viscous damper
  EXPECT_EQ(j["parameters"][8], (nlohmann::json{{"name", "k_gamma"}, {"value", 6.6e8}, {"unit", "N m/rad"}}));
  EXPECT_EQ(j["parameters"][9], (nlohmann::json{{"name", "eta_gamma"}, {"value", 0.1}, {"unit", "-"}}));
  const auto lines = ModelMetadataLines(model);
  EXPECT_EQ(lines[0], "model: DROOP & REIN no486/1");
  EXPECT_EQ(lines[3], "parameter k_theta = 2.4e+11 N m/rad");
  EXPECT_EQ(lines[4], "parameter b_theta = 61000000 N m s/rad");
}

}  // namespace
}  // namespace identify
