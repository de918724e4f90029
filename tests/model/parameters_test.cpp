// The parameter list of a model: names, order, kinds, targets, log scaling and units of every
// kind of parameter, the start values, the lookup by name, and the values written back.
#include "identify/model/parameters.hpp"
#include "support/test_models.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace identify {
namespace {

// Two bodies: base on the ground, head on base. DOF q (a rotation of head about y) is listed
// before u (a translation of base along x), so that the list follows the DOFs, not the bodies.
ChainModel TwoDofChain() {
  ChainModel m = testing::BaseAndHead();
  CompliantDof q;
  q.name = "q";
  q.kind = DofKind::kRotation;
  q.axis = Eigen::Vector3d::UnitY();
  q.pivot = Eigen::Vector3d(0, 0, 1);
  q.body = 1;
  q.stiffness = {1e6, 1e4, 1e8, false};
  q.damping = {100, 1, 1e4, false};
  m.dofs.push_back(q);
  CompliantDof u;
  u.name = "u";
  u.kind = DofKind::kTranslation;
  u.axis = Eigen::Vector3d::UnitX();
  u.body = 0;
  u.stiffness = {5e7, 5e5, 5e9, false};
  u.damping = {2e3, 20, 2e5, false};
  m.dofs.push_back(u);
  m.points.push_back({"P", "", 1, Eigen::Vector3d(0, 0, 2.5)});
  m.measurement_point = 0;
  return m;
}

std::vector<std::string> NamesOf(const std::vector<ParameterInfo>& params) {
  std::vector<std::string> out;
  for (const auto& p : params) out.push_back(p.name);
  return out;
}

TEST(Parameters, APlainChainListsKThenBOfEachDofInTheDofsOrder) {
  const ChainModel m = TwoDofChain();
  const auto params = ListParameters(m);
  EXPECT_EQ(NamesOf(params), (std::vector<std::string>{"k_q", "b_q", "k_u", "b_u"}));
  const ParameterKind kinds[4] = {ParameterKind::kStiffness, ParameterKind::kDamping, ParameterKind::kStiffness,
                                  ParameterKind::kDamping};
  const int targets[4] = {0, 0, 1, 1};
  const char* units[4] = {"N m/rad", "N m s/rad", "N/m", "N s/m"};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(params[i].kind, kinds[i]) << params[i].name;
    EXPECT_EQ(params[i].target, targets[i]) << params[i].name;
    EXPECT_EQ(params[i].unit, units[i]) << params[i].name;
    EXPECT_TRUE(params[i].log_scale) << params[i].name;  // stiffness and damping are > 0
  }
  EXPECT_EQ(params[3].spec.start, 2e3);
  EXPECT_EQ(params[3].spec.lower, 20);
  EXPECT_EQ(params[3].spec.upper, 2e5);
}

// Every kind at once, in the order of ListParameters: per DOF k then eta (a hysteretic joint
// without a damper) or b; couplings; body masses and COGs; the gravity scale; then the
// observation (sensor angles, blows off the diagonal, window decay).
TEST(Parameters, EveryKindAppearsInTheListedOrderWithItsTargetAndScale) {
  ChainModel m = TwoDofChain();
  m.dofs[0].damping_model = DampingModel::kHysteretic;
  m.dofs[0].loss_factor = {0.1, 1e-3, 1.0, false};
  m.dofs[0].damping = {0, 0, 0, true};
  m.couplings.push_back({0, 1, {0.2, -0.9, 0.9, false}});
  m.bodies[1].mass_spec = {50, 5, 500, false};
  m.bodies[1].cog_spec[2] = {2, 1, 3, false};
  m.gravity.include_stiffness = true;
  m.gravity.stiffness_scale = {1, 0.5, 2, false};
  m.observation.active = true;
  m.observation.sensor_angle_y = {0.01, -0.1, 0.1, false};
  m.observation.blow[1][0] = {0.02, -0.1, 0.1, false};
  m.observation.blow[2][2] = {0.02, -0.1, 0.1, false};  // the diagonal is the nominal direction: no parameter
  m.observation.window_decay = {1, 0, 10, false};
  const auto params = ListParameters(m);
  EXPECT_EQ(NamesOf(params), (std::vector<std::string>{"k_q", "eta_q", "k_u", "b_u", "kc_q_u", "m_head", "cog_z_head",
                                                       "kp_scale", "sensor_angle_y", "blow_y_x", "window_decay"}));
  ASSERT_EQ(params.size(), 11u);
  struct Expected {
    ParameterKind kind;
    int target;
    bool log_scale;
    const char* unit;
  };
  const Expected expected[11] = {
      {ParameterKind::kStiffness, 0, true, "N m/rad"},  {ParameterKind::kLossFactor, 0, true, "-"},
      {ParameterKind::kStiffness, 1, true, "N/m"},      {ParameterKind::kDamping, 1, true, "N s/m"},
      {ParameterKind::kCoupling, 0, false, "-"},        {ParameterKind::kBodyMass, 1, true, "kg"},
      {ParameterKind::kBodyCog, 3 * 1 + 2, false, "m"}, {ParameterKind::kGravityScale, 0, false, "-"},
      {ParameterKind::kSensorAngle, 1, false, "rad"},   {ParameterKind::kBlowAngle, 3 * 1 + 0, false, "rad"},
      {ParameterKind::kWindowDecay, 0, false, "1/s"}};
  for (size_t i = 0; i < params.size(); ++i) {
    EXPECT_EQ(params[i].kind, expected[i].kind) << params[i].name;
    EXPECT_EQ(params[i].target, expected[i].target) << params[i].name;
    EXPECT_EQ(params[i].log_scale, expected[i].log_scale) << params[i].name;
    EXPECT_EQ(params[i].unit, expected[i].unit) << params[i].name;
  }
}

// A hysteretic joint drops its b only when b is fixed at 0 (no damper); a damper beside the
// loss factor, free or fixed at a value, is listed after eta.
TEST(Parameters, AHystereticJointKeepsADamperThatIsNotFixedAtZero) {
  ChainModel m = TwoDofChain();
  m.dofs[0].damping_model = DampingModel::kHysteretic;
  m.dofs[0].loss_factor = {0.1, 1e-3, 1.0, false};
  EXPECT_EQ(NamesOf(ListParameters(m)), (std::vector<std::string>{"k_q", "eta_q", "b_q", "k_u", "b_u"}));
  m.dofs[0].damping = {30, 30, 30, true};
  const auto params = ListParameters(m);
  ASSERT_EQ(FindParameter(params, "b_q"), 2);
  EXPECT_TRUE(params[2].spec.fixed);
  EXPECT_EQ(params[2].spec.start, 30);
}

TEST(Parameters, ObservationParametersAreListedOnlyWhenActiveAndNotFixedAtZero) {
  ChainModel m = TwoDofChain();
  m.observation.sensor_angle_x = {0.01, -0.1, 0.1, false};
  m.observation.window_decay = {1, 0, 10, false};
  EXPECT_EQ(ListParameters(m).size(), 4u);  // not active: the model file has no observation
  m.observation.active = true;
  m.observation.sensor_angle_x = {0, 0, 0, true};
  m.observation.window_decay = {0, 0, 0, true};
  EXPECT_EQ(ListParameters(m).size(), 4u);                  // active, but a perfect test
  m.observation.sensor_angle_z = {0.03, 0.03, 0.03, true};  // a known rotation: listed, fixed
  const auto params = ListParameters(m);
  ASSERT_EQ(params.size(), 5u);
  EXPECT_EQ(params[4].name, "sensor_angle_z");
  EXPECT_EQ(params[4].target, 2);
  EXPECT_TRUE(params[4].spec.fixed);
}

TEST(Parameters, TheGravityScaleNeedsKpIncludedAndFree) {
  ChainModel m = TwoDofChain();
  m.gravity.stiffness_scale = {1, 0.5, 2, false};
  EXPECT_EQ(FindParameter(ListParameters(m), "kp_scale"), -1);  // Kp is not in K
  m.gravity.include_stiffness = true;
  EXPECT_EQ(FindParameter(ListParameters(m), "kp_scale"), 4);
  m.gravity.stiffness_scale = {1, 1, 1, true};
  EXPECT_EQ(FindParameter(ListParameters(m), "kp_scale"), -1);  // physics as it is: nothing to list
}

TEST(Parameters, FixedStiffnessAndDampingAreListedAndStartValuesFollowTheList) {
  ChainModel m = TwoDofChain();
  m.dofs[1].stiffness = {7e7, 7e7, 7e7, true};
  const auto params = ListParameters(m);
  ASSERT_EQ(params.size(), 4u);
  EXPECT_TRUE(params[2].spec.fixed);
  const Eigen::VectorXd v = StartValues(params);
  ASSERT_EQ(v.size(), 4);
  EXPECT_EQ(v[0], 1e6);
  EXPECT_EQ(v[1], 100);
  EXPECT_EQ(v[2], 7e7);
  EXPECT_EQ(v[3], 2e3);
  EXPECT_EQ(StartValues({}).size(), 0);
}

TEST(Parameters, FindParameterMatchesTheWholeNameExactly) {
  const auto params = ListParameters(TwoDofChain());
  EXPECT_EQ(FindParameter(params, "k_q"), 0);
  EXPECT_EQ(FindParameter(params, "b_u"), 3);
  EXPECT_EQ(FindParameter(params, "B_u"), -1);
  EXPECT_EQ(FindParameter(params, "k_"), -1);
  EXPECT_EQ(FindParameter(params, ""), -1);
  EXPECT_EQ(FindParameter({}, "k_q"), -1);
}

// A variant's values carried over by name: the parameters both have take the other's values,
// in the order of the one they are written to; those it alone has keep their start values.
TEST(Parameters, ValuesByNameCarryTheSharedParametersAndKeepTheRestAtTheirStarts) {
  const ChainModel two = TwoDofChain();
  ChainModel one = two;
  one.dofs.erase(one.dofs.begin());  // u alone: k_u, b_u
  const auto p2 = ListParameters(two), p1 = ListParameters(one);
  ASSERT_EQ(NamesOf(p1), (std::vector<std::string>{"k_u", "b_u"}));
  Eigen::VectorXd v2(4);
  v2 << 3e6, 250, 4e7, 1e3;  // k_q, b_q, k_u, b_u
  EXPECT_EQ(ValuesByName(p2, v2, p1), Eigen::Vector2d(4e7, 1e3));
  Eigen::VectorXd v1(2);
  v1 << 6e7, 3e3;
  Eigen::VectorXd expected(4);
  expected << 1e6, 100, 6e7, 3e3;  // q's at the start values of TwoDofChain
  EXPECT_EQ(ValuesByName(p1, v1, p2), expected);
  EXPECT_EQ(ValuesByName(p2, v2, {}).size(), 0);
}

TEST(Parameters, BlowNamesGiveTheNominalDirectionThenTheTilt) {
  EXPECT_EQ(BlowParameterName(0, 1), "blow_x_y");
  EXPECT_EQ(BlowParameterName(1, 2), "blow_y_z");
  EXPECT_EQ(BlowParameterName(2, 0), "blow_z_x");
}

TEST(Parameters, ValuesInsideTheBoundsRoundTripThroughTheModel) {
  ChainModel m = TwoDofChain();
  m.couplings.push_back({0, 1, {0.2, -0.9, 0.9, false}});
  m.observation.active = true;
  m.observation.blow[0][2] = {0.0, -0.1, 0.1, false};
  const auto params = ListParameters(m);
  Eigen::VectorXd v(6);
  v << 3e6, 250, 4e7, 1e3, -0.4, 0.05;
  const ChainModel out = WithParameterValues(m, params, v);
  const auto back = ListParameters(out);
  ASSERT_EQ(NamesOf(back), NamesOf(params));
  EXPECT_EQ(StartValues(back), v);
  EXPECT_EQ(out.observation.blow[0][2].start, 0.05);
  EXPECT_EQ(out.dofs[0].stiffness.lower, 1e4);  // the box is kept
  EXPECT_EQ(out.dofs[0].stiffness.upper, 1e8);
  EXPECT_EQ(StartValues(ListParameters(m))[0], 1e6);  // the input model is not changed
  // The start values themselves give the same model back.
  EXPECT_EQ(StartValues(ListParameters(WithParameterValues(m, params, StartValues(params)))), StartValues(params));
}

TEST(Parameters, FreeValuesAreClampedToTheirBounds) {
  const ChainModel m = TwoDofChain();
  const auto params = ListParameters(m);
  Eigen::VectorXd v(4);
  v << 1e9, 0.5, 5e7, 2e3;  // k_q above its upper bound 1e8, b_q below its lower bound 1
  const ChainModel out = WithParameterValues(m, params, v);
  EXPECT_EQ(out.dofs[0].stiffness.start, 1e8);
  EXPECT_EQ(out.dofs[0].damping.start, 1.0);
}

// A fixed parameter is a value, not a box: it takes the value given, wherever it lies.
TEST(Parameters, AFixedParameterTakesTheValueExactly) {
  ChainModel m = TwoDofChain();
  m.dofs[1].stiffness = {7e7, 7e7, 7e7, true};
  const auto params = ListParameters(m);
  Eigen::VectorXd v = StartValues(params);
  v[2] = 3e10;
  const ChainModel out = WithParameterValues(m, params, v);
  EXPECT_EQ(out.dofs[1].stiffness.start, 3e10);
  EXPECT_EQ(out.dofs[1].stiffness.lower, 3e10);
  EXPECT_EQ(out.dofs[1].stiffness.upper, 3e10);
  EXPECT_TRUE(out.dofs[1].stiffness.fixed);
}

// The inertia tensor is that of the body's mass: a fitted mass 1.5 times the nominal one gives
// 1.5 times the tensor; a fitted COG coordinate moves the body's COG.
TEST(Parameters, AFittedMassScalesTheInertiaAndAFittedCogMovesTheBody) {
  ChainModel m = TwoDofChain();
  m.bodies[1].mass_spec = {50, 5, 500, false};
  m.bodies[1].cog_spec[2] = {2, 1, 3, false};
  const auto params = ListParameters(m);
  Eigen::VectorXd v = StartValues(params);
  v[FindParameter(params, "m_head")] = 75;
  v[FindParameter(params, "cog_z_head")] = 2.4;
  const ChainModel out = WithParameterValues(m, params, v);
  const RigidBody& head = out.bodies[1];
  EXPECT_EQ(head.mass, 75);
  EXPECT_EQ(head.mass_spec.start, 75);
  EXPECT_TRUE(head.inertia.isApprox(Eigen::Matrix3d(Eigen::Vector3d(7.5, 7.5, 3).asDiagonal()), 1e-15)) << head.inertia;
  EXPECT_EQ(head.cog, Eigen::Vector3d(0, 0, 2.4));
  EXPECT_EQ(head.cog_spec[2].start, 2.4);
  EXPECT_EQ(out.bodies[0].mass, 200);  // the other body stays
}

}  // namespace
}  // namespace identify
