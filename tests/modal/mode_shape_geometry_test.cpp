#include "identify/modal/mode_shape_geometry.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "identify/model/kinematics.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

int CountKind(const ChainGeometry& g, ChainPointKind kind) {
  int n = 0;
  for (const auto& p : g.points) n += p.kind == kind;
  return n;
}

bool Joined(const ChainGeometry& g, int a, int b) {
  for (const auto& s : g.segments)
    if ((s.from == a && s.to == b) || (s.from == b && s.to == a)) return true;
  return false;
}

// A base on a rotation about x at the origin, where no named point is, carrying a head on a
// translation along z (a stiff damper on it: one overdamped pair of poles).
ChainModel BaseAndSlidingHead(double head_damping) {
  return testing::ParseOk(R"({"format": "identify-model/1", "name": "base and head",
    "gravity": {"g": 9.81, "direction": [0, -1, 0], "include_stiffness": false}, "measurement_point": "P",
    "points": [{"name": "P", "body": "head", "position": [0.1, 0, 2]}],
    "bodies": [{"name": "base", "carried_by": "ground", "mass": 200, "cog": [0, 0, 1],
                "inertia": {"xx": 20, "yy": 20, "zz": 10}},
               {"name": "head", "carried_by": "base", "mass": 50, "cog": [0, 0, 2],
                "inertia": {"xx": 5, "yy": 5, "zz": 2}}],
    "dofs": [{"name": "rx", "kind": "rotation", "axis": [1, 0, 0], "pivot": [0, 0, 0], "moves": "base",
              "stiffness": {"value": 4e7}, "damping": {"value": 400}},
             {"name": "tz", "kind": "translation", "axis": [0, 0, 1], "moves": "head",
              "stiffness": {"value": 1e6}, "damping": {"value": )" +
                          std::to_string(head_damping) + "}}]}");
}

// DROOP & REIN: the pivots lie at the named points O, H, K, J and move with them, so they are
// drawn once, named by the point with its joints; the ground is at O.
TEST(ModeShapeGeometry, DroopReinIsDrawnAlongItsChain) {
  const ChainModel model = testing::DroopRein();
  const ChainGeometry g = KinematicChainGeometry(model);
  ASSERT_EQ(g.points.size(), 9u);
  EXPECT_EQ(CountKind(g, ChainPointKind::kPoint), 5);
  EXPECT_EQ(CountKind(g, ChainPointKind::kCog), 4);
  EXPECT_EQ(g.points[0].name, "O");
  EXPECT_EQ(g.points[0].joints, std::vector<std::string>{"theta"});
  EXPECT_TRUE(g.points[0].grounded);
  EXPECT_EQ(g.points[3].name, "J");
  EXPECT_EQ(g.points[3].joints, (std::vector<std::string>{"zeta", "gamma"}));
  EXPECT_EQ(g.points[4].name, "P");
  EXPECT_TRUE(g.points[4].measurement);
  EXPECT_TRUE(g.points[4].joints.empty());
  EXPECT_EQ(g.points[5].name, "COG gantry");
  EXPECT_FALSE(g.points[5].label);
  for (const auto& p : g.points) {
    SCOPED_TRACE(p.name);
    EXPECT_EQ(p.map, LinearDisplacementMap(model, p.body, p.xyz));
    EXPECT_EQ(p.grounded, p.name == "O");
  }
  // The gantry's COG to O and H, the sliding block's to H and K, the saddle's to K and J, the
  // spindle's to J and P.
  EXPECT_EQ(g.segments.size(), 8u);
  const std::array<std::array<int, 3>, 4> bodies = {{{5, 0, 1}, {6, 1, 2}, {7, 2, 3}, {8, 3, 4}}};
  for (const auto& [cog, a, b] : bodies) {
    EXPECT_TRUE(Joined(g, cog, a)) << cog << " " << a;
    EXPECT_TRUE(Joined(g, cog, b)) << cog << " " << b;
  }
  EXPECT_EQ(g.up, Eigen::Vector3d(0, 0, 1));
  EXPECT_DOUBLE_EQ(g.size, Eigen::Vector3d(2.12, 0.34, 5.5).norm());  // from O to P's x, y and the top z
  EXPECT_EQ(g.num_dofs, 5);
}

// A pivot without a named point is a point of its own; the ground anchor at it (it does not
// move) is the same point; a translation joins the COGs of the two bodies.
TEST(ModeShapeGeometry, PivotsTranslationsAndTheGround) {
  const ChainGeometry g = KinematicChainGeometry(BaseAndSlidingHead(100.0));
  ASSERT_EQ(g.points.size(), 4u);
  EXPECT_EQ(g.points[0].kind, ChainPointKind::kPoint);
  EXPECT_EQ(g.points[1].kind, ChainPointKind::kPivot);
  EXPECT_EQ(g.points[1].name, "rx");
  EXPECT_TRUE(g.points[1].joints.empty());  // its own joint only
  EXPECT_TRUE(g.points[1].grounded);
  EXPECT_EQ(g.points[2].name, "COG base");
  EXPECT_EQ(g.points[3].name, "COG head");
  ASSERT_EQ(g.segments.size(), 3u);
  EXPECT_TRUE(Joined(g, 2, 1));  // base: COG to its pivot
  EXPECT_TRUE(Joined(g, 2, 3));  // the translation: base COG to head COG
  EXPECT_TRUE(Joined(g, 3, 0));  // head: COG to P
  EXPECT_EQ(g.segments[0].body, 0);
  EXPECT_EQ(g.up, Eigen::Vector3d(0, 1, 0));
  EXPECT_STREQ(ToString(ChainPointKind::kGround), "ground");
  EXPECT_STREQ(ToString(ChainPointKind::kCog), "cog");
}

// Each shape is map * U_j, scaled so that the largest point moves by 1 with its largest
// component real; at P it is the mode shape psi_j = G U_j.
TEST(ModeShapeGeometry, DeflectionsAreTheNormalisedModeShapes) {
  const ChainModel model = testing::DroopRein();
  const ModalSolution solution = ComputePoles(testing::StartMbk(model));
  ASSERT_TRUE(solution.ok()) << solution.message;
  const ChainGeometry g = KinematicChainGeometry(model);
  const auto shapes = ModeDeflections(solution, g, 12, false);
  const auto table = ModalTable(solution);
  ASSERT_EQ(shapes.size(), 5u);
  for (size_t m = 0; m < shapes.size(); ++m) {
    SCOPED_TRACE(m);
    EXPECT_EQ(shapes[m].mode.pole, table[m].pole);
    ASSERT_EQ(shapes[m].displacement.size(), g.points.size());
    double largest = 0.0, biggest = 0.0;
    std::complex<double> top;
    for (const auto& v : shapes[m].displacement) {
      largest = std::max(largest, v.norm());
      for (int a = 0; a < 3; ++a)
        if (std::abs(v[a]) > biggest) biggest = std::abs(v[a]), top = v[a];
    }
    EXPECT_NEAR(largest, 1.0, 1e-12);
    EXPECT_GT(top.real(), 0.0);
    EXPECT_NEAR(top.imag(), 0.0, 1e-12);
    EXPECT_EQ(shapes[m].displacement[0].norm(), 0.0);  // O, on the ground
    const Eigen::Vector3cd psi = solution.psi.col(table[m].pole);
    const Eigen::Vector3cd& at_p = shapes[m].displacement[4];
    Eigen::Index a;
    psi.cwiseAbs().maxCoeff(&a);
    EXPECT_LT((psi - psi[a] / at_p[a] * at_p).norm(), 1e-9 * psi.norm());
  }
  EXPECT_EQ(ModeDeflections(solution, g, 2, false).size(), 2u);
  EXPECT_TRUE(ModeDeflections(ModalSolution{}, g, 12, false).empty());
}

TEST(ModeShapeGeometry, OverdampedModesOnlyWhenAskedFor) {
  const ChainModel model = BaseAndSlidingHead(1e6);  // 70 times the head's critical damping
  const ModalSolution solution = ComputePoles(testing::StartMbk(model));
  ASSERT_TRUE(solution.ok()) << solution.message;
  int overdamped = 0;
  for (const auto& row : ModalTable(solution)) overdamped += row.overdamped;
  ASSERT_GT(overdamped, 0);
  const ChainGeometry g = KinematicChainGeometry(model);
  const auto oscillating = ModeDeflections(solution, g, 12, false);
  for (const auto& d : oscillating) EXPECT_FALSE(d.mode.overdamped);
  EXPECT_EQ(ModeDeflections(solution, g, 12, true).size(), oscillating.size() + static_cast<size_t>(overdamped));
}

}  // namespace
}  // namespace identify
