// The kinematic chain as a line drawing, and how far each of its points moves in each mode: the
// plain geometry (machine frame, metres) that the report's 3D mode shapes draw
// (report/html_report.hpp, section "mode_shapes"). Nothing here is about drawing it: colours,
// labels and the drawn scale are the report's.
//
// The drawing: each body's COG, the pivot of each rotation, the named points and, for each body
// carried by the ground, the ground under its outermost rotation; lines along the chain from the
// ground through each body (a body's COG to its joints, its named points and the joints of the
// bodies it carries). Points that coincide and move alike (a named point at a pivot) are one.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "identify/modal/poles.hpp"
#include "identify/model/chain_model.hpp"

namespace identify {

/// What a point of the drawing stands for.
enum class ChainPointKind {
  kPoint,   ///< a named point of the model
  kPivot,   ///< the pivot of a rotation
  kCog,     ///< a body's centre of gravity
  kGround,  ///< the ground, where a body carried by it is anchored
};
const char* ToString(ChainPointKind kind);  ///< "point" | "pivot" | "cog" | "ground"

struct ChainPoint {
  std::string name;  ///< the named point's or joint's name, "COG <body>" or "ground"
  ChainPointKind kind = ChainPointKind::kPoint;
  int body = -1;                                  ///< the body it is fixed to; -1: the ground
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  ///< unstrained position [m]
  /// Its displacement per unit DOF, 3 x n [m/rad or m/m]: LinearDisplacementMap of its body at
  /// xyz (zero on the ground).
  Eigen::MatrixXd map;
  std::vector<std::string> joints;  ///< the joints pivoting here other than `name`, each once, in the model's order
  bool label = false;               ///< a named point or a joint (the drawing names it)
  bool measurement = false;         ///< the measurement point P is here
  bool grounded = false;            ///< the ground is here: the point does not move
};

/// A line of the drawing between points[from] and points[to], part of body `body`.
struct ChainSegment {
  int from = 0, to = 0, body = -1;
};

struct ChainGeometry {
  std::vector<ChainPoint> points;      ///< named points first, then the pivots, the COGs, the ground
  std::vector<ChainSegment> segments;  ///< each pair of points joined once
  double size = 1.0;  ///< diagonal of the box around the COGs, named points and pivots [m]; 1 if there are none
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  ///< against gravity, unit
  int num_dofs = 0;                               ///< the model's DOFs: the columns of each point's map
};

/// The drawing of the chain (see the top of this file).
ChainGeometry KinematicChainGeometry(const ChainModel& model);

/// One mode's displacement of every point of a ChainGeometry.
struct ModeDeflection {
  ModeSummary mode;  ///< its row of ModalTable
  /// Per point of the geometry: map * U_j, normalised so that the largest point displacement is 1
  /// and the largest component of all is real and positive.
  std::vector<Eigen::Vector3cd> displacement;
};

/// The deflected shapes of the first `max_modes` modes of ModalTable(solution) (oscillatory
/// modes first, by frequency; the overdamped ones only if include_overdamped). None when the
/// solution has no poles or its mode shapes have another number of DOFs than the geometry.
/// Precondition: `geometry` is KinematicChainGeometry of the model `solution` was computed for.
std::vector<ModeDeflection> ModeDeflections(const ModalSolution& solution, const ChainGeometry& geometry, int max_modes,
                                            bool include_overdamped);

}  // namespace identify
