#include "identify/modal/mode_shape_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <complex>

#include "identify/model/kinematics.hpp"

namespace identify {
namespace {

/// Two points closer than this share of the drawing's size (and moving alike within it) are one.
constexpr double kSamePointTolerance = 1e-9;

/// The drawing under construction: points merged where they coincide and move alike, each
/// segment once.
class GeometryBuilder {
 public:
  explicit GeometryBuilder(const ChainModel& model) : model_(model) {
    for (const auto& b : model.bodies) Extend(b.cog);
    for (const auto& p : model.points) Extend(p.position);
    for (const auto& d : model.dofs) {
      if (d.kind == DofKind::kRotation) Extend(d.pivot);
    }
    geometry_.size = hi_.allFinite() ? (hi_ - lo_).norm() : 1.0;
    geometry_.up = -model.gravity.direction.normalized();
    geometry_.num_dofs = model.num_dofs();
  }

  /// Adds a point of `body` (-1: ground), or returns the one already drawn at the same place
  /// that moves alike.
  int Add(ChainPoint p) {
    p.map = p.body >= 0 ? LinearDisplacementMap(model_, p.body, p.xyz) : Eigen::MatrixXd::Zero(3, model_.num_dofs());
    const double tol = kSamePointTolerance * std::max(geometry_.size, 1.0);
    for (size_t i = 0; i < geometry_.points.size(); ++i) {
      ChainPoint& q = geometry_.points[i];
      if ((q.xyz - p.xyz).norm() <= tol && (q.map - p.map).norm() <= tol) {
        q.grounded = q.grounded || p.grounded || p.kind == ChainPointKind::kGround;
        q.joints.insert(q.joints.end(), p.joints.begin(), p.joints.end());
        q.measurement = q.measurement || p.measurement;
        return static_cast<int>(i);
      }
    }
    if (p.kind == ChainPointKind::kGround) p.grounded = true;
    geometry_.points.push_back(std::move(p));
    return static_cast<int>(geometry_.points.size() - 1);
  }

  void Segment(int a, int b, int body) {
    if (a == b) return;
    const auto key = std::minmax(a, b);
    for (const auto& s : geometry_.segments) {
      if (std::minmax(s.from, s.to) == key) return;
    }
    geometry_.segments.push_back({a, b, body});
  }

  /// The geometry, each point's joints those other than its own name, each once.
  ChainGeometry Finish() && {
    for (ChainPoint& p : geometry_.points) {
      std::vector<std::string> others;
      for (const auto& j : p.joints) {
        if (j != p.name && std::find(others.begin(), others.end(), j) == others.end()) others.push_back(j);
      }
      p.joints = std::move(others);
    }
    return std::move(geometry_);
  }

 private:
  void Extend(const Eigen::Vector3d& v) {
    lo_ = lo_.cwiseMin(v);
    hi_ = hi_.cwiseMax(v);
  }
  const ChainModel& model_;
  ChainGeometry geometry_;
  Eigen::Vector3d lo_ = Eigen::Vector3d::Constant(INFINITY), hi_ = Eigen::Vector3d::Constant(-INFINITY);
};

/// The points of the drawing by what they stand for (indices into the geometry's points).
struct ChainPointIndices {
  std::vector<int> named;  ///< per named point
  std::vector<int> pivot;  ///< per DOF: its pivot, -1 for a translation
  std::vector<int> cog;    ///< per body
};

// Named points first (their names label the drawing), then the joints, the COGs.
ChainPointIndices AddChainPoints(const ChainModel& model, GeometryBuilder* builder) {
  ChainPointIndices at;
  for (size_t i = 0; i < model.points.size(); ++i) {
    const NamedPoint& p = model.points[i];
    at.named.push_back(builder->Add({.name = p.name,
                                     .kind = ChainPointKind::kPoint,
                                     .body = p.body,
                                     .xyz = p.position,
                                     .label = true,
                                     .measurement = static_cast<int>(i) == model.measurement_point}));
  }
  for (const CompliantDof& d : model.dofs) {
    at.pivot.push_back(d.kind != DofKind::kRotation ? -1
                                                    : builder->Add({.name = d.name,
                                                                    .kind = ChainPointKind::kPivot,
                                                                    .body = d.body,
                                                                    .xyz = d.pivot,
                                                                    .joints = {d.name},
                                                                    .label = true}));
  }
  for (size_t b = 0; b < model.bodies.size(); ++b) {
    at.cog.push_back(builder->Add({.name = "COG " + model.bodies[b].name,
                                   .kind = ChainPointKind::kCog,
                                   .body = static_cast<int>(b),
                                   .xyz = model.bodies[b].cog}));
  }
  return at;
}

// The joint nearest to the ground of each body the ground carries is anchored there.
void AnchorToTheGround(const ChainModel& model, const ChainPointIndices& at, GeometryBuilder* builder) {
  for (size_t b = 0; b < model.bodies.size(); ++b) {
    if (model.bodies[b].parent >= 0) continue;
    for (int i = 0; i < model.num_dofs(); ++i) {
      const CompliantDof& d = model.dofs[static_cast<size_t>(i)];
      if (d.body != static_cast<int>(b) || d.kind != DofKind::kRotation) continue;
      const int g = builder->Add({.name = "ground", .kind = ChainPointKind::kGround, .body = -1, .xyz = d.pivot});
      builder->Segment(g, at.pivot[static_cast<size_t>(i)], static_cast<int>(b));
      break;
    }
  }
}

// Each body's COG to its joints, its named points and the joints of the bodies it carries.
void JoinEachBody(const ChainModel& model, const ChainPointIndices& at, GeometryBuilder* builder) {
  for (size_t b = 0; b < model.bodies.size(); ++b) {
    const int bi = static_cast<int>(b);
    for (int i = 0; i < model.num_dofs(); ++i) {
      const CompliantDof& d = model.dofs[static_cast<size_t>(i)];
      const bool own = d.body == bi;
      const bool child = d.body >= 0 && model.bodies[static_cast<size_t>(d.body)].parent == bi;
      if (!own && !child) continue;
      if (at.pivot[static_cast<size_t>(i)] >= 0) {
        builder->Segment(at.cog[b], at.pivot[static_cast<size_t>(i)], bi);
      } else if (child) {  // a translation: from this body's COG to the carried body's
        builder->Segment(at.cog[b], at.cog[static_cast<size_t>(d.body)], bi);
      }
    }
    for (size_t p = 0; p < model.points.size(); ++p) {
      if (model.points[p].body == bi) builder->Segment(at.cog[b], at.named[p], bi);
    }
  }
}

// map * U of every point, divided by (the largest point displacement) x (the phase of the
// largest component of all), so that the shape's size and phase do not depend on U's scaling.
std::vector<Eigen::Vector3cd> NormalisedDisplacements(const ChainGeometry& geometry, const Eigen::VectorXcd& U) {
  std::vector<Eigen::Vector3cd> u;
  double largest = 0.0;
  for (const auto& p : geometry.points) {
    u.push_back(p.map.cast<std::complex<double>>() * U);
    largest = std::max(largest, u.back().norm());
  }
  double biggest = 0.0;
  std::complex<double> phase = 1.0;
  for (const auto& v : u) {
    for (int a = 0; a < 3; ++a) {
      if (std::abs(v[a]) > biggest) {
        biggest = std::abs(v[a]);
        phase = v[a] / biggest;
      }
    }
  }
  const std::complex<double> norm = largest > 0.0 ? phase * largest : 1.0;
  std::vector<Eigen::Vector3cd> normalised;
  for (const auto& v : u) normalised.push_back(v / norm);
  return normalised;
}

}  // namespace

const char* ToString(ChainPointKind kind) {
  static constexpr const char* kNames[] = {"point", "pivot", "cog", "ground"};  // in the enumerators' order
  return kNames[static_cast<size_t>(kind)];
}

ChainGeometry KinematicChainGeometry(const ChainModel& model) {
  GeometryBuilder builder(model);
  const ChainPointIndices at = AddChainPoints(model, &builder);
  AnchorToTheGround(model, at, &builder);
  JoinEachBody(model, at, &builder);
  return std::move(builder).Finish();
}

std::vector<ModeDeflection> ModeDeflections(const ModalSolution& solution, const ChainGeometry& geometry, int max_modes,
                                            bool include_overdamped) {
  std::vector<ModeDeflection> out;
  if (solution.s.size() == 0 || solution.U.rows() != geometry.num_dofs) return out;
  for (const ModeSummary& row : ModalTable(solution)) {
    if (static_cast<int>(out.size()) >= max_modes) break;
    if (row.overdamped && !include_overdamped) continue;
    out.push_back({row, NormalisedDisplacements(geometry, solution.U.col(row.pole))});
  }
  return out;
}

}  // namespace identify
