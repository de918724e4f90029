#include "identify/diagnose/effects.hpp"

#include <fmt/format.h>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>
#include <string_view>

#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
const char* kAxisName[3] = {"x", "y", "z"};

std::string Coordinates(const Eigen::Vector3d& v) {
  return fmt::format("({:.3g}, {:.3g}, {:.3g})", v.x(), v.y(), v.z());
}

std::string PlaceName(const ChainModel& m, const Eigen::Vector3d& r) {
  for (const auto& p : m.points)
    if ((p.position - r).norm() < 1e-9) return p.name;
  return Coordinates(r);
}

int RootBody(const ChainModel& m) {
  for (int b = 0; b < m.num_bodies(); ++b)
    if (m.bodies[static_cast<size_t>(b)].parent < 0) {
      for (const auto& d : m.dofs)
        if (d.body == b) return b;
    }
  return m.num_bodies() > 0 ? 0 : -1;
}

// The DOFs on body b itself (its joint with its carrier).
std::vector<int> DofsOn(const ChainModel& m, int b) {
  std::vector<int> out;
  for (int i = 0; i < m.num_dofs(); ++i)
    if (m.dofs[static_cast<size_t>(i)].body == b) out.push_back(i);
  return out;
}

// Where body b's joint is: the pivot of its first rotation, else its COG.
Eigen::Vector3d JointPoint(const ChainModel& m, int b) {
  for (int i : DofsOn(m, b))
    if (m.dofs[static_cast<size_t>(i)].kind == DofKind::kRotation) return m.dofs[static_cast<size_t>(i)].pivot;
  return m.bodies[static_cast<size_t>(b)].cog;
}

// The DOF of body b of this kind along (about) `axis`, or -1.
int DofAlong(const ChainModel& m, int b, DofKind kind, const Eigen::Vector3d& axis) {
  for (int i : DofsOn(m, b)) {
    const auto& d = m.dofs[static_cast<size_t>(i)];
    if (d.kind == kind && std::abs(std::abs(d.axis.dot(axis)) - 1.0) < 1e-9) return i;
  }
  return -1;
}

bool HasDof(const ChainModel& m, int b, DofKind kind, const Eigen::Vector3d& axis) {
  return DofAlong(m, b, kind, axis) >= 0;
}

std::string UniqueDofName(const ChainModel& m, const std::string& base) {
  std::string name = base;
  for (int k = 2; m.FindDof(name) >= 0; ++k) name = base + std::to_string(k);
  return name;
}

// Start value and bounds of a new DOF from its own inertia: k = M_ii (2 pi f)^2 for f in the
// hints and a coarse grid, b for a damping ratio of 5 %; bounds for 3 Hz .. 5 kHz and damping
// ratios 0.1 % .. 100 %.
void SetNewDofParameters(ChainModel* m, int dof, const EffectHints& hints, EffectCandidate* c,
                         const std::vector<double>& grid = {40.0, 120.0, 360.0}) {
  const Eigen::MatrixXd M = MassMatrix(*m);
  const double Mii = std::max(M(dof, dof), 1e-12);
  auto k_of = [&](double f) { return Mii * std::pow(kTwoPi * f, 2); };
  auto b_of = [&](double k, double zeta) { return 2.0 * zeta * std::sqrt(k * Mii); };
  CompliantDof& d = m->dofs[static_cast<size_t>(dof)];
  const double klo = k_of(3.0), khi = k_of(5000.0);
  const double k0 = k_of(hints.band_hi_hz > 0 ? std::sqrt(std::max(hints.band_lo_hz, 5.0) * hints.band_hi_hz) : 100.0);
  d.stiffness = {k0, klo, khi, false};
  d.damping = {b_of(k0, 0.05), b_of(klo, 0.001), b_of(khi, 1.0), false};
  std::vector<double> freqs = hints.frequencies_hz;
  for (double f : grid) freqs.push_back(f);
  std::set<long> seen;
  for (double f : freqs) {
    if (!(f > 3.0 && f < 5000.0)) continue;
    if (!seen.insert(std::lround(10 * std::log(f))).second) continue;  // ~10 % apart
    const double k = k_of(f);
    c->start_sets.push_back({{"k_" + d.name, k}, {"b_" + d.name, b_of(k, 0.05)}});
  }
  c->new_parameters.push_back("k_" + d.name);
  c->new_parameters.push_back("b_" + d.name);
  c->extra_parameters += 2;
}

// Cartesian product of start sets (for effects with several new DOFs).
void CombineStartSets(std::vector<std::vector<std::pair<std::string, double>>> a,
                      const std::vector<std::vector<std::pair<std::string, double>>>& b, size_t limit,
                      std::vector<std::vector<std::pair<std::string, double>>>* out) {
  out->clear();
  if (a.empty()) a.push_back({});
  for (const auto& x : a)
    for (const auto& y : b) {
      auto z = x;
      z.insert(z.end(), y.begin(), y.end());
      out->push_back(z);
      if (out->size() >= limit) return;
    }
  if (b.empty()) *out = a;
}

// A body's half-extent along each axis: that of the uniform box with its second moments of mass
// about its COG (int x_a^2 dm = tr(I) / 2 - I_aa), at least 0.1 m.
Eigen::Vector3d HalfExtent(const RigidBody& b) {
  Eigen::Vector3d h;
  for (int a = 0; a < 3; ++a)
    h[a] = std::max(0.1, std::sqrt(3.0 * std::max(0.5 * b.inertia.trace() - b.inertia(a, a), 0.0) / b.mass));
  return h;
}

// Frees coordinate a of d's pivot, from `start`, within twice the host's half-extent past its
// joint and its COG (where a compliance inside the body can turn it); one more parameter of the
// candidate. Returns the parameter's name.
std::string FreePivotCoordinate(const RigidBody& host, const Eigen::Vector3d& joint, int a, double start,
                                CompliantDof* d, EffectCandidate* c) {
  const Eigen::Vector3d extent = HalfExtent(host);
  d->pivot[a] = start;
  d->pivot_spec[a] = {start, std::min(joint[a], host.cog[a]) - 2.0 * extent[a],
                      std::max(joint[a], host.cog[a]) + 2.0 * extent[a], false};
  const std::string name = PivotParameterName(d->name, a);
  c->new_parameters.push_back(name);
  c->extra_parameters += 1;
  return name;
}

// A rotation of body b about the axis `axis`, with its pivot fitted across the axis. `side` 0:
// from the body's joint, where the body has no rotation about that axis. `side` +1 or -1: where
// it has one, about a parallel line off that joint (a column bending along its height above the
// tilt of its foot, a spindle in its bearings below the ram's tilt), on one side of it along the
// body's longest direction across the axis, at least a quarter of the body's extent there away:
// at the joint the two rotations would be one, and near it a second spring in series with the
// joint's, which imitates a joint's frequency-dependent damping (a hysteretic joint) instead.
bool ExtraRotation(const ChainModel& base, const EffectHints& hints, int b, int axis, int side, EffectCandidate* c) {
  const Eigen::Vector3d n = Eigen::Vector3d::Unit(axis);
  if (base.bodies[static_cast<size_t>(b)].parent < 0 || DofsOn(base, b).empty()) return false;
  const int parallel = DofAlong(base, b, DofKind::kRotation, n);
  if ((parallel >= 0) != (side != 0)) return false;
  c->kind = EffectKind::kExtraRotation;
  c->model = base;
  const Eigen::Vector3d joint = parallel >= 0 ? base.dofs[static_cast<size_t>(parallel)].pivot : JointPoint(base, b);
  const RigidBody& host = base.bodies[static_cast<size_t>(b)];
  const Eigen::Vector3d extent = HalfExtent(host);
  int along = -1;  // the longest direction across the axis
  for (int a = 0; a < 3; ++a)
    if (a != axis && (along < 0 || extent[a] > extent[along])) along = a;
  CompliantDof d;
  d.name = UniqueDofName(base, host.name + "_r" + kAxisName[axis]);
  d.description = "added by the diagnosis: compliant rotation";
  d.kind = DofKind::kRotation;
  d.axis = n;
  d.pivot = joint;
  d.pivot[along] += side * extent[along];
  d.body = b;
  // The pivot is fitted across the axis, from the joint: a compliance inside a body (a column
  // bending at its foot, a ram at its guideway) turns it about a line that need not pass
  // through its joint, and a rotation about the wrong line moves the tip in the wrong ratio of
  // rotation to translation, which a spring elsewhere then imitates.
  for (int a = 0; a < 3; ++a)
    if (a != axis) FreePivotCoordinate(host, joint, a, d.pivot[a], &d, c);
  if (side > 0) d.pivot_spec[along].lower = joint[along] + 0.5 * extent[along];
  if (side < 0) d.pivot_spec[along].upper = joint[along] - 0.5 * extent[along];
  c->model.dofs.push_back(d);
  c->location = side == 0 ? fmt::format("{} about {} at {}", host.name, kAxisName[axis], PlaceName(base, joint))
                          : fmt::format("{} about {} off {} toward {}{}", host.name, kAxisName[axis],
                                        PlaceName(base, joint), side > 0 ? "+" : "-", kAxisName[along]);
  SetNewDofParameters(&c->model, c->model.num_dofs() - 1, hints, c);
  return true;
}

// A compliance inside a body along a direction leaning from the axis `axis` toward another: the
// direction turned about the third axis `about` by up to 45 degrees, to fit (a guideway or a
// column yields along the direction its stiffnesses set, which need not be one of the machine's
// axes; a translation along the wrong direction moves the tip in the wrong ratio of directions,
// which a rotation about a fitted pivot then imitates). The two candidates of an axis lean in its
// two planes; neighbouring axes' candidates meet at 45 degrees.
bool ExtraTranslation(const ChainModel& base, const EffectHints& hints, int b, int axis, int about,
                      EffectCandidate* c) {
  const Eigen::Vector3d n = Eigen::Vector3d::Unit(axis);
  // The root body too: its translation against the ground along a leaning axis is a foundation
  // mount no axis-aligned mount is (SamePhysicsNames names it so).
  if (DofsOn(base, b).empty()) return false;
  if (HasDof(base, b, DofKind::kTranslation, n)) return false;
  c->kind = EffectKind::kExtraTranslation;
  c->model = base;
  CompliantDof d;
  d.name = UniqueDofName(base, base.bodies[static_cast<size_t>(b)].name + "_t" + kAxisName[axis]);
  d.description = "added by the diagnosis: compliant translation";
  d.kind = DofKind::kTranslation;
  d.axis = n;
  d.body = b;
  d.turn_about = Eigen::Vector3d::Unit(about);
  d.axis_turn = {0.0, -std::numbers::pi / 4, std::numbers::pi / 4, false};
  c->new_parameters.push_back("turn_" + d.name);
  c->extra_parameters += 1;
  c->model.dofs.push_back(d);
  c->location = fmt::format("{} along {} leaning toward {}", base.bodies[static_cast<size_t>(b)].name, kAxisName[axis],
                            kAxisName[3 - axis - about]);
  SetNewDofParameters(&c->model, c->model.num_dofs() - 1, hints, c);
  return true;
}

// Mounts under the root body, outside every DOF of the model: "tx", "ty", "tz" translations and
// "rx", "ry" rotations at the root's joint; "rz" a yaw about the vertical through a point fitted
// across it, from the joint (a machine yaws about the centre of its mounts' stiffness, which need
// not lie under its joint); "rock_x", "rock_y" rockings about a horizontal
// axis near x or y, its heading fitted and its pivot fitted along the joint's level across it (a
// machine rocks about the line through its softest mounts, which need not pass under its joint,
// where the moving part stands on its foundation; rocking about y off the joint is what a
// vertical mount and the joint's own rotation cannot be with separate springs). `mounts` like
// "ty+rx+tz".
using StartSets = std::vector<std::vector<std::pair<std::string, double>>>;

// A rocking mount's pivot and heading, to fit: the pivot along the joint's level across the axis,
// from either edge of the body (under the joint it is mount rx or ry, with a heading), within
// twice the body's half-extent; the heading turned about the vertical by up to 45 degrees (rock_x
// and rock_y between them take every heading of a horizontal axis). The pivot starts at the last
// edge, whose inertia sets the stiffness's starts (under the joint, where the root may turn
// about the same axis, M is singular). Returns the pivot's start sets.
StartSets Rocking(const ChainModel& base, const RigidBody& host, const Eigen::Vector3d& joint, int axis,
                  CompliantDof* d, EffectCandidate* c) {
  const Eigen::Vector3d extent = HalfExtent(host);
  StartSets starts{{}};
  for (int a = 0; a < 3; ++a) {
    if (a == axis || std::abs(base.gravity.direction[a]) >= 0.5) continue;  // along the axis, or up
    const std::string name = FreePivotCoordinate(host, joint, a, joint[a] + extent[a], d, c);
    StartSets grown;
    for (const double at : {joint[a] - extent[a], joint[a] + extent[a]})
      for (auto set : starts) {
        set.emplace_back(name, at);
        grown.push_back(set);
      }
    starts = grown;
  }
  d->turn_about = -base.gravity.direction.normalized();
  d->axis_turn = {0.0, -std::numbers::pi / 4, std::numbers::pi / 4, false};
  c->new_parameters.push_back("turn_" + d->name);
  c->extra_parameters += 1;
  return starts;
}

bool Foundation(const ChainModel& base, const EffectHints& hints, const std::string& mounts, EffectCandidate* c) {
  const int root = RootBody(base);
  if (root < 0) return false;
  c->kind = EffectKind::kFoundation;
  c->model = base;
  c->location = "mounts " + mounts;
  c->mounts = mounts;
  const Eigen::Vector3d joint = JointPoint(base, root);
  std::vector<CompliantDof> added;
  std::vector<StartSets> pivot_sets;  // per mount: a rocking's pivot starts, else none
  std::stringstream ss(mounts);
  std::string m;
  while (std::getline(ss, m, '+')) {
    const bool rocking = m.size() == 6 && m.rfind("rock_", 0) == 0 && (m[5] == 'x' || m[5] == 'y');
    if (!rocking && (m.size() != 2 || (m[0] != 't' && m[0] != 'r') || m[1] < 'x' || m[1] > 'z')) return false;
    const int axis = m.back() - 'x';
    const Eigen::Vector3d n = Eigen::Vector3d::Unit(axis);
    const DofKind kind = m[0] == 't' ? DofKind::kTranslation : DofKind::kRotation;
    if (!rocking && HasDof(base, root, kind, n)) return false;  // a rocking starts off the joint
    CompliantDof d;
    d.name = UniqueDofName(base, "mount_" + m);
    d.description = "added by the diagnosis: foundation mount";
    d.kind = kind;
    d.axis = n;
    d.pivot = joint;
    d.body = root;
    if (kind == DofKind::kRotation && !rocking && std::abs(base.gravity.direction.normalized().dot(n)) >= 0.5)
      for (int a = 0; a < 3; ++a)
        if (a != axis) FreePivotCoordinate(base.bodies[static_cast<size_t>(root)], joint, a, joint[a], &d, c);
    pivot_sets.push_back(rocking ? Rocking(base, base.bodies[static_cast<size_t>(root)], joint, axis, &d, c)
                                 : StartSets{});
    added.push_back(d);
  }
  if (added.empty()) return false;
  // Outermost: listed before the model's own DOFs of the root body.
  c->model.dofs.insert(c->model.dofs.begin(), added.begin(), added.end());
  // The couplings name their DOFs by index: those behind the mounts moved along.
  const int shift = static_cast<int>(added.size());
  for (auto& cp : c->model.couplings) cp.dof_i += shift, cp.dof_j += shift;
  StartSets sets;
  for (size_t i = 0; i < added.size(); ++i) {
    EffectCandidate one;
    SetNewDofParameters(&c->model, static_cast<int>(i), hints, &one, {20.0, 60.0});
    c->new_parameters.insert(c->new_parameters.end(), one.new_parameters.begin(), one.new_parameters.end());
    c->extra_parameters += one.extra_parameters;
    StartSets combined;
    CombineStartSets(sets, one.start_sets, 12, &combined);
    if (!pivot_sets[i].empty()) {
      StartSets placed;
      CombineStartSets(combined, pivot_sets[i], 12, &placed);
      combined = placed;
    }
    sets = combined;
  }
  c->start_sets = sets;
  return true;
}

bool MissingMass(const ChainModel& base, int b, EffectCandidate* c) {
  const RigidBody& host = base.bodies[static_cast<size_t>(b)];
  bool moved = false;
  for (int i = 0; i < base.num_dofs(); ++i) moved = moved || base.Carries(i, b);
  if (!moved) return false;
  c->kind = EffectKind::kMissingMass;
  c->model = base;
  c->location = "on " + host.name;
  RigidBody m;
  m.name = "missing_mass_on_" + host.name;
  m.description = "added by the diagnosis: lumped mass";
  m.parent = b;
  m.mass = 0.05 * host.mass;
  m.cog = host.cog;
  // A compact lump (a 0.4 m cube of the same mass): its own inertia is small against the
  // parallel-axis term, and scales with the fitted mass.
  m.inertia = Eigen::Matrix3d::Identity() * m.mass * 0.4 * 0.4 / 6.0;
  m.mass_spec = {m.mass, 1e-3 * host.mass, 1.0 * host.mass, false};
  // The lump may sit anywhere within 3 m of the machine's points.
  Eigen::Vector3d lo = host.cog, hi = host.cog;
  for (const auto& p : base.points) lo = lo.cwiseMin(p.position), hi = hi.cwiseMax(p.position);
  for (const auto& bb : base.bodies) lo = lo.cwiseMin(bb.cog), hi = hi.cwiseMax(bb.cog);
  for (int a = 0; a < 3; ++a) m.cog_spec[a] = {host.cog[a], lo[a] - 3.0, hi[a] + 3.0, false};
  c->model.bodies.push_back(m);
  const std::string mn = "m_" + m.name;
  c->new_parameters = {mn, "cog_x_" + m.name, "cog_y_" + m.name, "cog_z_" + m.name};
  c->extra_parameters = 4;
  // Its mass from 5 % of its host to 30 % (a factor of two to three apart: a heavy lump started
  // light ends at a light one elsewhere, and the gap is then taken up by another effect; heavier
  // still, a lump is a body the model should carry).
  for (double frac : {0.05, 0.15, 0.3})
    for (double dz : {0.0, 1.5, -1.5})
      c->start_sets.push_back({{mn, frac * host.mass},
                               {"cog_x_" + m.name, host.cog.x()},
                               {"cog_y_" + m.name, host.cog.y()},
                               {"cog_z_" + m.name, host.cog.z() + dz}});
  return true;
}

bool Hysteretic(const ChainModel& base, int dof, EffectCandidate* c) {
  const CompliantDof& d = base.dofs[static_cast<size_t>(dof)];
  if (d.damping_model == DampingModel::kHysteretic || d.damping.fixed || d.stiffness.fixed) return false;
  c->kind = EffectKind::kHystereticDamping;
  c->model = base;
  c->location = "joint " + d.name;
  CompliantDof& h = c->model.dofs[static_cast<size_t>(dof)];
  // The same dissipation per cycle at the DOF's own natural frequency: eta = b w / k.
  const double Mii = MassMatrix(base)(dof, dof);
  const double w = std::sqrt(d.stiffness.start / Mii);
  const double eta = std::clamp(d.damping.start * w / d.stiffness.start, 1e-3, 1.0);
  // Causal (constant Q): a real joint's loss spread over all frequencies makes its storage
  // stiffness rise with frequency (about 10 % per decade at eta = 0.15), which the textbook
  // k (1 + i eta) cannot show. k is meant at the mode that strains the joint most, so that it
  // stays comparable with the viscous joint's k (the family is the same for any reference).
  const Mbk mbk = AssembleMbk(base, ListParameters(base), StartValues(ListParameters(base)));
  const ModalSolution sol = ComputePoles(mbk);
  const int j = MostStrainingMode(mbk, sol, dof);
  h.reference_hz = j >= 0 ? NaturalFrequencyHz(sol.s[j]) : w / (2.0 * std::numbers::pi);
  h.damping_model = DampingModel::kHysteretic;
  // A joint dissipates both ways (a film of oil in it, friction and micro-slip at its contacts):
  // the loss factor joins the viscous b, which stays fitted (the pure hysteretic joint is b at
  // its lower bound). Each starts with half the dissipation at w; the loss then also at 1.5 of
  // the matched one (twice the dissipation).
  h.loss_factor = {0.5 * eta, 1e-4, 2.0, false};
  h.damping.start = std::clamp(0.5 * d.damping.start, d.damping.lower, d.damping.upper);
  c->new_parameters = {"eta_" + d.name};
  c->extra_parameters = 1;
  c->start_sets = {{{"eta_" + d.name, 0.5 * eta}},
                   {{"eta_" + d.name, std::clamp(1.5 * eta, h.loss_factor.lower, h.loss_factor.upper)}}};
  return true;
}

// A tool and holder on two lateral springs at P, along azimuth_deg and 90 degrees from it (in the
// x-y plane). A real tool's two bending modes need not lie along the machine's axes (an asymmetric
// holder, a tool mounted turned): x and y springs alone cannot represent a mode along 25 degrees,
// and the fit then props them up with other effects. Azimuths 0, 30 and 60 degrees put every
// direction within 15 degrees of a spring, and the first spring's heading is fitted from there (up
// to 45 degrees either way): the two springs' stiffnesses and that heading span every lateral
// stiffness of the tool (a symmetric 2 x 2 matrix), a mode along one direction (the other spring
// stiff) at any heading among them, where 15 degrees off puts a quarter of the mode's motion in
// the wrong direction.
bool ToolMode(const ChainModel& base, const EffectHints& hints, double azimuth_deg, EffectCandidate* c) {
  if (base.measurement_point < 0) return false;
  const NamedPoint& P = base.point(base.measurement_point);
  if (P.body < 0) return false;
  const RigidBody& host = base.bodies[static_cast<size_t>(P.body)];
  c->kind = EffectKind::kToolMode;
  c->model = base;
  c->location = "at " + P.name;
  if (azimuth_deg != 0.0)
    c->location += fmt::format(", springs along {:g} and {:g} deg", azimuth_deg, azimuth_deg + 90.0);
  RigidBody tool;
  tool.name = "tool";
  for (int k = 2; base.FindBody(tool.name) >= 0; ++k) tool.name = "tool" + std::to_string(k);
  tool.description = "added by the diagnosis: tool and holder on local springs";
  tool.parent = P.body;
  tool.mass = 0.02 * host.mass;
  tool.cog = P.position;
  tool.inertia = Eigen::Matrix3d::Zero();
  tool.mass_spec = {tool.mass, 1e-3 * host.mass, 0.5 * host.mass, false};
  c->model.bodies.push_back(tool);
  const int tb = c->model.num_bodies() - 1;
  // The tool's springs start together at each hinted frequency (and at 0.7 of the band's top,
  // where a tool mode sits that no measured mode hints at): isotropic (a round tool), and with
  // either spring three times as stiff (a mode along one direction: from isotropic the refit must
  // travel far to stiffen the other).
  std::vector<std::vector<std::pair<std::string, double>>> sets;
  std::string turn;  // the first spring's heading, fitted
  for (int axis = 0; axis < 2; ++axis) {
    CompliantDof d;
    const std::string axis_name = azimuth_deg == 0.0 ? std::string(kAxisName[axis]) : std::string(1, "uv"[axis]);
    d.name = UniqueDofName(c->model, tool.name + "_" + axis_name);
    d.description = "added by the diagnosis: tool mode";
    d.kind = DofKind::kTranslation;
    const double a = (azimuth_deg + 90.0 * axis) * std::numbers::pi / 180.0;
    d.axis = azimuth_deg == 0.0 ? Eigen::Vector3d::Unit(axis) : Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    d.body = tb;
    if (axis == 0) {
      d.turn_about = Eigen::Vector3d::UnitZ();
      d.axis_turn = {0.0, -std::numbers::pi / 4, std::numbers::pi / 4, false};
      turn = "turn_" + d.name;
    }
    c->model.dofs.push_back(d);
    EffectCandidate one;
    SetNewDofParameters(&c->model, c->model.num_dofs() - 1, hints, &one, {0.7 * hints.band_hi_hz});
    c->new_parameters.insert(c->new_parameters.end(), one.new_parameters.begin(), one.new_parameters.end());
    if (axis == 0) {
      sets = one.start_sets;
    } else {  // the same frequencies in the same order: zipped
      for (size_t i = 0; i < sets.size() && i < one.start_sets.size(); ++i)
        sets[i].insert(sets[i].end(), one.start_sets[i].begin(), one.start_sets[i].end());
      sets.resize(std::min(sets.size(), one.start_sets.size()));
    }
  }
  c->new_parameters.push_back("m_" + tool.name);
  c->new_parameters.push_back(turn);
  c->extra_parameters = 6;
  c->start_sets = sets;
  for (const auto& set : sets)
    for (int stiff = 0; stiff < 2; ++stiff) {  // set: k_u, b_u, k_v, b_v; b ~ sqrt(k) keeps zeta
      std::vector<std::pair<std::string, double>> one = set;
      one[static_cast<size_t>(2 * stiff)].second *= 9.0;
      one[static_cast<size_t>(2 * stiff + 1)].second *= 3.0;
      c->start_sets.push_back(one);
    }
  return true;
}

bool SensorMisalignment(const ChainModel& base, EffectCandidate* c) {
  if (base.observation.active && !base.observation.sensor_angle_z.fixed) return false;
  c->kind = EffectKind::kSensorMisalignment;
  c->model = base;
  c->location = "accelerometer at " + (base.measurement_point >= 0 ? base.point(base.measurement_point).name : "P");
  c->model.observation.active = true;
  c->model.observation.sensor_angle_x = {0.0, -0.3, 0.3, false};
  c->model.observation.sensor_angle_y = {0.0, -0.3, 0.3, false};
  c->model.observation.sensor_angle_z = {0.0, -0.3, 0.3, false};
  c->new_parameters = {"sensor_angle_x", "sensor_angle_y", "sensor_angle_z"};
  c->extra_parameters = 3;
  return true;
}

bool WindowBias(const ChainModel& base, const EffectHints& hints, EffectCandidate* c) {
  if (base.observation.active && !base.observation.window_decay.fixed) return false;
  c->kind = EffectKind::kWindowBias;
  c->model = base;
  c->location = "data";
  c->model.observation.active = true;
  const ParameterSpec zero{0.0, 0.0, 0.0, true};
  if (!base.observation.active) {
    c->model.observation.sensor_angle_x = c->model.observation.sensor_angle_y = c->model.observation.sensor_angle_z =
        zero;
  }
  if (hints.header_window_decay > 0) {
    // Known from the measurement's header: not fitted. (The joint dampings absorb a uniform
    // decay-rate shift almost exactly, so the FRFs alone can hardly tell it from damping.)
    const double sigma = hints.header_window_decay;
    c->model.observation.window_decay = {sigma, sigma, sigma, true};
    c->location = fmt::format("header: exponential window tau = {:.4g} s not corrected", 1.0 / sigma);
    c->extra_parameters = 0;
    c->evidence = Evidence::kHeader;
    return true;
  }
  c->model.observation.window_decay = {0.5, 0.0, 30.0, false};
  c->new_parameters = {"window_decay"};
  c->extra_parameters = 1;
  c->start_sets = {{{"window_decay", 0.5}}, {{"window_decay", 3.0}}};
  return true;
}

bool Coupling(const ChainModel& base, int i, int j, EffectCandidate* c) {
  for (const auto& cp : base.couplings)
    if ((cp.dof_i == i && cp.dof_j == j) || (cp.dof_i == j && cp.dof_j == i)) return false;
  c->kind = EffectKind::kJointCoupling;
  c->model = base;
  c->location = base.dofs[static_cast<size_t>(i)].name + "-" + base.dofs[static_cast<size_t>(j)].name;
  c->model.couplings.push_back({i, j, {0.0, -0.9, 0.9, false}});
  const std::string name =
      "kc_" + base.dofs[static_cast<size_t>(i)].name + "_" + base.dofs[static_cast<size_t>(j)].name;
  c->new_parameters = {name};
  c->extra_parameters = 1;
  // Weak and strong, both signs: a strong coupling moves the modes so far that a weak start
  // ends in the wrong valley.
  c->start_sets = {{{name, 0.2}}, {{name, -0.2}}, {{name, 0.5}}, {{name, -0.5}}};
  return true;
}

// Switched on, Kp gets a fitted factor (1 is gravity; a factor far from 1 says the geometric
// stiffness the data show is not gravity's alone); switched off, nothing is added.
bool GravityEffect(const ChainModel& base, EffectCandidate* c) {
  c->kind = EffectKind::kGravityStiffness;
  c->model = base;
  c->model.gravity.include_stiffness = !base.gravity.include_stiffness;
  if (c->model.gravity.include_stiffness) {
    c->location = "Kp included";
    c->model.gravity.stiffness_scale = {1.0, -1e4, 1e4, false};
    c->new_parameters = {"kp_scale"};
    c->extra_parameters = 1;
    c->start_sets = {{{"kp_scale", 1.0}}, {{"kp_scale", 100.0}}, {{"kp_scale", 1000.0}}};
  } else {
    c->location = "Kp left out";
    c->extra_parameters = 0;
  }
  return true;
}

}  // namespace

const char* EffectName(EffectKind kind) {
  switch (kind) {
    case EffectKind::kExtraRotation: return "extra_rotation";
    case EffectKind::kExtraTranslation: return "extra_translation";
    case EffectKind::kFoundation: return "foundation";
    case EffectKind::kGravityStiffness: return "gravity_stiffness";
    case EffectKind::kMissingMass: return "missing_mass";
    case EffectKind::kHystereticDamping: return "hysteretic_damping";
    case EffectKind::kToolMode: return "tool_mode";
    case EffectKind::kSensorMisalignment: return "sensor_misalignment";
    case EffectKind::kJointCoupling: return "joint_coupling";
    case EffectKind::kWindowBias: return "window_bias";
  }
  return "?";
}

bool EffectFromName(const std::string& name, EffectKind* kind) {
  for (EffectKind k : AllEffectKinds())
    if (name == EffectName(k)) {
      *kind = k;
      return true;
    }
  return false;
}

std::vector<EffectKind> AllEffectKinds() {
  return {EffectKind::kExtraRotation,    EffectKind::kExtraTranslation,   EffectKind::kFoundation,
          EffectKind::kGravityStiffness, EffectKind::kMissingMass,        EffectKind::kHystereticDamping,
          EffectKind::kToolMode,         EffectKind::kSensorMisalignment, EffectKind::kJointCoupling,
          EffectKind::kWindowBias};
}

std::vector<EffectCandidate> EnumerateEffects(const ChainModel& model, const EffectHints& hints,
                                              const std::vector<EffectKind>& kinds_in) {
  const std::vector<EffectKind> kinds = kinds_in.empty() ? AllEffectKinds() : kinds_in;
  std::vector<EffectCandidate> out;
  auto want = [&](EffectKind k) { return std::find(kinds.begin(), kinds.end(), k) != kinds.end(); };
  EffectCandidate c;
  for (int b = 0; b < model.num_bodies(); ++b)
    for (int a = 0; a < 3; ++a) {
      if (want(EffectKind::kExtraRotation))
        for (const int side : {0, 1, -1})
          if (ExtraRotation(model, hints, b, a, side, &(c = {}))) out.push_back(c);
      if (want(EffectKind::kExtraTranslation))
        for (int about = 0; about < 3; ++about)
          if (about != a && ExtraTranslation(model, hints, b, a, about, &(c = {}))) out.push_back(c);
    }
  if (want(EffectKind::kFoundation))
    for (const char* m : {"tx", "ty", "tz", "rx", "ry", "rz", "rock_x", "rock_y"})
      if (Foundation(model, hints, m, &(c = {}))) out.push_back(c);
  if (want(EffectKind::kGravityStiffness) && GravityEffect(model, &(c = {}))) out.push_back(c);
  if (want(EffectKind::kMissingMass))
    for (int b = 0; b < model.num_bodies(); ++b)
      if (MissingMass(model, b, &(c = {}))) out.push_back(c);
  if (want(EffectKind::kHystereticDamping))
    for (int i = 0; i < model.num_dofs(); ++i)
      if (Hysteretic(model, i, &(c = {}))) out.push_back(c);
  if (want(EffectKind::kToolMode))
    for (const double azimuth : {0.0, 30.0, 60.0})
      if (ToolMode(model, hints, azimuth, &(c = {}))) out.push_back(c);
  if (want(EffectKind::kSensorMisalignment) && SensorMisalignment(model, &(c = {}))) out.push_back(c);
  if (want(EffectKind::kJointCoupling))
    for (int i = 0; i < model.num_dofs(); ++i)
      for (int j = i + 1; j < model.num_dofs(); ++j)
        if (Coupling(model, i, j, &(c = {}))) out.push_back(c);
  if (want(EffectKind::kWindowBias) && WindowBias(model, hints, &(c = {}))) out.push_back(c);
  return out;
}

std::vector<std::string> SamePhysicsNames(EffectKind kind, const std::string& mounts, const ChainModel& fitted) {
  std::vector<std::string> out;
  if (kind == EffectKind::kExtraTranslation) {  // of the root body: a foundation mount
    const int root = RootBody(fitted);
    for (const CompliantDof& d : fitted.dofs)
      if (d.body == root && d.description == "added by the diagnosis: compliant translation")
        out.push_back(fmt::format("{} (a mount along {})", EffectName(EffectKind::kFoundation), Coordinates(d.axis)));
    return out;
  }
  if (kind != EffectKind::kFoundation) return out;
  auto direction = [](const Eigen::Vector3d& n) {
    for (int a = 0; a < 3; ++a)
      if (std::abs(std::abs(n[a]) - 1.0) < 1e-6) return std::string(kAxisName[a]);
    return Coordinates(n);
  };
  std::stringstream ss(mounts);
  std::string m;
  while (std::getline(ss, m, '+')) {
    const int i = fitted.FindDof("mount_" + m);
    if (i < 0) continue;
    const CompliantDof& d = fitted.dofs[static_cast<size_t>(i)];
    const std::string& body = fitted.bodies[static_cast<size_t>(d.body)].name;
    if (d.kind == DofKind::kRotation)
      out.push_back(fmt::format("{} ({} about {} at {})", EffectName(EffectKind::kExtraRotation), body,
                                direction(d.axis), PlaceName(fitted, d.pivot)));
    else
      out.push_back(
          fmt::format("{} ({} along {})", EffectName(EffectKind::kExtraTranslation), body, direction(d.axis)));
  }
  return out;
}

bool MakeFoundation(const ChainModel& model, const EffectHints& hints, const std::string& mounts,
                    EffectCandidate* out) {
  return Foundation(model, hints, mounts, out);
}

bool MakeEffect(const ChainModel& model, const EffectHints& hints, EffectKind kind, const std::string& location,
                EffectCandidate* out) {
  constexpr std::string_view kMounts = "mounts ";  // the foundation's location: "mounts tz+ry"
  if (kind == EffectKind::kFoundation && location.rfind(kMounts, 0) == 0)
    return Foundation(model, hints, location.substr(kMounts.size()), out);
  for (const auto& c : EnumerateEffects(model, hints, {kind}))
    if (c.location == location) {
      *out = c;
      return true;
    }
  return false;
}

}  // namespace identify
