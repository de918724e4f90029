#include "identify/export/mbdyn_export.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "identify/export/export_metadata.hpp"
#include "identify/modal/poles.hpp"

namespace identify {
namespace {

constexpr int kGroundNode = 1000, kClampLabel = 1000, kTotalJointBase = 100, kDeformableBase = 200;
// Two DOF axes whose |cos| is within this of 1 or of 0 are parallel or orthogonal; two pivots
// within this (relative) are one.
constexpr double kAxisTolerance = 1e-9;
// An axis whose largest component is within this of 1 is a global axis.
constexpr double kGlobalAxisTolerance = 1e-12;
// A single DOF axis is completed to a frame by crossing it with x, or with y if its |cos| with x
// is at least this.
constexpr double kHelperAxisCos = 0.9;

// The shortest text that reads back exactly, always as a real literal: MBDyn reads a token of
// digits alone as an integer and wraps it to 32 bits without a word (240000000000 reads as
// -518168576), so a value with no decimal point or exponent gets a trailing point.
std::string Num(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eEn") == std::string::npos) s += '.';  // n: nan, inf
  return s;
}
std::string Vec(const Eigen::Vector3d& v) { return Num(v.x()) + ", " + Num(v.y()) + ", " + Num(v.z()); }
std::string Matr(const Eigen::Matrix3d& R) {  // MBDyn matrices are read row by row
  std::string s = "matr";
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) s += ", " + Num(R(r, c));
  return s;
}

// h of MBDyn's eigenanalysis: 2 / |s| at the geometric mean of the oscillating modes' |s|
// (1e-3 s if there are none).
double CayleyParameter(const Mbk& mbk) {
  const ModalSolution sol = ComputePoles(mbk);
  double log_sum = 0.0;
  int count = 0;
  if (sol.ok())
    for (int j : sol.modes)
      if (sol.s[j].imag() > 0) log_sum += std::log(std::abs(sol.s[j])), ++count;
  return count > 0 ? 2.0 / std::exp(log_sum / count) : 1e-3;
}

// The joint of one body: where, in which frame, and which components are free.
struct Connection {
  int body = -1;
  int parent_node = kGroundNode;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();        // columns: the joint axes
  bool free[6] = {false, false, false, false, false, false};  // displacement 1-3, rotation 4-6
  Eigen::Matrix<double, 6, 6> K = Eigen::Matrix<double, 6, 6>::Zero(), C = Eigen::Matrix<double, 6, 6>::Zero();
  std::vector<std::string> notes;
};

// Where each DOF sits in the connections: the connection, the component (displacement 0-2,
// rotation 3-5) and the sign of its axis against the joint frame's.
struct DofPlacement {
  std::vector<int> conn, comp;
  std::vector<double> sign;
};

// The joint frame of a body's DOF axes: the global axes if every axis is one of them, else the
// axes completed to a right-handed orthonormal frame.
Eigen::Matrix3d JointFrame(const std::vector<Eigen::Vector3d>& axes) {
  bool global_axes = true;
  for (const auto& a : axes)
    global_axes = global_axes && std::abs(a.cwiseAbs().maxCoeff() - 1.0) < kGlobalAxisTolerance;
  Eigen::Matrix3d F;
  F.col(0) = axes[0];
  if (axes.size() >= 2) {
    F.col(1) = axes[1];
  } else {
    const Eigen::Vector3d t =
        std::abs(axes[0].x()) < kHelperAxisCos ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    F.col(1) = axes[0].cross(t).normalized();
  }
  F.col(2) = F.col(0).cross(F.col(1));
  if (global_axes) F.setIdentity();
  return F;
}

// The pivot (or the COG without rotations) and the distinct DOF axes of body b's DOFs `dofs`;
// false with an error if the rotations have different pivots or two axes are neither parallel nor
// orthogonal.
bool PivotAndAxes(const ChainModel& model, int b, const std::vector<int>& dofs, Diagnostics* d, Connection* c,
                  std::vector<Eigen::Vector3d>* axes) {
  const std::string& file = model.source_file;
  bool have_pivot = false;
  for (int i : dofs) {
    const CompliantDof& dof = model.dofs[static_cast<size_t>(i)];
    if (dof.kind == DofKind::kRotation) {
      if (have_pivot && (dof.pivot - c->point).norm() > kAxisTolerance * std::max(1.0, c->point.norm())) {
        d->Error(file, 0, "dofs." + dof.name,
                 "MBDyn export: the rotations of body \"" + model.bodies[static_cast<size_t>(b)].name +
                     "\" have different pivots; one MBDyn joint per body needs one pivot");
        return false;
      }
      c->point = dof.pivot;
      have_pivot = true;
    }
    bool found = false;
    for (const auto& a : *axes) found = found || std::abs(std::abs(a.dot(dof.axis)) - 1.0) < kAxisTolerance;
    if (!found) {
      for (const auto& a : *axes)
        if (std::abs(a.dot(dof.axis)) > kAxisTolerance) {
          d->Error(file, 0, "dofs." + dof.name,
                   "MBDyn export: the axis of DOF \"" + dof.name +
                       "\" is neither parallel nor orthogonal to another DOF axis of the same body");
          return false;
        }
      axes->push_back(dof.axis);
    }
  }
  return true;
}

// The connection of body b (which carries the DOFs `dofs`), its DOFs placed as connection index
// `index`; false with an error if one MBDyn joint cannot hold them.
bool ConnectionOf(const ChainModel& model, int b, const std::vector<int>& dofs, int index, Diagnostics* d,
                  Connection* c, DofPlacement* at) {
  c->body = b;
  const int parent = model.bodies[static_cast<size_t>(b)].parent;
  c->parent_node = parent >= 0 ? parent + 1 : kGroundNode;
  c->point = model.bodies[static_cast<size_t>(b)].cog;
  std::vector<Eigen::Vector3d> axes;
  if (!PivotAndAxes(model, b, dofs, d, c, &axes)) return false;
  const Eigen::Matrix3d F = JointFrame(axes);
  c->frame = F;
  for (int i : dofs) {
    const CompliantDof& dof = model.dofs[static_cast<size_t>(i)];
    int col = 0;
    for (int k = 0; k < 3; ++k)
      if (std::abs(std::abs(F.col(k).dot(dof.axis)) - 1.0) < kAxisTolerance) col = k;
    const int comp = (dof.kind == DofKind::kRotation ? 3 : 0) + col;
    if (c->free[comp]) {
      d->Error(model.source_file, 0, "dofs." + dof.name,
               "MBDyn export: DOF \"" + dof.name + "\" repeats the motion of another DOF of the same body");
      return false;
    }
    c->free[comp] = true;
    at->conn[static_cast<size_t>(i)] = index;
    at->comp[static_cast<size_t>(i)] = comp;
    at->sign[static_cast<size_t>(i)] = F.col(col).dot(dof.axis) > 0 ? 1.0 : -1.0;
  }
  return true;
}

// One connection per body that carries DOFs; false with an error if one cannot be written.
bool ConnectionsOf(const ChainModel& model, Diagnostics* d, std::vector<Connection>* conns, DofPlacement* at) {
  const int n = model.num_dofs();
  at->conn.assign(static_cast<size_t>(n), -1);
  at->comp.assign(static_cast<size_t>(n), -1);
  at->sign.assign(static_cast<size_t>(n), 1.0);
  for (int b = 0; b < model.num_bodies(); ++b) {
    std::vector<int> dofs;
    for (int i = 0; i < n; ++i)
      if (model.dofs[static_cast<size_t>(i)].body == b) dofs.push_back(i);
    if (dofs.empty()) continue;
    Connection c;
    if (!ConnectionOf(model, b, dofs, static_cast<int>(conns->size()), d, &c, at)) return false;
    conns->push_back(c);
  }
  return true;
}

// Stiffness and damping: the model's K (without Kp: MBDyn's gravity element makes that) and B,
// hysteretic joints as viscous dampers at their reference frequency (one note each), restricted to
// each connection; false with an error for a coupling across connections, which cannot be written.
bool AssignStiffness(const ChainModel& model, const Mbk& mbk, const StateSpaceModel& ss, const DofPlacement& at,
                     Diagnostics* d, std::vector<Connection>* conns, std::vector<std::string>* hysteresis_notes) {
  const int n = model.num_dofs();
  Eigen::MatrixXd K = mbk.K - (model.gravity.include_stiffness ? mbk.Kp : Eigen::MatrixXd::Zero(n, n));
  Eigen::MatrixXd B = mbk.B;
  for (const auto& L : ss.ladders) {
    const double w = 2 * std::numbers::pi * L.reference_hz;
    B(L.dof, L.dof) += L.loss_factor * L.stiffness / w;
    hysteresis_notes->push_back(fmt::format(
        "DOF {}: hysteretic joint (loss factor {:.6g}) written as the viscous damper b = eta k / w_ref = {:.6g} at "
        "f_ref = {:.6g} Hz",
        model.dofs[static_cast<size_t>(L.dof)].name, L.loss_factor, L.loss_factor * L.stiffness / w, L.reference_hz));
  }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (K(i, j) == 0.0 && B(i, j) == 0.0) continue;
      const int ci = at.conn[static_cast<size_t>(i)], cj = at.conn[static_cast<size_t>(j)];
      if (ci != cj) {
        d->Error(model.source_file, 0, "couplings",
                 "MBDyn export: the coupling between DOFs \"" + model.dofs[static_cast<size_t>(i)].name + "\" and \"" +
                     model.dofs[static_cast<size_t>(j)].name +
                     "\" joins two different joints; MBDyn's deformable joints cannot carry it");
        return false;
      }
      const double s = at.sign[static_cast<size_t>(i)] * at.sign[static_cast<size_t>(j)];
      Connection& c = (*conns)[static_cast<size_t>(ci)];
      c.K(at.comp[static_cast<size_t>(i)], at.comp[static_cast<size_t>(j)]) = s * K(i, j);
      c.C(at.comp[static_cast<size_t>(i)], at.comp[static_cast<size_t>(j)]) = s * B(i, j);
    }
  return true;
}

// The file's head: what it holds, the data, initial-value and control-data blocks.
std::string HeadBlocks(const ChainModel& model, const Mbk& mbk, size_t connections,
                       const std::vector<std::string>& hysteresis_notes, const MbdynOptions& options) {
  std::string o;
  o += "# MBDyn input file (initial-value problem) written by identify export --format mbdyn\n";
  for (const auto& line : ModelMetadataLines(model)) o += "# " + line + "\n";
  o += "# units: SI (m, kg, s, N, rad); global frame = the model's machine frame\n";
  o += "# bodies: one dynamic node per body at its centre of gravity (global orientation), inertia about the COG\n";
  o += "# joints: per compliant connection a total joint (frees the model's DOFs) and a deformable joint\n";
  o += "#   (linear viscoelastic generic, 6x6 in the joint frame: displacement 1-3, rotation 4-6)\n";
  for (const auto& note : hysteresis_notes) o += "# " + note + "\n";
  o += "\nbegin: data;\n  problem: initial value;\nend: data;\n\n";
  o += "begin: initial value;\n  initial time: 0.;\n  final time: 1.6;\n  time step: 1.e-4;\n"
       "  max iterations: 20;\n  tolerance: 1.e-6;\n  method: ms, 0.6;\n";
  // The modes at t = 0 (LAPACK's generalised eigensolver, written to the .m output), to compare
  // with `identify check`; written commented unless asked for.
  o += "  # the modes at t = 0 (eigenvalues and eigenvectors in the .m output file)\n";
  // MBDyn solves the pencil of the Cayley transform z = (1 + h s / 2) / (1 - h s / 2); with its
  // default h = 1 the modes of a machine tool sit at z = -1 and lose their damping's digits (1 %
  // at 62 Hz); h = 2 / |s| at the geometric mean of the modes keeps them near |z| = 1.
  o += std::string(options.eigenanalysis ? "  " : "  # ") + "eigenanalysis: 0., parameter, " +
       Num(CayleyParameter(mbk)) +
       ", output eigenvectors, output geometry, results output precision, 16, "
       "lower frequency limit, 0.1, upper frequency limit, 10000., use lapack;\n";
  o += "end: initial value;\n\n";
  o += "begin: control data;\n";
  o += fmt::format("  structural nodes: {};\n", model.num_bodies() + 1);
  o += fmt::format("  rigid bodies: {};\n", model.num_bodies());
  o += fmt::format("  joints: {};\n", 1 + 2 * connections);
  o += "  forces: 1;\n";
  o += "  output precision: 16;\n";  // displacements at P of 1e-6 m need more than the default 6 digits
  if (model.gravity.include_stiffness) o += "  gravity;\n";
  o += "end: control data;\n\n";
  return o;
}

// The nodes, and the elements' opening: the ground clamp and the bodies.
std::string NodesAndBodies(const ChainModel& model) {
  std::string o = "begin: nodes;\n";
  o += fmt::format("  structural: {}, static, null, eye, null, null;  # ground\n", kGroundNode);
  for (int b = 0; b < model.num_bodies(); ++b) {
    const RigidBody& body = model.bodies[static_cast<size_t>(b)];
    o += fmt::format("  structural: {}, dynamic, {}, eye, null, null;  # {} (at its centre of gravity)\n", b + 1,
                     Vec(body.cog), body.name);
  }
  o += "end: nodes;\n\nbegin: elements;\n";
  o += fmt::format("  joint: {}, clamp, {}, node, node;  # ground\n", kClampLabel, kGroundNode);
  for (int b = 0; b < model.num_bodies(); ++b) {
    const RigidBody& body = model.bodies[static_cast<size_t>(b)];
    const Eigen::Matrix3d& I = body.inertia;
    o += fmt::format("  body: {}, {}, {}, null, sym, {}, {}, {}, {}, {}, {};  # {} [kg, kg m^2 about the COG]\n", b + 1,
                     b + 1, Num(body.mass), Num(I(0, 0)), Num(I(0, 1)), Num(I(0, 2)), Num(I(1, 1)), Num(I(1, 2)),
                     Num(I(2, 2)), body.name);
  }
  return o;
}

// A 6 x 6 matrix as MBDyn reads it, row by row.
std::string Matrix6(const Eigen::Matrix<double, 6, 6>& A) {
  std::string s = "matr,";
  for (int r = 0; r < 6; ++r) {
    s += "\n       ";
    for (int q = 0; q < 6; ++q) s += " " + Num(A(r, q)) + (r == 5 && q == 5 ? "" : ",");
  }
  return s;
}

// The total joint and the deformable joint of connection k.
std::string JointsOf(const ChainModel& model, const std::vector<Connection>& conns, const DofPlacement& at, size_t k) {
  const Connection& c = conns[k];
  const int child = c.body + 1;
  std::string names;
  for (int i = 0; i < model.num_dofs(); ++i)
    if (at.conn[static_cast<size_t>(i)] == static_cast<int>(k))
      names += (names.empty() ? "" : ", ") + model.dofs[static_cast<size_t>(i)].name + " (" +
               ToString(model.dofs[static_cast<size_t>(i)].kind) + ", component " +
               std::to_string(at.comp[static_cast<size_t>(i)] + 1) + ")";
  const std::string where = "position, reference, global, " + Vec(c.point);
  const std::string frame = "reference, global, " + Matr(c.frame);
  auto status = [&](int from) {
    std::string s;
    for (int q = from; q < from + 3; ++q) s += std::string(c.free[q] ? "inactive" : "active") + ", ";
    return s;
  };
  std::string o = fmt::format(
      "  # {} on {}: {}\n", model.bodies[static_cast<size_t>(c.body)].name,
      c.parent_node == kGroundNode ? "ground" : model.bodies[static_cast<size_t>(c.parent_node - 1)].name, names);
  o += fmt::format("  joint: {}, total joint,\n", kTotalJointBase + child);
  for (int node : {c.parent_node, child})
    o += fmt::format("    {},\n      {},\n      position orientation, {},\n      rotation orientation, {},\n", node,
                     where, frame, frame);
  o += "    position constraint, " + status(0) + "null,\n";
  o += "    orientation constraint, " + status(3) + "null;\n";
  o += fmt::format("  joint: {}, deformable joint,\n", kDeformableBase + child);
  for (int node : {c.parent_node, child})
    o += fmt::format("    {},\n      {},\n      orientation, {},\n", node, where, frame);
  o += "    linear viscoelastic generic,\n      " + Matrix6(c.K) + ",\n      " + Matrix6(c.C) + ";\n";
  return o;
}

// The hammer blow at the measurement point, gravity, and the end of the elements.
std::string ForceAndGravity(const ChainModel& model, const Mbk& mbk) {
  const NamedPoint& P = model.point(model.measurement_point);
  const int p_node = P.body >= 0 ? P.body + 1 : kGroundNode;
  // The blow nominally along x with the model's (fitted) tilt of such blows, D_blow's first column.
  const Eigen::Vector3d blow = mbk.D_blow.col(0).normalized();
  const bool tilted = (blow - Eigen::Vector3d::UnitX()).norm() > 0.0;
  std::string o = fmt::format("  # hammer blow at {}: half-sine 3 kN, 2 ms, along x{}\n", P.name,
                              tilted ? " tilted as the model's blows along x (blow_x_y, blow_x_z)" : "");
  o += fmt::format(
      "  force: 1, absolute, {}, position, reference, global, {}, {},\n"
      "    string, \"(Time <= 0.002) * 3000. * sin(pi * Time / 0.002)\";\n",
      p_node, Vec(P.position), Vec(blow));
  if (model.gravity.include_stiffness)
    o += fmt::format("  gravity: uniform, {}, const, {};\n", Vec(model.gravity.direction), Num(model.gravity.g));
  o += "end: elements;\n";
  return o;
}

}  // namespace

std::optional<std::string> FormatMbdyn(const ChainModel& model, const Mbk& mbk, const StateSpaceModel& ss,
                                       Diagnostics* d, const MbdynOptions& options) {
  std::vector<Connection> conns;
  DofPlacement at;
  std::vector<std::string> hysteresis_notes;
  if (!ConnectionsOf(model, d, &conns, &at) || !AssignStiffness(model, mbk, ss, at, d, &conns, &hysteresis_notes))
    return std::nullopt;
  std::string o = HeadBlocks(model, mbk, conns.size(), hysteresis_notes, options) + NodesAndBodies(model);
  for (size_t k = 0; k < conns.size(); ++k) o += JointsOf(model, conns, at, k);
  return o + ForceAndGravity(model, mbk);
}

}  // namespace identify
