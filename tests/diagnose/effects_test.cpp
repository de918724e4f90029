// The candidate unmodelled effects on a small machine worked by hand: which candidates there are
// and where, the DOFs, bodies and parameters each adds, their start values from the new DOF's own
// inertia (k = M_ii (2 pi f)^2, b at 5 % damping), and the bookkeeping the refit relies on.
#include "identify/diagnose/effects.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <tuple>

#include "identify/model/parameters.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

// base (200 kg) slides along x on the ground (DOF tx); head (50 kg, COG 1 m above base's)
// tilts about y at K, base's COG (DOF q). P is on head.
ChainModel TwoBodyMachine() {
  ChainModel m = testing::BaseAndHead();
  CompliantDof tx;
  tx.name = "tx";
  tx.kind = DofKind::kTranslation;
  tx.axis = Eigen::Vector3d::UnitX();
  tx.body = 0;
  tx.stiffness = {5e7, 5e5, 5e9, false};
  tx.damping = {2e3, 20, 2e5, false};
  m.dofs.push_back(tx);
  CompliantDof q;
  q.name = "q";
  q.kind = DofKind::kRotation;
  q.axis = Eigen::Vector3d::UnitY();
  q.pivot = Eigen::Vector3d(0, 0, 1);
  q.body = 1;
  q.stiffness = {1e6, 1e4, 1e8, false};
  q.damping = {100, 1, 1e4, false};
  m.dofs.push_back(q);
  m.points.push_back({"P", "", 1, Eigen::Vector3d(0.1, 0, 2.5)});
  m.points.push_back({"K", "", 0, Eigen::Vector3d(0, 0, 1)});
  m.measurement_point = 0;
  return m;
}

// A band of 10 .. 250 Hz and a measured mode the model lacks at 41 Hz.
EffectHints BandHints() {
  EffectHints h;
  h.band_lo_hz = 10;
  h.band_hi_hz = 250;
  h.frequencies_hz = {41};
  return h;
}

double Sq(double x) { return x * x; }
double KAt(double inertia, double f_hz) { return inertia * Sq(2 * std::numbers::pi * f_hz); }
double BAt(double inertia, double k, double zeta) { return 2 * zeta * std::sqrt(k * inertia); }

// As IdentificationProblem counts them: not fixed, with room between the bounds.
int FreeParameterCount(const ChainModel& m) {
  int n = 0;
  for (const ParameterInfo& p : ListParameters(m)) n += !p.spec.fixed && p.spec.upper > p.spec.lower;
  return n;
}

const EffectCandidate* FindCandidate(const std::vector<EffectCandidate>& all, EffectKind kind,
                                     const std::string& location) {
  for (const auto& c : all)
    if (c.kind == kind && c.location == location) return &c;
  return nullptr;
}

TEST(Effects, EveryKindHasANameThatReadsBack) {
  const std::vector<EffectKind> kinds = AllEffectKinds();
  EXPECT_EQ(static_cast<int>(kinds.size()), kNumEffectKinds);
  std::set<std::string> names;
  for (EffectKind k : kinds) {
    EXPECT_TRUE(names.insert(EffectName(k)).second) << EffectName(k);
    EffectKind back = k == EffectKind::kWindowBias ? EffectKind::kFoundation : EffectKind::kWindowBias;
    ASSERT_TRUE(EffectFromName(EffectName(k), &back)) << EffectName(k);
    EXPECT_EQ(back, k);
  }
  EXPECT_STREQ(EffectName(EffectKind::kMissingMass), "missing_mass");
  EffectKind unchanged = EffectKind::kToolMode;
  EXPECT_FALSE(EffectFromName("foundations", &unchanged));
  EXPECT_EQ(unchanged, EffectKind::kToolMode);
}

// On the machine: extra rotations of head about x and z at K, and about y off K on either side (it
// has y at K);
// translations of head along
// x, y, z and of base along y, z (it has x), each leaning in its two planes; mounts under base but tx (it has it), and
// two rockings about pivots to fit; the gravity switch; a mass on either body; a hysteretic joint for either DOF; the
// tool at P (springs along 0, 30 and 60 degrees); the sensor; the coupling tx-q; the window.
TEST(Effects, TheCandidatesAreEveryPlaceEachEffectCanAct) {
  const std::vector<EffectCandidate> all = EnumerateEffects(TwoBodyMachine(), BandHints());
  std::map<EffectKind, int> count;
  for (const auto& c : all) ++count[c.kind];
  EXPECT_EQ(all.size(), 32u);
  EXPECT_EQ(count[EffectKind::kExtraRotation], 4);
  EXPECT_EQ(count[EffectKind::kExtraTranslation], 10);
  EXPECT_EQ(count[EffectKind::kFoundation], 7);
  EXPECT_EQ(count[EffectKind::kGravityStiffness], 1);
  EXPECT_EQ(count[EffectKind::kMissingMass], 2);
  EXPECT_EQ(count[EffectKind::kHystereticDamping], 2);
  EXPECT_EQ(count[EffectKind::kToolMode], 3);
  EXPECT_EQ(count[EffectKind::kSensorMisalignment], 1);
  EXPECT_EQ(count[EffectKind::kJointCoupling], 1);
  EXPECT_EQ(count[EffectKind::kWindowBias], 1);
  for (const char* location :
       {"head about x at K", "head about z at K", "head about y off K toward +z", "head about y off K toward -z"})
    EXPECT_NE(FindCandidate(all, EffectKind::kExtraRotation, location), nullptr) << location;
  for (const char* location :
       {"head along x leaning toward y", "head along x leaning toward z", "head along y leaning toward x",
        "head along y leaning toward z", "head along z leaning toward x", "head along z leaning toward y",
        "base along y leaning toward x", "base along y leaning toward z", "base along z leaning toward x",
        "base along z leaning toward y"})
    EXPECT_NE(FindCandidate(all, EffectKind::kExtraTranslation, location), nullptr) << location;
  for (const char* location : {"mounts ty", "mounts tz", "mounts rx", "mounts ry", "mounts rz"})
    EXPECT_NE(FindCandidate(all, EffectKind::kFoundation, location), nullptr) << location;
  EXPECT_NE(FindCandidate(all, EffectKind::kJointCoupling, "tx-q"), nullptr);
  const auto some =
      EnumerateEffects(TwoBodyMachine(), BandHints(), {EffectKind::kJointCoupling, EffectKind::kWindowBias});
  ASSERT_EQ(some.size(), 2u);
  EXPECT_EQ(some[0].kind, EffectKind::kJointCoupling);
  EXPECT_EQ(some[1].kind, EffectKind::kWindowBias);
}

// What the refit relies on, for every candidate: its new parameters are free parameters of its
// model, extra_parameters is the change in the number of free parameters, every start set sets
// new parameters only and inside their bounds, and MakeEffect rebuilds it from kind and place.
TEST(Effects, EveryCandidatesNewParametersAreFreeCountedAndStartInsideTheirBounds) {
  const ChainModel base = TwoBodyMachine();
  const EffectHints hints = BandHints();
  const int base_free = FreeParameterCount(base);
  for (const EffectCandidate& c : EnumerateEffects(base, hints)) {
    const std::string what = std::string(EffectName(c.kind)) + " " + c.location;
    const auto params = ListParameters(c.model);
    for (const std::string& name : c.new_parameters) {
      const int i = FindParameter(params, name);
      ASSERT_GE(i, 0) << what << ": " << name;
      EXPECT_FALSE(params[static_cast<size_t>(i)].spec.fixed) << what << ": " << name;
    }
    EXPECT_EQ(FreeParameterCount(c.model) - base_free, c.extra_parameters) << what;
    for (const auto& set : c.start_sets)
      for (const auto& [name, value] : set) {
        EXPECT_NE(std::find(c.new_parameters.begin(), c.new_parameters.end(), name), c.new_parameters.end())
            << what << ": " << name;
        const int i = FindParameter(params, name);
        ASSERT_GE(i, 0) << what << ": " << name;
        EXPECT_GE(value, params[static_cast<size_t>(i)].spec.lower) << what << ": " << name;
        EXPECT_LE(value, params[static_cast<size_t>(i)].spec.upper) << what << ": " << name;
      }
    EffectCandidate again;
    ASSERT_TRUE(MakeEffect(base, hints, c.kind, c.location, &again)) << what;
    EXPECT_EQ(again.new_parameters, c.new_parameters) << what;
    const Eigen::VectorXd rebuilt = StartValues(ListParameters(again.model));
    ASSERT_EQ(rebuilt.size(), static_cast<Eigen::Index>(params.size())) << what;
    EXPECT_EQ(rebuilt, StartValues(params)) << what;
  }
  EffectCandidate none;
  EXPECT_FALSE(MakeEffect(base, hints, EffectKind::kExtraRotation, "head about y at K", &none));  // q is that rotation
  EXPECT_TRUE(MakeEffect(base, hints, EffectKind::kExtraRotation, "head about y off K toward -z", &none));  // parallel
  EXPECT_FALSE(MakeEffect(base, hints, EffectKind::kFoundation, "mounts tx", &none));  // tx is that mount
  EXPECT_FALSE(MakeEffect(base, hints, EffectKind::kFoundation, "mounts up", &none));
}

// A second rotation of head about y, parallel to q's: head's half-extents are sqrt(3 (6 - 5) / 50)
// = 0.245 m across x and sqrt(3 (6 - 2) / 50) = 0.49 m along z, so it starts 0.49 m above K (or
// below, the other candidate) and stays at least 0.245 m above (below) it; both pivot coordinates
// across y are fitted. There the two rotations are two (the mass matrix is positive definite); at
// K they would be one.
TEST(Effects, AParallelRotationStartsOffItsJointAlongTheBodyAndStaysOff) {
  const auto all = EnumerateEffects(TwoBodyMachine(), BandHints(), {EffectKind::kExtraRotation});
  const double h = std::sqrt(0.24);
  for (const int side : {1, -1}) {
    const EffectCandidate* c = FindCandidate(
        all, EffectKind::kExtraRotation, side > 0 ? "head about y off K toward +z" : "head about y off K toward -z");
    ASSERT_NE(c, nullptr) << side;
    const CompliantDof& d = c->model.dofs.back();
    EXPECT_EQ(d.axis, Eigen::Vector3d::UnitY());
    EXPECT_NEAR(d.pivot.z(), 1.0 + side * h, 1e-12);
    EXPECT_NEAR(side > 0 ? d.pivot_spec[2].lower : d.pivot_spec[2].upper, 1.0 + side * 0.5 * h, 1e-12);
    EXPECT_FALSE(d.pivot_spec[0].fixed);
    EXPECT_EQ(c->extra_parameters, 4);  // k, b, pivot x and z
    EXPECT_EQ(MassMatrix(c->model).llt().info(), Eigen::Success);
    ChainModel at_joint = c->model;
    at_joint.dofs.back().pivot = Eigen::Vector3d(0, 0, 1);
    EXPECT_NEAR(MassMatrix(at_joint).determinant(), 0.0, 1e-9 * MassMatrix(c->model).determinant());
  }
}

// The rotation of head about x through q's pivot K: M_ii = m |x cross (cog - K)|^2 + I_xx = 50 + 5.
// It starts at the band's geometric middle, sqrt(10 * 250) = 50 Hz; the alternative starts are at
// the hinted 41 Hz and the grid's 120 and 360 Hz (its 40 Hz lies within 10 % of 41 Hz).
TEST(Effects, AnExtraRotationStartsFromItsOwnInertiaAtTheHintedFrequencies) {
  const auto all = EnumerateEffects(TwoBodyMachine(), BandHints(), {EffectKind::kExtraRotation});
  const EffectCandidate* c = FindCandidate(all, EffectKind::kExtraRotation, "head about x at K");
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(c->model.num_dofs(), 3);
  const CompliantDof& d = c->model.dofs[2];
  EXPECT_EQ(d.name, "head_rx");
  EXPECT_EQ(d.kind, DofKind::kRotation);
  EXPECT_EQ(d.axis, Eigen::Vector3d::UnitX());
  EXPECT_EQ(d.pivot, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(d.body, 1);
  const double inertia = 55;
  const double k0 = KAt(inertia, 50);
  EXPECT_NEAR(d.stiffness.start, k0, 1e-12 * k0);
  EXPECT_NEAR(d.stiffness.lower, KAt(inertia, 3), 1e-12 * KAt(inertia, 3));
  EXPECT_NEAR(d.stiffness.upper, KAt(inertia, 5000), 1e-12 * KAt(inertia, 5000));
  EXPECT_NEAR(d.damping.start, BAt(inertia, k0, 0.05), 1e-12 * BAt(inertia, k0, 0.05));
  EXPECT_NEAR(d.damping.lower, BAt(inertia, KAt(inertia, 3), 0.001), 1e-12 * BAt(inertia, KAt(inertia, 3), 0.001));
  EXPECT_NEAR(d.damping.upper, BAt(inertia, KAt(inertia, 5000), 1.0), 1e-12 * BAt(inertia, KAt(inertia, 5000), 1.0));
  EXPECT_EQ(c->new_parameters,
            (std::vector<std::string>{"pivot_y_head_rx", "pivot_z_head_rx", "k_head_rx", "b_head_rx"}));
  EXPECT_EQ(c->extra_parameters, 4);
  // Its pivot is fitted across x from K, within twice head's half-extent past K and its COG
  // (0, 0, 2): the uniform box of head's second moments (I = diag(5, 5, 2), 50 kg) has
  // half-extents sqrt(3 (6 - 5) / 50) along y and sqrt(3 (6 - 2) / 50) along z.
  EXPECT_TRUE(d.pivot_spec[0].fixed);
  const double hy = std::sqrt(0.06), hz = std::sqrt(0.24);
  EXPECT_FALSE(d.pivot_spec[1].fixed);
  EXPECT_EQ(d.pivot_spec[1].start, 0.0);
  EXPECT_NEAR(d.pivot_spec[1].lower, -2 * hy, 1e-12);
  EXPECT_NEAR(d.pivot_spec[1].upper, 2 * hy, 1e-12);
  EXPECT_FALSE(d.pivot_spec[2].fixed);
  EXPECT_EQ(d.pivot_spec[2].start, 1.0);
  EXPECT_NEAR(d.pivot_spec[2].lower, 1 - 2 * hz, 1e-12);
  EXPECT_NEAR(d.pivot_spec[2].upper, 2 + 2 * hz, 1e-12);
  const double starts[3] = {41, 120, 360};
  ASSERT_EQ(c->start_sets.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const auto& set = c->start_sets[i];
    ASSERT_EQ(set.size(), 2u);
    const double k = KAt(inertia, starts[i]);
    EXPECT_EQ(set[0].first, "k_head_rx");
    EXPECT_NEAR(set[0].second, k, 1e-12 * k) << starts[i];
    EXPECT_EQ(set[1].first, "b_head_rx");
    EXPECT_NEAR(set[1].second, BAt(inertia, k, 0.05), 1e-12 * BAt(inertia, k, 0.05)) << starts[i];
  }
}

TEST(Effects, ANewDofTakesANameNoDofHas) {
  ChainModel m = TwoBodyMachine();
  m.dofs[1].name = "head_tx";
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(m, {}, EffectKind::kExtraTranslation, "head along x leaning toward y", &c));
  EXPECT_EQ(c.model.dofs.back().name, "head_tx2");
  EXPECT_EQ(c.model.dofs.back().kind, DofKind::kTranslation);
  // Its direction starts along x and may turn about z (toward y) by 45 degrees either way.
  EXPECT_EQ(c.model.dofs.back().axis, Eigen::Vector3d::UnitX());
  EXPECT_EQ(c.model.dofs.back().turn_about, Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(c.model.dofs.back().axis_turn.upper, std::numbers::pi / 4, 1e-15);
  EXPECT_FALSE(c.model.dofs.back().axis_turn.fixed);
  EXPECT_NE(std::find(c.new_parameters.begin(), c.new_parameters.end(), "turn_head_tx2"), c.new_parameters.end());
  // A translation of head moves its 50 kg: at the default 100 Hz, k = 50 (2 pi 100)^2.
  EXPECT_NEAR(c.model.dofs.back().stiffness.start, KAt(50, 100), 1e-12 * KAt(50, 100));
}

// Mounts go outside every DOF of the model, listed first. Under base's COG (base has no
// rotation to give a pivot): about y they carry I_yy of base, 20, and head at 1 m, 50 + 5;
// along z the 250 kg of both. Each mount has starts at 20 and 60 Hz: four combinations.
TEST(Effects, FoundationMountsGoFirstWithEveryCombinationOfTheirStarts) {
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(TwoBodyMachine(), {}, EffectKind::kFoundation, "mounts ry+tz", &c));
  EXPECT_EQ(c.location, "mounts ry+tz");
  EXPECT_EQ(c.mounts, "ry+tz");
  ASSERT_EQ(c.model.num_dofs(), 4);
  const char* names[4] = {"mount_ry", "mount_tz", "tx", "q"};
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(c.model.dofs[i].name, names[i]);
  EXPECT_EQ(c.model.dofs[0].kind, DofKind::kRotation);
  EXPECT_EQ(c.model.dofs[0].axis, Eigen::Vector3d::UnitY());
  EXPECT_EQ(c.model.dofs[0].pivot, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(c.model.dofs[1].kind, DofKind::kTranslation);
  EXPECT_EQ(c.model.dofs[1].axis, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(c.model.dofs[0].body, 0);
  EXPECT_EQ(c.model.dofs[1].body, 0);
  EXPECT_EQ(c.new_parameters, (std::vector<std::string>{"k_mount_ry", "b_mount_ry", "k_mount_tz", "b_mount_tz"}));
  EXPECT_EQ(c.extra_parameters, 4);
  ASSERT_EQ(c.start_sets.size(), 4u);
  const double f_ry[4] = {20, 20, 60, 60}, f_tz[4] = {20, 60, 20, 60};
  for (size_t i = 0; i < 4; ++i) {
    const auto& set = c.start_sets[i];
    ASSERT_EQ(set.size(), 4u);
    EXPECT_EQ(set[0].first, "k_mount_ry");
    EXPECT_NEAR(set[0].second, KAt(75, f_ry[i]), 1e-12 * KAt(75, f_ry[i])) << i;
    EXPECT_EQ(set[2].first, "k_mount_tz");
    EXPECT_NEAR(set[2].second, KAt(250, f_tz[i]), 1e-12 * KAt(250, f_tz[i])) << i;
    EXPECT_NEAR(set[3].second, BAt(250, KAt(250, f_tz[i]), 0.05), 1e-12 * BAt(250, KAt(250, f_tz[i]), 0.05)) << i;
  }
}

// A rocking mount about y: its heading is fitted, and its pivot along x (across its axis, not up),
// at the level of base's COG (base has no rotation to give a joint), from either edge of base,
// whose half-extent is that of the uniform box of its second moment int x^2 dm = (20 + 20 + 10)
// / 2 - 20 = 5 kg m^2: h = sqrt(3 * 5 / 200) m. It starts at the +h edge, where it carries I_yy
// of base, 20, base's 200 kg at h, and head at (h, 1 m), 50 (1 + h^2) + 5. Eight combinations
// of starts.
TEST(Effects, ARockingMountFitsItsPivotAcrossItsAxisFromEveryStart) {
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(TwoBodyMachine(), {}, EffectKind::kFoundation, "mounts rock_y+tz", &c));
  EXPECT_EQ(c.location, "mounts rock_y+tz");
  EXPECT_EQ(c.mounts, "rock_y+tz");
  ASSERT_EQ(c.model.num_dofs(), 4);
  const char* names[4] = {"mount_rock_y", "mount_tz", "tx", "q"};
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(c.model.dofs[i].name, names[i]);
  EXPECT_EQ(c.model.dofs[0].kind, DofKind::kRotation);
  EXPECT_EQ(c.model.dofs[0].axis, Eigen::Vector3d::UnitY());
  const double h = std::sqrt(3.0 * 5.0 / 200.0);
  EXPECT_EQ(c.model.dofs[0].pivot, Eigen::Vector3d(h, 0, 1));
  EXPECT_FALSE(c.model.dofs[0].pivot_spec[0].fixed);
  EXPECT_TRUE(c.model.dofs[0].pivot_spec[1].fixed);
  EXPECT_TRUE(c.model.dofs[0].pivot_spec[2].fixed);
  EXPECT_EQ(c.model.dofs[1].kind, DofKind::kTranslation);
  EXPECT_EQ(c.model.dofs[1].axis, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(c.model.dofs[0].body, 0);
  EXPECT_EQ(c.model.dofs[1].body, 0);
  EXPECT_EQ(c.new_parameters, (std::vector<std::string>{"pivot_x_mount_rock_y", "turn_mount_rock_y", "k_mount_rock_y",
                                                        "b_mount_rock_y", "k_mount_tz", "b_mount_tz"}));
  EXPECT_EQ(c.extra_parameters, 6);
  // Its heading turns about the vertical by up to 45 degrees either way, from y.
  EXPECT_EQ(c.model.dofs[0].turn_about, Eigen::Vector3d::UnitZ());
  EXPECT_FALSE(c.model.dofs[0].axis_turn.fixed);
  EXPECT_EQ(c.model.dofs[0].axis_turn.start, 0.0);
  EXPECT_NEAR(c.model.dofs[0].axis_turn.upper, std::numbers::pi / 4, 1e-15);
  // The pivot may go twice the half-extent past base's COG either way.
  EXPECT_NEAR(c.model.dofs[0].pivot_spec[0].lower, -2 * h, 1e-12);
  EXPECT_NEAR(c.model.dofs[0].pivot_spec[0].upper, 2 * h, 1e-12);
  ASSERT_EQ(c.start_sets.size(), 8u);
  const double inertia = 20 + 200 * h * h + 50 * (1 + h * h) + 5;
  std::set<std::tuple<int, int, int>> seen;  // (f_ry, f_tz, pivot: -1, 1)
  for (const auto& set : c.start_sets) {
    std::map<std::string, double> v(set.begin(), set.end());
    ASSERT_EQ(v.size(), 5u);  // the heading starts at 0 in every set
    const int f_ry = std::abs(v["k_mount_rock_y"] - KAt(inertia, 20)) < 1e-9 * KAt(inertia, 20)   ? 20
                     : std::abs(v["k_mount_rock_y"] - KAt(inertia, 60)) < 1e-9 * KAt(inertia, 60) ? 60
                                                                                                  : -1;
    const int f_tz = std::abs(v["k_mount_tz"] - KAt(250, 20)) < 1e-9 * KAt(250, 20)   ? 20
                     : std::abs(v["k_mount_tz"] - KAt(250, 60)) < 1e-9 * KAt(250, 60) ? 60
                                                                                      : -1;
    EXPECT_NE(f_ry, -1);
    EXPECT_NE(f_tz, -1);
    if (f_tz > 0) EXPECT_NEAR(v["b_mount_tz"], BAt(250, KAt(250, f_tz), 0.05), 1e-9 * BAt(250, KAt(250, f_tz), 0.05));
    const double x = v["pivot_x_mount_rock_y"];
    const int side = std::abs(x - h) < 1e-12 ? 1 : std::abs(x + h) < 1e-12 ? -1 : 9;
    EXPECT_NE(side, 9) << x;
    seen.insert({f_ry, f_tz, side});
  }
  EXPECT_EQ(seen.size(), 8u);
}

// A yaw mount turns base about the vertical through a point fitted across it (x and y), from
// base's COG (its joint), twice base's half-extent past it either way (in x, h as above; in y,
// int y^2 dm = (20 + 20 + 10) / 2 - 20 = 5 kg m^2 too).
TEST(Effects, AYawMountFitsTheVerticalItTurnsAbout) {
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(TwoBodyMachine(), {}, EffectKind::kFoundation, "mounts rz", &c));
  const CompliantDof& d = c.model.dofs[0];
  EXPECT_EQ(d.name, "mount_rz");
  EXPECT_EQ(d.axis, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(d.pivot, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(c.new_parameters,
            (std::vector<std::string>{"pivot_x_mount_rz", "pivot_y_mount_rz", "k_mount_rz", "b_mount_rz"}));
  EXPECT_EQ(c.extra_parameters, 4);
  const double h = std::sqrt(3.0 * 5.0 / 200.0);
  for (int a : {0, 1}) {
    EXPECT_FALSE(d.pivot_spec[a].fixed) << a;
    EXPECT_NEAR(d.pivot_spec[a].lower, -2 * h, 1e-12) << a;
    EXPECT_NEAR(d.pivot_spec[a].upper, 2 * h, 1e-12) << a;
  }
  EXPECT_TRUE(d.pivot_spec[2].fixed);
}

// A foundation's mounts are compliances of the root body against the ground: each is also an
// extra rotation or translation of it, named along its fitted axis and about its fitted pivot.
TEST(Effects, AFoundationsMountsAreAlsoNamedAsTheRootBodysOwnCompliances) {
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(TwoBodyMachine(), {}, EffectKind::kFoundation, "mounts rock_y+tz", &c));
  ChainModel fitted = c.model;
  fitted.dofs[0].pivot = Eigen::Vector3d(0.25, 0, 1);
  fitted.dofs[0].axis = Eigen::Vector3d(0.6, 0.8, 0);  // turned by the fit
  EXPECT_EQ(SamePhysicsNames(EffectKind::kFoundation, c.mounts, fitted),
            (std::vector<std::string>{"extra_rotation (base about (0.6, 0.8, 0) at (0.25, 0, 1))",
                                      "extra_translation (base along z)"}));
  EXPECT_TRUE(SamePhysicsNames(EffectKind::kMissingMass, "", fitted).empty());
}

// The root body's own translation against the ground, along a leaning axis, is a foundation mount
// along that axis (one no axis-aligned mount is): named so, along its fitted axis.
TEST(Effects, ATranslationOfTheRootBodyIsAlsoNamedAFoundationMount) {
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(TwoBodyMachine(), {}, EffectKind::kExtraTranslation, "base along z leaning toward x", &c));
  ChainModel fitted = c.model;
  CompliantDof& d = fitted.dofs.back();
  ASSERT_EQ(d.body, 0);
  d.axis = Eigen::Vector3d(0.6, 0, 0.8);  // z turned toward x by the fit
  EXPECT_EQ(SamePhysicsNames(EffectKind::kExtraTranslation, "", fitted),
            (std::vector<std::string>{"foundation (a mount along (0.6, 0, 0.8))"}));
  EffectCandidate head;
  ASSERT_TRUE(MakeEffect(TwoBodyMachine(), {}, EffectKind::kExtraTranslation, "head along x leaning toward y", &head));
  EXPECT_TRUE(SamePhysicsNames(EffectKind::kExtraTranslation, "", head.model).empty());
}

// Where the root already turns about the axis at its joint, a rocking mount about it through
// the joint would be that rotation again (M singular): its pivot starts at either edge only.
TEST(Effects, ARockingMountAboutTheRootsOwnAxisStartsOffItsJoint) {
  ChainModel m = TwoBodyMachine();
  m.dofs[0].kind = DofKind::kRotation;  // base tilts about y at its COG instead of sliding
  m.dofs[0].axis = Eigen::Vector3d::UnitY();
  m.dofs[0].pivot = Eigen::Vector3d(0, 0, 1);
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(m, {}, EffectKind::kFoundation, "mounts rock_y", &c));
  const double h = std::sqrt(3.0 * 5.0 / 200.0);
  EXPECT_NEAR(std::abs(c.model.dofs[0].pivot.x()), h, 1e-12);
  EXPECT_EQ(c.model.dofs[0].pivot.x(), c.model.dofs[0].pivot_spec[0].start);
  ASSERT_EQ(c.start_sets.size(), 4u);  // 20 and 60 Hz, either edge
  for (const auto& set : c.start_sets) {
    std::map<std::string, double> v(set.begin(), set.end());
    EXPECT_NEAR(std::abs(v.at("pivot_x_mount_rock_y")), h, 1e-12);
  }
}

// One mass on one spring and damper: w = sqrt(k / M) = 100 rad/s, and the loss factor that
// dissipates as much per cycle at w is eta = b w / k = 60 * 100 / 1e6. The causal joint's
// reference is the mode straining it, at w / 2 pi.
TEST(Effects, AHystereticJointDissipatesAsTheViscousOneAtItsFrequency) {
  ChainModel m;
  RigidBody b;
  b.name = "b";
  b.mass = 100;
  b.cog = Eigen::Vector3d(0, 0, 1);
  b.inertia = 10 * Eigen::Matrix3d::Identity();
  m.bodies.push_back(b);
  CompliantDof t;
  t.name = "t";
  t.kind = DofKind::kTranslation;
  t.axis = Eigen::Vector3d::UnitX();
  t.body = 0;
  t.stiffness = {1e6, 1e4, 1e8, false};
  t.damping = {60, 1, 1e4, false};
  m.dofs.push_back(t);
  m.points.push_back({"P", "", 0, Eigen::Vector3d(0, 0, 1)});
  m.measurement_point = 0;
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(m, {}, EffectKind::kHystereticDamping, "joint t", &c));
  const CompliantDof& h = c.model.dofs[0];
  EXPECT_EQ(h.damping_model, DampingModel::kHysteretic);
  // Half the dissipation each way: eta = 3e-3 and b = 30 (still fitted, within its bounds).
  EXPECT_NEAR(h.loss_factor.start, 3e-3, 1e-15);
  EXPECT_EQ(h.loss_factor.lower, 1e-4);
  EXPECT_EQ(h.loss_factor.upper, 2.0);
  EXPECT_FALSE(h.loss_factor.fixed);
  EXPECT_NEAR(h.reference_hz, 100 / (2 * std::numbers::pi), 1e-9);
  EXPECT_FALSE(h.damping.fixed);
  EXPECT_EQ(h.damping.start, 30.0);
  EXPECT_EQ(h.damping.lower, 1.0);
  EXPECT_EQ(h.damping.upper, 1e4);
  EXPECT_EQ(c.new_parameters, (std::vector<std::string>{"eta_t"}));
  EXPECT_EQ(c.extra_parameters, 1);
  ASSERT_EQ(c.start_sets.size(), 2u);
  EXPECT_NEAR(c.start_sets[0][0].second, 3e-3, 1e-15);
  EXPECT_NEAR(c.start_sets[1][0].second, 9e-3, 1e-15);  // twice the dissipation at w
  // Not offered where the joint is hysteretic already, or its k or b is not fitted.
  EffectCandidate again;
  EXPECT_FALSE(MakeEffect(c.model, {}, EffectKind::kHystereticDamping, "joint t", &again));
  m.dofs[0].damping.fixed = true;
  EXPECT_FALSE(MakeEffect(m, {}, EffectKind::kHystereticDamping, "joint t", &again));
}

// 5 % of the host's mass at its COG, free between 0.1 % and 100 % of it and anywhere within
// 3 m of the machine's points and COGs (here x 0 .. 0.1, y 0, z 1 .. 2.5).
TEST(Effects, AMissingMassStartsOnItsHostAndMayMoveAroundTheMachine) {
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(TwoBodyMachine(), {}, EffectKind::kMissingMass, "on head", &c));
  ASSERT_EQ(c.model.num_bodies(), 3);
  const RigidBody& lump = c.model.bodies[2];
  EXPECT_EQ(lump.name, "missing_mass_on_head");
  EXPECT_EQ(lump.parent, 1);
  EXPECT_DOUBLE_EQ(lump.mass, 2.5);
  EXPECT_EQ(lump.cog, Eigen::Vector3d(0, 0, 2));
  EXPECT_NEAR(lump.inertia(0, 0), 2.5 * 0.4 * 0.4 / 6, 1e-15);
  EXPECT_DOUBLE_EQ(lump.mass_spec.lower, 0.05);
  EXPECT_DOUBLE_EQ(lump.mass_spec.upper, 50);
  const double lo[3] = {-3, -3, -2}, hi[3] = {3.1, 3, 5.5};
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(lump.cog_spec[a].lower, lo[a], 1e-15) << a;
    EXPECT_NEAR(lump.cog_spec[a].upper, hi[a], 1e-15) << a;
    EXPECT_FALSE(lump.cog_spec[a].fixed);
  }
  EXPECT_EQ(c.new_parameters, (std::vector<std::string>{"m_missing_mass_on_head", "cog_x_missing_mass_on_head",
                                                        "cog_y_missing_mass_on_head", "cog_z_missing_mass_on_head"}));
  ASSERT_EQ(c.start_sets.size(), 9u);  // 5, 15 and 30 %, each at the COG and 1.5 m above and below
  EXPECT_DOUBLE_EQ(c.start_sets[4][0].second, 7.5);
  EXPECT_DOUBLE_EQ(c.start_sets[4][3].second, 3.5);
  EXPECT_DOUBLE_EQ(c.start_sets[5][3].second, 0.5);
  EXPECT_DOUBLE_EQ(c.start_sets[8][0].second, 15.0);
  EXPECT_DOUBLE_EQ(c.start_sets[8][3].second, 0.5);
}

// A tool of 2 % of the host's mass at P on two springs, x and y. Its starts are the hinted modes
// above the band's middle (180 Hz; 41 Hz is not) and 70 % of the band's top, 175 Hz, which lies
// within 10 % of 180 Hz: one start, k = 1 kg (2 pi 180)^2 on each axis.
// Its springs start together at every hinted frequency and at 0.7 of the band's top: a tool mode
// may sit anywhere in the band, in any lateral direction.
TEST(Effects, AToolModeHangsAMassOnSpringsAtPAndStartsAtEveryHint) {
  EffectHints hints = BandHints();
  hints.frequencies_hz = {41, 120};
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(TwoBodyMachine(), hints, EffectKind::kToolMode, "at P", &c));
  ASSERT_EQ(c.model.num_bodies(), 3);
  const RigidBody& tool = c.model.bodies[2];
  EXPECT_EQ(tool.name, "tool");
  EXPECT_EQ(tool.parent, 1);
  EXPECT_DOUBLE_EQ(tool.mass, 1.0);
  EXPECT_EQ(tool.cog, Eigen::Vector3d(0.1, 0, 2.5));
  ASSERT_EQ(c.model.num_dofs(), 4);
  EXPECT_EQ(c.model.dofs[2].name, "tool_x");
  EXPECT_EQ(c.model.dofs[3].name, "tool_y");
  EXPECT_EQ(c.model.dofs[3].axis, Eigen::Vector3d::UnitY());
  EXPECT_EQ(c.model.dofs[3].body, 2);
  EXPECT_EQ(c.new_parameters,
            (std::vector<std::string>{"k_tool_x", "b_tool_x", "k_tool_y", "b_tool_y", "m_tool", "turn_tool_x"}));
  EXPECT_EQ(c.extra_parameters, 6);
  // The first spring's heading is fitted, up to 45 degrees either way about the vertical: turned
  // by 30 degrees it lies where the 30-degree candidate's first spring does.
  const CompliantDof& u = c.model.dofs[2];
  EXPECT_FALSE(u.axis_turn.fixed);
  EXPECT_EQ(u.axis_turn.start, 0.0);
  EXPECT_DOUBLE_EQ(u.axis_turn.lower, -std::numbers::pi / 4);
  EXPECT_DOUBLE_EQ(u.axis_turn.upper, std::numbers::pi / 4);
  EXPECT_TRUE(TurnedAxis(u, std::numbers::pi / 6).isApprox(Eigen::Vector3d(std::sqrt(3.0) / 2, 0.5, 0), 1e-15));
  EXPECT_TRUE(c.model.dofs[3].axis_turn.fixed);  // the second stays at 90 degrees from the start
  // Isotropic at every hint, then at every hint with the x or the y spring three times the
  // frequency (k nine times, b three times: the same zeta).
  const std::vector<double> starts_hz = {41, 120, 0.7 * hints.band_hi_hz};
  ASSERT_EQ(c.start_sets.size(), 3 * starts_hz.size());
  for (size_t i = 0; i < starts_hz.size(); ++i) {
    const double k = KAt(1, starts_hz[i]);
    const auto& iso = c.start_sets[i];
    ASSERT_EQ(iso.size(), 4u);
    EXPECT_EQ(iso[0].first, "k_tool_x");
    EXPECT_EQ(iso[2].first, "k_tool_y");
    EXPECT_NEAR(iso[0].second, k, 1e-12 * k);
    EXPECT_NEAR(iso[2].second, k, 1e-12 * k);
    for (size_t stiff = 0; stiff < 2; ++stiff) {
      const auto& one = c.start_sets[starts_hz.size() + 2 * i + stiff];
      EXPECT_NEAR(one[2 * stiff].second, 9 * k, 1e-11 * k);
      EXPECT_NEAR(one[2 * (1 - stiff)].second, k, 1e-12 * k);
      EXPECT_NEAR(one[2 * stiff + 1].second, 3 * iso[2 * stiff + 1].second, 1e-12 * iso[2 * stiff + 1].second);
    }
  }
  // The same tool with its springs turned: along 30 and 120 degrees in the x-y plane.
  EffectCandidate turned;
  ASSERT_TRUE(
      MakeEffect(TwoBodyMachine(), hints, EffectKind::kToolMode, "at P, springs along 30 and 120 deg", &turned));
  ASSERT_EQ(turned.model.num_dofs(), 4);
  EXPECT_EQ(turned.model.dofs[2].name, "tool_u");
  EXPECT_TRUE(turned.model.dofs[2].axis.isApprox(Eigen::Vector3d(std::sqrt(3.0) / 2, 0.5, 0), 1e-15));
  EXPECT_TRUE(turned.model.dofs[3].axis.isApprox(Eigen::Vector3d(-0.5, std::sqrt(3.0) / 2, 0), 1e-15));
}

TEST(Effects, TheObservationEffectsFreeWhatTheModelHasFixed) {
  const ChainModel base = TwoBodyMachine();
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(base, {}, EffectKind::kSensorMisalignment, "accelerometer at P", &c));
  EXPECT_TRUE(c.model.observation.active);
  EXPECT_EQ(c.model.observation.sensor_angle_x.lower, -0.3);
  EXPECT_EQ(c.model.observation.sensor_angle_z.upper, 0.3);
  EXPECT_EQ(c.new_parameters, (std::vector<std::string>{"sensor_angle_x", "sensor_angle_y", "sensor_angle_z"}));
  EffectCandidate again;
  EXPECT_FALSE(
      MakeEffect(c.model, {}, EffectKind::kSensorMisalignment, "accelerometer at P", &again));  // fitted already

  ASSERT_TRUE(MakeEffect(base, {}, EffectKind::kWindowBias, "data", &c));
  EXPECT_EQ(c.model.observation.window_decay.start, 0.5);
  EXPECT_FALSE(c.model.observation.window_decay.fixed);
  EXPECT_EQ(c.new_parameters, (std::vector<std::string>{"window_decay"}));
  EXPECT_EQ(c.extra_parameters, 1);
  EXPECT_EQ(c.evidence, Evidence::kFrf);
  EXPECT_FALSE(MakeEffect(c.model, {}, EffectKind::kWindowBias, "data", &again));  // fitted already
}

// A header that says the window is left in the data makes the decay known: 1 / tau, fixed.
TEST(Effects, AWindowTheHeaderDeclaresIsTakenAsKnownNotFitted) {
  EffectHints hints;
  hints.header_window_decay = 2.0;
  const auto all = EnumerateEffects(TwoBodyMachine(), hints, {EffectKind::kWindowBias});
  ASSERT_EQ(all.size(), 1u);
  const EffectCandidate& c = all[0];
  EXPECT_EQ(c.location, "header: exponential window tau = 0.5 s not corrected");
  EXPECT_EQ(c.evidence, Evidence::kHeader);
  EXPECT_TRUE(c.model.observation.window_decay.fixed);
  EXPECT_EQ(c.model.observation.window_decay.start, 2.0);
  EXPECT_TRUE(c.new_parameters.empty());
  EXPECT_EQ(c.extra_parameters, 0);
  EXPECT_TRUE(c.start_sets.empty());
}

TEST(Effects, ACouplingIsOfferedOncePerPairNotCoupledYet) {
  ChainModel m = TwoBodyMachine();
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(m, {}, EffectKind::kJointCoupling, "tx-q", &c));
  ASSERT_EQ(c.model.couplings.size(), 1u);
  EXPECT_EQ(c.model.couplings[0].dof_i, 0);
  EXPECT_EQ(c.model.couplings[0].dof_j, 1);
  EXPECT_EQ(c.model.couplings[0].coefficient.start, 0.0);
  EXPECT_EQ(c.new_parameters, (std::vector<std::string>{"kc_tx_q"}));
  ASSERT_EQ(c.start_sets.size(), 4u);  // weak and strong, of either sign
  EXPECT_EQ(c.start_sets[3][0].second, -0.5);
  m.couplings.push_back({1, 0, {0.1, -0.9, 0.9, false}});  // the same pair, either order
  EXPECT_TRUE(EnumerateEffects(m, {}, {EffectKind::kJointCoupling}).empty());
}

// Mounts go in front of the DOFs; a coupling of the model still joins the same two DOFs.
TEST(Effects, FoundationMountsKeepACouplingOnItsOwnDofs) {
  ChainModel m = TwoBodyMachine();
  m.couplings.push_back({0, 1, {0.1, -0.9, 0.9, false}});  // tx-q
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(m, {}, EffectKind::kFoundation, "mounts ry+tz", &c));
  ASSERT_EQ(c.model.couplings.size(), 1u);
  EXPECT_EQ(c.model.dofs[static_cast<size_t>(c.model.couplings[0].dof_i)].name, "tx");
  EXPECT_EQ(c.model.dofs[static_cast<size_t>(c.model.couplings[0].dof_j)].name, "q");
  const auto params = ListParameters(c.model);
  EXPECT_TRUE(std::any_of(params.begin(), params.end(), [](const auto& p) { return p.name == "kc_tx_q"; }));
}

// Kp switched the other way: on, with its factor fitted from 1 (gravity as it is); off, nothing.
TEST(Effects, TheGravityEffectSwitchesKpTheOtherWay) {
  ChainModel m = TwoBodyMachine();
  EffectCandidate c;
  ASSERT_TRUE(MakeEffect(m, {}, EffectKind::kGravityStiffness, "Kp included", &c));
  EXPECT_TRUE(c.model.gravity.include_stiffness);
  EXPECT_EQ(c.model.gravity.stiffness_scale.start, 1.0);
  EXPECT_FALSE(c.model.gravity.stiffness_scale.fixed);
  EXPECT_EQ(c.new_parameters, (std::vector<std::string>{"kp_scale"}));
  m.gravity.include_stiffness = true;
  ASSERT_TRUE(MakeEffect(m, {}, EffectKind::kGravityStiffness, "Kp left out", &c));
  EXPECT_FALSE(c.model.gravity.include_stiffness);
  EXPECT_TRUE(c.new_parameters.empty());
  EXPECT_EQ(c.extra_parameters, 0);
}

}  // namespace
// The foundation made from its mounts is the one its location names.
TEST(Effects, FoundationFromItsMountsIsTheOneItsLocationNames) {
  EffectCandidate by_name, by_mounts;
  ASSERT_TRUE(MakeEffect(TwoBodyMachine(), {}, EffectKind::kFoundation, "mounts ry+tz", &by_name));
  ASSERT_TRUE(MakeFoundation(TwoBodyMachine(), {}, "ry+tz", &by_mounts));
  EXPECT_EQ(by_mounts.location, by_name.location);
  EXPECT_EQ(by_mounts.new_parameters, by_name.new_parameters);
  ASSERT_EQ(by_mounts.model.num_dofs(), by_name.model.num_dofs());
  for (int i = 0; i < by_name.model.num_dofs(); ++i)
    EXPECT_EQ(by_mounts.model.dofs[i].name, by_name.model.dofs[i].name);
  EffectCandidate none;
  EXPECT_FALSE(MakeFoundation(TwoBodyMachine(), {}, "up", &none));
}

}  // namespace identify
