// The chain's tree relations (who carries whom, which DOF acts outside which) and the lookups by
// name, on a small branched tree built by hand and on the shipped DROOP & REIN chain.
#include "identify/model/chain_model.hpp"

#include <gtest/gtest.h>

#include "support/test_models.hpp"

namespace identify {
namespace {

// column (on the ground) carries saddle, which carries spindle; arm is a second branch on
// column. DOFs: a on column; b and c on saddle (b listed first); d on arm.
ChainModel BranchedTree() {
  ChainModel m;
  const char* names[4] = {"column", "saddle", "spindle", "arm"};
  const int parents[4] = {-1, 0, 1, 0};
  for (int i = 0; i < 4; ++i) {
    RigidBody b;
    b.name = names[i];
    b.mass = 100.0;
    b.parent = parents[i];
    m.bodies.push_back(b);
  }
  const char* dofs[4] = {"a", "b", "c", "d"};
  const int bodies[4] = {0, 1, 1, 3};
  for (int i = 0; i < 4; ++i) {
    CompliantDof d;
    d.name = dofs[i];
    d.body = bodies[i];
    m.dofs.push_back(d);
  }
  m.points.push_back({"P", "tool tip", 2, Eigen::Vector3d(0, 0, 1)});
  m.points.push_back({"K", "on the floor", -1, Eigen::Vector3d::Zero()});
  m.measurement_point = 0;
  return m;
}

TEST(ChainModel, DofKindsPrintAsTheFileSpellsThem) {
  EXPECT_STREQ(ToString(DofKind::kRotation), "rotation");
  EXPECT_STREQ(ToString(DofKind::kTranslation), "translation");
}

TEST(ChainModel, ABodyIsItsOwnAncestorAndItsCarriersAreToo) {
  const ChainModel m = BranchedTree();
  EXPECT_TRUE(m.IsAncestorOrSelf(2, 2));
  EXPECT_TRUE(m.IsAncestorOrSelf(1, 2));
  EXPECT_TRUE(m.IsAncestorOrSelf(0, 2));
  EXPECT_FALSE(m.IsAncestorOrSelf(2, 1));  // the carried body does not carry its carrier
  EXPECT_FALSE(m.IsAncestorOrSelf(1, 3));  // nor does one branch carry the other
  EXPECT_FALSE(m.IsAncestorOrSelf(3, 1));
  EXPECT_TRUE(m.IsAncestorOrSelf(0, 3));
  EXPECT_FALSE(m.IsAncestorOrSelf(0, -1));  // the ground is no body
}

TEST(ChainModel, ADofMovesItsBodyAndEverythingItCarriesOnly) {
  const ChainModel m = BranchedTree();
  for (int b = 0; b < 4; ++b) EXPECT_TRUE(m.Carries(0, b)) << b;  // a, on the root, moves every body
  EXPECT_FALSE(m.Carries(1, 0));
  EXPECT_TRUE(m.Carries(1, 1));
  EXPECT_TRUE(m.Carries(1, 2));
  EXPECT_FALSE(m.Carries(1, 3));
  EXPECT_TRUE(m.Carries(3, 3));
  EXPECT_FALSE(m.Carries(3, 2));
  EXPECT_FALSE(m.Carries(0, -1));  // nothing moves the ground
}

TEST(ChainModel, ADofOnACarrierOrListedFirstOnTheSameBodyActsOutside) {
  const ChainModel m = BranchedTree();
  EXPECT_TRUE(m.Precedes(0, 1));  // column carries saddle
  EXPECT_FALSE(m.Precedes(1, 0));
  EXPECT_TRUE(m.Precedes(1, 2));  // both on saddle: b is listed before c
  EXPECT_FALSE(m.Precedes(2, 1));
  EXPECT_TRUE(m.Precedes(0, 3));
  // A DOF precedes itself: the second derivative of a rotation twice (the diagonal of Kp) needs it.
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(m.Precedes(i, i)) << i;
}

TEST(ChainModel, LookupsByNameGiveTheIndexOrMinusOne) {
  const ChainModel m = BranchedTree();
  EXPECT_EQ(m.num_bodies(), 4);
  EXPECT_EQ(m.num_dofs(), 4);
  EXPECT_EQ(m.FindBody("spindle"), 2);
  EXPECT_EQ(m.FindBody("arm"), 3);
  EXPECT_EQ(m.FindBody("ground"), -1);  // the ground is not a body of the list
  EXPECT_EQ(m.FindDof("c"), 2);
  EXPECT_EQ(m.FindDof("C"), -1);  // names are case-sensitive
  EXPECT_EQ(m.FindDof(""), -1);
  EXPECT_EQ(m.FindPoint("K"), 1);
  EXPECT_EQ(m.FindPoint("Q"), -1);
  EXPECT_EQ(m.point(m.FindPoint("K")).body, -1);
  EXPECT_EQ(m.point(m.measurement_point).name, "P");
}

// The paper's chain: gantry, sliding block, saddle, spindle in series, each DOF carrying the
// spindle with P; zeta and gamma share the spindle's joint J, zeta listed first.
TEST(ChainModel, EveryDofOfTheShippedChainMovesTheSpindleInChainOrder) {
  const ChainModel m = testing::DroopRein();
  const int spindle = m.FindBody("spindle");
  ASSERT_GE(spindle, 0);
  EXPECT_EQ(m.point(m.measurement_point).body, spindle);
  for (int i = 0; i < m.num_dofs(); ++i) EXPECT_TRUE(m.Carries(i, spindle)) << m.dofs[static_cast<size_t>(i)].name;
  const int theta = m.FindDof("theta"), alpha = m.FindDof("alpha"), zeta = m.FindDof("zeta"),
            gamma = m.FindDof("gamma");
  EXPECT_FALSE(m.Carries(alpha, m.FindBody("sliding_block")));  // alpha sits on the saddle
  EXPECT_TRUE(m.Precedes(theta, gamma));
  EXPECT_FALSE(m.Precedes(gamma, theta));
  EXPECT_TRUE(m.Precedes(zeta, gamma));
  EXPECT_FALSE(m.Precedes(gamma, zeta));
}

}  // namespace
}  // namespace identify
