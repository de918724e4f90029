#include "identify/compare/nested.hpp"

#include <gtest/gtest.h>

#include "identify/modal/receptance.hpp"
#include "identify/model/parameters.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using testing::Variant;

TEST(Nested, TheShippedVariantsNestAsTheirDofsSay) {
  const ChainModel c3 = Variant("chain3_rigid_spindle"), c4 = Variant("chain4_rigid_crossbeam"),
                   c5 = Variant("chain5_paper"), rx = Variant("chain6_saddle_rx"), z = Variant("chain6_saddle_z"),
                   tw = Variant("chain6_column_twist");
  EXPECT_TRUE(IsNested(c3, c5));
  EXPECT_TRUE(IsNested(c4, c5));
  EXPECT_FALSE(IsNested(c3, c4));  // c3 has beta, c4 does not
  for (const ChainModel* six : {&rx, &z, &tw}) {
    EXPECT_TRUE(IsNested(c5, *six));
    EXPECT_TRUE(IsNested(c4, *six));
    EXPECT_FALSE(IsNested(*six, c5));
  }
  EXPECT_FALSE(IsNested(rx, z));
  EXPECT_FALSE(IsNested(c5, c5));  // not more DOFs
  EXPECT_TRUE(IsNested(c5, rx));
}

TEST(Nested, AMovedPivotOrAnotherMassIsAnotherChain) {
  const ChainModel c5 = Variant("chain5_paper");
  ChainModel rx = Variant("chain6_saddle_rx");
  ChainModel moved = rx;
  moved.dofs[static_cast<size_t>(moved.FindDof("alpha"))].pivot.x() += 0.01;
  EXPECT_FALSE(IsNested(c5, moved));
  ChainModel heavier = rx;
  heavier.bodies[0].mass *= 1.01;
  EXPECT_FALSE(IsNested(c5, heavier));
  ChainModel turned = rx;
  turned.dofs[static_cast<size_t>(turned.FindDof("zeta"))].axis = Eigen::Vector3d::UnitZ();
  EXPECT_FALSE(IsNested(c5, turned));
}

TEST(Nested, NestedValuesReproduceTheSmallerChain) {
  const ChainModel c5 = Variant("chain5_paper"), rx = Variant("chain6_saddle_rx");
  const auto p5 = ListParameters(c5), prx = ListParameters(rx);
  Eigen::VectorXd v5 = StartValues(p5);
  v5 *= 1.3;  // not the start values: the shared ones must be copied, not re-read
  const Eigen::VectorXd v = NestedValues(c5, v5, rx);
  ASSERT_EQ(v.size(), static_cast<Eigen::Index>(prx.size()));
  for (size_t q = 0; q < prx.size(); ++q) {
    const int k = FindParameter(p5, prx[q].name);
    if (k >= 0) {
      EXPECT_EQ(v[static_cast<Eigen::Index>(q)], v5[k]) << prx[q].name;
    }
  }
  EXPECT_EQ(v[FindParameter(prx, "k_saddle_rx")],
            prx[static_cast<size_t>(FindParameter(prx, "k_saddle_rx"))].spec.upper);
  EXPECT_EQ(v[FindParameter(prx, "b_saddle_rx")],
            prx[static_cast<size_t>(FindParameter(prx, "b_saddle_rx"))].spec.start);
  // With the extra rotation as stiff as its bounds allow (its own mode near 680 Hz, above the
  // band), the receptance at P in the band is that of the five-rotation chain within 1 %.
  const Eigen::VectorXd omega = AngularFrequencies(Eigen::VectorXd::LinSpaced(200, 20.0, 200.0));
  const Mbk m5 = AssembleMbk(c5, p5, v5), mrx = AssembleMbk(rx, prx, v);
  const ReceptanceMatrix H5 = ObservedReceptance(m5, ComputePoles(m5), omega);
  const ReceptanceMatrix Hrx = ObservedReceptance(mrx, ComputePoles(mrx), omega);
  EXPECT_LT((Hrx - H5).matrix().norm() / H5.matrix().norm(), 1e-2);
}

}  // namespace
}  // namespace identify
