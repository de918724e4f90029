#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include "identify/common/dense_decompositions.hpp"

#include <fmt/format.h>

#include "identify/common/atomic_file.hpp"
#include "identify/common/json_reader.hpp"

namespace identify {
namespace {

using nlohmann::json;

std::string Num(double x) { return fmt::format("{:.6g}", x); }

std::string Index(const std::string& path, size_t i) { return path + "[" + std::to_string(i) + "]"; }

// {"start": s, "lower": lo, "upper": hi} | {"value": v} | {"value": v, "fixed": true}
std::optional<ParameterSpec> ReadParameterValue(const json* v, const std::string& path, const std::string& file,
                                                Diagnostics* d, bool positive, const char* unit) {
  ParameterSpec spec;
  if (v->is_number()) {  // a bare number is a fixed value
    auto x = JsonToFinite(*v, path, file, d);
    if (!x) return std::nullopt;
    spec.start = spec.lower = spec.upper = *x;
    spec.fixed = true;
  } else {
    JsonObject o(*v, path, file, d);
    if (!o.ok()) return std::nullopt;
    if (o.Has("value")) {
      auto x = o.GetNumber("value", true, unit);
      auto fixed = o.GetBool("fixed", false);
      if (!x) return std::nullopt;
      if (fixed && !*fixed) {
        o.Error("fixed", "a parameter given by 'value' is fixed; give 'start', 'lower' and 'upper' to fit it");
        return std::nullopt;
      }
      spec.start = spec.lower = spec.upper = *x;
      spec.fixed = true;
    } else {
      auto s = o.GetNumber("start", true, unit);
      auto lo = o.GetNumber("lower", true, unit);
      auto hi = o.GetNumber("upper", true, unit);
      auto fixed = o.GetBool("fixed", false);
      if (!s || !lo || !hi) return std::nullopt;
      if (*lo > *hi) {
        o.Error("lower", "lower bound " + Num(*lo) + " is above upper bound " + Num(*hi));
        return std::nullopt;
      }
      if (*s < *lo || *s > *hi) {
        o.Error("start", "start value " + Num(*s) + " is outside the bounds [" + Num(*lo) + ", " + Num(*hi) + "]");
        return std::nullopt;
      }
      spec = {*s, *lo, *hi, fixed.value_or(false)};
    }
    o.Finish();
  }
  if (positive && (spec.lower <= 0.0 || (spec.fixed && spec.start < 0.0))) {
    if (spec.fixed) {
      if (spec.start < 0.0) {
        d->Error(file, 0, path, std::string("expected a value >= 0 ") + unit + ", found " + Num(spec.start));
        return std::nullopt;
      }
    } else {
      d->Error(file, 0, path + ".lower",
               std::string("expected a lower bound > 0 ") + unit + " (the fit works in log space), found " +
                   Num(spec.lower));
      return std::nullopt;
    }
  }
  return spec;
}

std::optional<ParameterSpec> ReadParameter(JsonObject& parent, const std::string& key, bool required, bool positive,
                                           const char* unit) {
  const json* v = parent.Get(key, required);
  if (!v) return std::nullopt;
  return ReadParameterValue(v, parent.PathOf(key), parent.file(), parent.diagnostics(), positive, unit);
}

json ParameterToJson(const ParameterSpec& p) {
  if (p.fixed) return json{{"value", p.start}};
  return json{{"start", p.start}, {"lower", p.lower}, {"upper", p.upper}};
}

// A point given by name (a named point) or as [x, y, z].
std::optional<Eigen::Vector3d> ReadPointRef(JsonObject& o, const std::string& key, const ChainModel& m) {
  const json* v = o.Get(key, true);
  if (!v) return std::nullopt;
  if (v->is_string()) {
    const int p = m.FindPoint(v->get<std::string>());
    if (p < 0) {
      std::string names;
      for (const auto& pt : m.points) names += " " + pt.name;
      o.Error(key, "no point named " + v->dump() + " in 'points' (known:" + names + ")");
      return std::nullopt;
    }
    return m.point(p).position;
  }
  return o.GetVector3(key, true, "[x, y, z] in m, or the name of a point");
}

std::optional<Eigen::Matrix3d> ReadInertia(JsonObject& body, Diagnostics* d) {
  const json* v = body.Get("inertia", true);
  if (!v) return std::nullopt;
  JsonObject o(*v, body.PathOf("inertia"), body.file(), d);
  if (!o.ok()) return std::nullopt;
  auto xx = o.GetNumber("xx", true, "I_xx in kg m^2"), yy = o.GetNumber("yy", true, "I_yy in kg m^2"),
       zz = o.GetNumber("zz", true, "I_zz in kg m^2");
  auto xy = o.GetNumber("xy", false), xz = o.GetNumber("xz", false), yz = o.GetNumber("yz", false);
  o.Finish();
  if (!xx || !yy || !zz) return std::nullopt;
  Eigen::Matrix3d I;
  I << *xx, xy.value_or(0), xz.value_or(0), xy.value_or(0), *yy, yz.value_or(0), xz.value_or(0), yz.value_or(0), *zz;
  const double scale = std::max(1.0, I.cwiseAbs().maxCoeff());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I);
  const Eigen::Vector3d& e = es.eigenvalues();
  if (e.minCoeff() < -1e-12 * scale) {
    o.Error("", "inertia tensor is not positive definite (principal moments " + Num(e[0]) + ", " + Num(e[1]) + ", " +
                    Num(e[2]) + " kg m^2); expected the tensor about the COG, I_xy = -integral of x y dm");
    return std::nullopt;
  }
  // Principal moments of a real body satisfy the triangle inequality (I1 + I2 >= I3).
  if (e[0] + e[1] < e[2] * (1.0 - 1e-9) - 1e-12 * scale) {
    o.Error("", "principal moments " + Num(e[0]) + ", " + Num(e[1]) + ", " + Num(e[2]) +
                    " kg m^2 violate the triangle inequality I1 + I2 >= I3: no rigid body has this inertia");
    return std::nullopt;
  }
  return I;
}

json InertiaToJson(const Eigen::Matrix3d& I) {
  return json{{"xx", I(0, 0)}, {"yy", I(1, 1)}, {"zz", I(2, 2)}, {"xy", I(0, 1)}, {"xz", I(0, 2)}, {"yz", I(1, 2)}};
}

json VecToJson(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

std::optional<Eigen::Vector3d> ReadAxis(JsonObject& o, const std::string& key) {
  auto a = o.GetVector3(key, true, "[x, y, z], a direction");
  if (!a) return std::nullopt;
  if (a->norm() < 1e-12) {
    o.Error(key, "axis has zero length; expected a direction such as [0, 1, 0]");
    return std::nullopt;
  }
  return a->normalized();
}

// --- identity: format, name, description -----------------------------------------------------
void ReadIdentity(JsonObject& root, ChainModel* m) {
  if (auto f = root.GetString("format", true); f && *f != kModelFormat)
    root.Error("format", "expected \"" + std::string(kModelFormat) + "\", found \"" + *f + "\"");
  m->name = root.GetString("name", true).value_or("");
  m->description = root.GetString("description", false).value_or("");
  root.GetString("frame", false);
}

// --- bodies: read all, then order parents first -----------------------------------------------
// A body as the file gives it: its carrier by name, resolved once every body is read.
struct RawBody {
  RigidBody body;
  std::string carried_by;
  bool carrier_read = false;  // false: missing or not a string, already reported
  size_t index = 0;
};

// mass: a number, or a parameter to fit ({"start", "lower", "upper"}).
void ReadMass(JsonObject& o, RigidBody* body) {
  if (o.Has("mass") && o.Get("mass", true)->is_object()) {
    if (auto spec = ReadParameter(o, "mass", true, true, "in kg")) {
      if (spec->start <= 0.0) o.Error("mass", "expected a mass > 0 kg, found " + Num(spec->start));
      body->mass = spec->start;
      body->mass_spec = *spec;
    }
  } else if (auto mass = o.GetNumber("mass", true, "a mass in kg")) {
    if (*mass <= 0.0) o.Error("mass", "expected a mass > 0 kg, found " + Num(*mass));
    body->mass = *mass;
  }
}

// cog: [x, y, z], each a number or a parameter to fit.
void ReadCog(JsonObject& o, RigidBody* body) {
  const json* c = o.Get("cog", true);
  if (!c) return;
  if (!c->is_array() || c->size() != 3) {
    o.Error("cog", "expected three numbers [x, y, z] of the centre of gravity in m");
    return;
  }
  for (size_t a = 0; a < 3; ++a) {
    const std::string path = o.PathOf("cog") + "[" + std::to_string(a) + "]";
    if ((*c)[a].is_object()) {
      if (auto spec = ReadParameterValue(&(*c)[a], path, o.file(), o.diagnostics(), false, "in m")) {
        body->cog[static_cast<Eigen::Index>(a)] = spec->start;
        body->cog_spec[a] = *spec;
      }
    } else if (auto x = JsonToFinite((*c)[a], path, o.file(), o.diagnostics(), "a coordinate in m")) {
      body->cog[static_cast<Eigen::Index>(a)] = *x;
    }
  }
}

// bodies[i]; nullopt if it is not an object or has no name (reported). `read`: the bodies before it.
std::optional<RawBody> ReadBody(const json& value, size_t i, const std::vector<RawBody>& read, const std::string& file,
                                Diagnostics* d) {
  JsonObject o(value, Index("bodies", i), file, d);
  if (!o.ok()) return std::nullopt;
  RawBody rb;
  rb.index = i;
  rb.body.name = o.GetString("name", true).value_or("");
  rb.body.description = o.GetString("description", false).value_or("");
  const auto carried_by = o.GetString("carried_by", true);
  rb.carried_by = carried_by.value_or("");
  rb.carrier_read = carried_by.has_value();
  ReadMass(o, &rb.body);
  ReadCog(o, &rb.body);
  if (auto I = ReadInertia(o, d)) rb.body.inertia = *I;
  o.Finish();
  if (rb.body.name.empty()) {
    o.Error("name", "expected a non-empty body name");
    return std::nullopt;
  }
  if (rb.body.name == "ground") o.Error("name", "'ground' is reserved for the rigid base");
  for (const auto& other : read)
    if (other.body.name == rb.body.name) o.Error("name", "duplicate body name \"" + rb.body.name + "\"");
  return rb;
}

std::vector<RawBody> ReadRawBodies(JsonObject& root) {
  std::vector<RawBody> raw;
  const json* bodies = root.Get("bodies", true);
  if (!bodies) return raw;
  if (!bodies->is_array() || bodies->empty()) {
    root.Error("bodies", "expected a non-empty array of bodies");
    return raw;
  }
  for (size_t i = 0; i < bodies->size(); ++i)
    if (auto rb = ReadBody((*bodies)[i], i, raw, root.file(), root.diagnostics())) raw.push_back(std::move(*rb));
  return raw;
}

// The carrier of each body (index into `raw`, -1: the ground). False when a carrier is unknown,
// the body itself or was not read (each defect reported once).
bool ResolveCarriers(const std::vector<RawBody>& raw, const std::string& file, Diagnostics* d,
                     std::vector<int>* parent) {
  std::map<std::string, size_t> by_name;
  for (size_t i = 0; i < raw.size(); ++i) by_name[raw[i].body.name] = i;
  parent->assign(raw.size(), -1);
  bool ok = true;
  for (size_t i = 0; i < raw.size(); ++i) {
    const std::string path = Index("bodies", raw[i].index) + ".carried_by";
    if (raw[i].carried_by == "ground") continue;
    if (!raw[i].carrier_read) {  // one error per defect
      ok = false;
      continue;
    }
    auto it = by_name.find(raw[i].carried_by);
    if (it == by_name.end()) {
      d->Error(file, 0, path,
               "no body named \"" + raw[i].carried_by + "\" carries this body; expected \"ground\" or a body name");
      ok = false;
    } else if (it->second == i) {
      d->Error(file, 0, path, "a body cannot carry itself");
      ok = false;
    } else {
      (*parent)[i] = static_cast<int>(it->second);
    }
  }
  return ok;
}

// False (the first cycle reported) unless every body's chain of carriers ends at the ground:
// walking up, more steps than bodies means a cycle.
bool ChainsEndAtGround(const std::vector<RawBody>& raw, const std::vector<int>& parent, const std::string& file,
                       Diagnostics* d) {
  for (size_t i = 0; i < raw.size(); ++i) {
    size_t steps = 0;
    std::string trail = raw[i].body.name;
    for (int b = parent[i]; b >= 0; b = parent[static_cast<size_t>(b)]) {
      trail += " -> " + raw[static_cast<size_t>(b)].body.name;
      if (++steps > raw.size()) {
        d->Error(file, 0, Index("bodies", raw[i].index) + ".carried_by",
                 "cycle in the kinematic chain (" + trail.substr(0, 200) + " ...): every chain must end at \"ground\"");
        return false;
      }
    }
  }
  return true;
}

// Stable topological order: keep the file's order where it already has parents first.
std::vector<RigidBody> ParentsFirst(const std::vector<RawBody>& raw, const std::vector<int>& parent) {
  std::vector<RigidBody> bodies;
  std::vector<int> new_index(raw.size(), -1);
  while (bodies.size() < raw.size()) {
    for (size_t i = 0; i < raw.size(); ++i) {
      if (new_index[i] >= 0) continue;
      if (parent[i] >= 0 && new_index[static_cast<size_t>(parent[i])] < 0) continue;
      new_index[i] = static_cast<int>(bodies.size());
      RigidBody b = raw[i].body;
      b.parent = parent[i] >= 0 ? new_index[static_cast<size_t>(parent[i])] : -1;
      bodies.push_back(b);
    }
  }
  return bodies;
}

// The bodies, parents first, once carried_by names a body or the ground and the chain has no cycle.
void ReadBodies(JsonObject& root, ChainModel* m) {
  const std::vector<RawBody> raw = ReadRawBodies(root);
  std::vector<int> parent;
  if (ResolveCarriers(raw, root.file(), root.diagnostics(), &parent) &&
      ChainsEndAtGround(raw, parent, root.file(), root.diagnostics()))
    m->bodies = ParentsFirst(raw, parent);
}

// --- points -----------------------------------------------------------------------------------
NamedPoint ReadPoint(JsonObject& o, const ChainModel& m) {
  NamedPoint p;
  p.name = o.GetString("name", true).value_or("");
  p.description = o.GetString("description", false).value_or("");
  if (auto b = o.GetString("body", true)) {
    p.body = *b == "ground" ? -1 : m.FindBody(*b);
    if (*b != "ground" && p.body < 0 && !m.bodies.empty())
      o.Error("body", "no body named \"" + *b + "\"; expected \"ground\" or a body name");
  }
  if (auto x = o.GetVector3("position", true, "[x, y, z] in m")) p.position = *x;
  o.Finish();
  if (p.name.empty()) o.Error("name", "expected a non-empty point name");
  if (m.FindPoint(p.name) >= 0) o.Error("name", "duplicate point name \"" + p.name + "\"");
  return p;
}

// The named points, then which of them is the measurement point P.
void ReadPoints(JsonObject& root, ChainModel* m) {
  if (const json* points = root.Get("points", true)) {
    if (!points->is_array()) {
      root.Error("points", "expected an array of points [{\"name\": \"P\", \"body\": ..., \"position\": [...]}]");
    } else {
      for (size_t i = 0; i < points->size(); ++i) {
        JsonObject o((*points)[i], Index("points", i), root.file(), root.diagnostics());
        if (o.ok()) m->points.push_back(ReadPoint(o, *m));
      }
    }
  }
  if (auto mp = root.GetString("measurement_point", true)) {
    m->measurement_point = m->FindPoint(*mp);
    if (m->measurement_point < 0) root.Error("measurement_point", "no point named \"" + *mp + "\" in 'points'");
  }
}

// --- gravity ----------------------------------------------------------------------------------
void ReadGravity(JsonObject& root, Gravity* gravity) {
  const json* g = root.Get("gravity", true);
  if (!g) return;
  JsonObject o(*g, "gravity", root.file(), root.diagnostics());
  if (!o.ok()) return;
  if (auto x = o.GetNumber("g", true, "g in m/s^2")) {
    if (*x < 0.0) o.Error("g", "expected g >= 0 m/s^2");
    gravity->g = *x;
  }
  if (auto dir = o.GetVector3("direction", false, "[x, y, z], the direction gravity acts in")) {
    if (dir->norm() < 1e-12)
      o.Error("direction", "direction has zero length");
    else
      gravity->direction = dir->normalized();
  }
  gravity->include_stiffness = o.GetBool("include_stiffness", true).value_or(false);
  if (o.Has("stiffness_scale"))
    if (auto sc = ReadParameter(o, "stiffness_scale", false, false, "(factor on Kp)")) gravity->stiffness_scale = *sc;
  o.Finish();
}

// --- compliant DOFs ---------------------------------------------------------------------------
// pivot: [x, y, z] with some coordinates parameters to fit (a rocking axis whose place is unknown).
void ReadFittedPivot(JsonObject& o, const json& pv, CompliantDof* dof) {
  for (size_t a = 0; a < 3; ++a) {
    const std::string path = o.PathOf("pivot") + "[" + std::to_string(a) + "]";
    if (pv[a].is_object()) {
      if (auto spec = ReadParameterValue(&pv[a], path, o.file(), o.diagnostics(), false, "in m")) {
        dof->pivot[static_cast<Eigen::Index>(a)] = spec->start;
        dof->pivot_spec[a] = *spec;
      }
    } else if (auto x = JsonToFinite(pv[a], path, o.file(), o.diagnostics(), "a coordinate in m")) {
      dof->pivot[static_cast<Eigen::Index>(a)] = *x;
    }
  }
}

// kind, axis and pivot (a rotation's, given by name or coordinates; a translation has none).
void ReadDofGeometry(JsonObject& o, const ChainModel& m, CompliantDof* dof) {
  if (auto k = o.GetString("kind", true)) {
    if (*k == "rotation")
      dof->kind = DofKind::kRotation;
    else if (*k == "translation")
      dof->kind = DofKind::kTranslation;
    else
      o.Error("kind", "expected \"rotation\" or \"translation\", found \"" + *k + "\"");
  }
  if (auto a = ReadAxis(o, "axis")) dof->axis = *a;
  if (dof->kind == DofKind::kRotation) {
    const json* pv = o.Get("pivot", false);
    if (pv && pv->is_array() && pv->size() == 3 &&
        std::any_of(pv->begin(), pv->end(), [](const json& x) { return x.is_object(); })) {
      ReadFittedPivot(o, *pv, dof);
    } else if (auto p = ReadPointRef(o, "pivot", m)) {
      dof->pivot = *p;
    }
  } else if (o.Has("pivot")) {
    o.Error("pivot", "a translation has no pivot; remove it or make the DOF a rotation");
  }
  // axis_turn: the axis turned from the given direction about axis_turn_about (default z), to fit.
  if (o.Has("axis_turn")) {
    if (auto turn = ReadParameter(o, "axis_turn", false, false, "in rad")) dof->axis_turn = *turn;
    if (o.Has("axis_turn_about"))
      if (auto w = ReadAxis(o, "axis_turn_about")) dof->turn_about = *w;
    if (std::abs(dof->turn_about.dot(dof->axis)) > 1.0 - 1e-9)
      o.Error("axis_turn_about", "is along the axis: turning about it leaves the axis where it is");
    dof->axis = TurnedAxis(*dof, dof->axis_turn.start);
  } else if (o.Has("axis_turn_about")) {
    o.Error("axis_turn_about", "given without axis_turn");
  }
}

// A hysteretic joint: its loss factor, the frequency where k is its storage stiffness (causal
// joints only), and an optional viscous damping beside it (fixed at 0 when absent).
void ReadHystereticDamping(JsonObject& o, CompliantDof* dof) {
  const bool rot = dof->kind == DofKind::kRotation;
  dof->damping_model = DampingModel::kHysteretic;
  if (auto eta = ReadParameter(o, "loss_factor", true, true, "(loss factor, dimensionless)")) dof->loss_factor = *eta;
  if (o.Has("reference_frequency_hz")) {
    const auto f = o.GetNumber("reference_frequency_hz", true,
                               "the frequency [Hz] at which a causal hysteretic joint's storage stiffness is k");
    if (f && !(*f > 0.0 && std::isfinite(*f)))
      o.Error("reference_frequency_hz",
              "expected a frequency > 0 Hz (omit it for the frequency-independent k (1 + i eta))");
    else if (f)
      dof->reference_hz = *f;
  }
  if (o.Has("damping")) {
    if (auto b = ReadParameter(o, "damping", false, false, rot ? "in N m s/rad" : "in N s/m")) dof->damping = *b;
  } else {
    dof->damping = {0.0, 0.0, 0.0, true};
  }
}

// stiffness, then the damping of the joint's damping_model (viscous unless said otherwise).
void ReadDofSpring(JsonObject& o, CompliantDof* dof) {
  const bool rot = dof->kind == DofKind::kRotation;
  if (auto k = ReadParameter(o, "stiffness", true, true, rot ? "in N m/rad" : "in N/m")) dof->stiffness = *k;
  const std::string model = o.GetString("damping_model", false).value_or("viscous");
  if (model == "viscous") {
    if (auto b = ReadParameter(o, "damping", true, true, rot ? "in N m s/rad" : "in N s/m")) dof->damping = *b;
  } else if (model == "hysteretic") {
    ReadHystereticDamping(o, dof);
  } else {
    o.Error("damping_model", "expected \"viscous\" or \"hysteretic\", found \"" + model + "\"");
  }
}

CompliantDof ReadDof(JsonObject& o, const ChainModel& m) {
  CompliantDof dof;
  dof.name = o.GetString("name", true).value_or("");
  dof.description = o.GetString("description", false).value_or("");
  ReadDofGeometry(o, m, &dof);
  if (auto b = o.GetString("moves", true)) {
    dof.body = m.FindBody(*b);
    if (dof.body < 0 && !m.bodies.empty())
      o.Error("moves", "no body named \"" + *b + "\"; expected the body this DOF moves");
  }
  ReadDofSpring(o, &dof);
  o.Finish();
  if (dof.name.empty()) o.Error("name", "expected a non-empty DOF name");
  if (m.FindDof(dof.name) >= 0) o.Error("name", "duplicate DOF name \"" + dof.name + "\"");
  return dof;
}

void ReadDofs(JsonObject& root, ChainModel* m) {
  const json* dofs = root.Get("dofs", true);
  if (!dofs) return;
  if (!dofs->is_array() || dofs->empty()) {
    root.Error("dofs", "expected a non-empty array of compliant DOFs");
    return;
  }
  for (size_t i = 0; i < dofs->size(); ++i) {
    JsonObject o((*dofs)[i], Index("dofs", i), root.file(), root.diagnostics());
    if (o.ok()) m->dofs.push_back(ReadDof(o, *m));
  }
}

// --- couplings --------------------------------------------------------------------------------
StiffnessCoupling ReadCoupling(JsonObject& o, const ChainModel& m) {
  StiffnessCoupling c;
  const json* names = o.Get("dofs", true);
  if (names && names->is_array() && names->size() == 2 && (*names)[0].is_string() && (*names)[1].is_string()) {
    c.dof_i = m.FindDof((*names)[0].get<std::string>());
    c.dof_j = m.FindDof((*names)[1].get<std::string>());
    if (c.dof_i < 0 || c.dof_j < 0 || c.dof_i == c.dof_j)
      o.Error("dofs", "expected the names of two different DOFs of 'dofs'");
  } else if (names) {
    o.Error("dofs", "expected two DOF names, e.g. [\"beta\", \"alpha\"]");
  }
  if (auto p = ReadParameter(o, "coefficient", true, false, "(dimensionless, |c| < 1)")) {
    if (std::max(std::abs(p->lower), std::abs(p->upper)) >= 1.0)
      o.Error("coefficient", "expected |c| < 1 (K_ij = c sqrt(k_i k_j) keeps K positive definite)");
    c.coefficient = *p;
  }
  o.Finish();
  return c;
}

void ReadCouplings(JsonObject& root, ChainModel* m) {
  const json* cs = root.Get("couplings", false);
  if (!cs) return;
  if (!cs->is_array()) root.Error("couplings", "expected an array");
  for (size_t i = 0; cs->is_array() && i < cs->size(); ++i) {
    JsonObject o((*cs)[i], Index("couplings", i), root.file(), root.diagnostics());
    if (o.ok()) m->couplings.push_back(ReadCoupling(o, *m));
  }
}

// --- observation (how the test sees the machine) ----------------------------------------------
void ReadObservation(JsonObject& root, Observation* observation) {
  const json* ob = root.Get("observation", false);
  if (!ob) return;
  JsonObject o(*ob, "observation", root.file(), root.diagnostics());
  if (!o.ok()) return;
  observation->active = true;
  const ParameterSpec zero{0, 0, 0, true};
  observation->sensor_angle_x = ReadParameter(o, "sensor_angle_x", false, false, "in rad").value_or(zero);
  observation->sensor_angle_y = ReadParameter(o, "sensor_angle_y", false, false, "in rad").value_or(zero);
  observation->sensor_angle_z = ReadParameter(o, "sensor_angle_z", false, false, "in rad").value_or(zero);
  observation->window_decay = ReadParameter(o, "window_decay", false, false, "in 1/s").value_or(zero);
  for (int b = 0; b < 3; ++b)
    for (int c = 0; c < 3; ++c)
      if (b != c)
        observation->blow[static_cast<size_t>(b)][static_cast<size_t>(c)] =
            ReadParameter(o, BlowParameterName(b, c), false, false, "in rad").value_or(zero);
  o.Finish();
}

// --- fit settings -----------------------------------------------------------------------------
// fit.weights: a1..a4 of the objective, each >= 0.
void ReadObjectiveWeights(const json& w, const std::string& file, Diagnostics* d, FitSettings* fit) {
  JsonObject wo(w, "fit.weights", file, d);
  auto read = [&](const char* key, double* out) {
    if (auto x = wo.GetNumber(key, false, "a weight >= 0")) {
      if (*x < 0) wo.Error(key, "expected a weight >= 0");
      *out = *x;
    }
  };
  read("frequency", &fit->weight_frequency);
  read("damping", &fit->weight_damping);
  read("receptance", &fit->weight_receptance);
  read("residue", &fit->weight_residue);
  wo.Finish();
}

// fit.channel_weights: {"Hxx": 1, ...}, each >= 0.
void ReadChannelWeights(JsonObject& o, FitSettings* fit) {
  const json* cw = o.Get("channel_weights", false);
  if (!cw) return;
  if (!cw->is_object()) o.Error("channel_weights", "expected an object {\"Hxx\": 1, ...}");
  for (auto it = cw->begin(); cw->is_object() && it != cw->end(); ++it) {
    const std::string path = "fit.channel_weights." + it.key();
    auto x = JsonToFinite(it.value(), path, o.file(), o.diagnostics(), "a weight >= 0");
    if (x && *x < 0) o.diagnostics()->Error(o.file(), 0, path, "expected a weight >= 0");
    if (x) fit->channel_weights.emplace_back(it.key(), *x);
  }
}

// fit.band_hz: [lo, hi] with 0 <= lo < hi.
void ReadBand(JsonObject& o, FitSettings* fit) {
  const json* band = o.Get("band_hz", false);
  if (!band) return;
  if (!band->is_array() || band->size() != 2 || !(*band)[0].is_number() || !(*band)[1].is_number()) {
    o.Error("band_hz", "expected [lo, hi] in Hz");
    return;
  }
  fit->band_lo_hz = (*band)[0].get<double>();
  fit->band_hi_hz = (*band)[1].get<double>();
  if (!(fit->band_lo_hz >= 0) || !(fit->band_hi_hz > fit->band_lo_hz)) o.Error("band_hz", "expected 0 <= lo < hi");
}

void ReadFitSettings(JsonObject& root, FitSettings* fit) {
  const json* f = root.Get("fit", false);
  if (!f) return;
  JsonObject o(*f, "fit", root.file(), root.diagnostics());
  if (!o.ok()) return;
  if (const json* w = o.Get("weights", false)) ReadObjectiveWeights(*w, root.file(), root.diagnostics(), fit);
  ReadChannelWeights(o, fit);
  ReadBand(o, fit);
  o.Finish();
}

// --- a fitted model's covariance --------------------------------------------------------------
// fitted.covariance: {"names": [...], "matrix": [[...], ...]}, square and matching the names.
void ReadCovarianceMatrix(const json& cov, const std::string& file, Diagnostics* d, std::vector<std::string>* names_out,
                          Eigen::MatrixXd* matrix_out) {
  JsonObject co(cov, "fitted.covariance", file, d);
  const json* names = co.Get("names", true);
  const json* matrix = co.Get("matrix", true);
  co.Finish();
  if (!names || !matrix) return;
  if (!names->is_array() || !matrix->is_array() || matrix->size() != names->size()) {
    co.Error("matrix", "expected a square array of numbers matching 'names'");
    return;
  }
  const Eigen::Index n = static_cast<Eigen::Index>(names->size());
  matrix_out->resize(n, n);
  for (Eigen::Index r = 0; r < n; ++r) {
    const json& row = (*matrix)[static_cast<size_t>(r)];
    const json& name = (*names)[static_cast<size_t>(r)];
    names_out->push_back(name.is_string() ? name.get<std::string>() : "");
    for (Eigen::Index c = 0; c < n; ++c) {
      const bool ok = row.is_array() && row.size() == names->size() && row[static_cast<size_t>(c)].is_number();
      (*matrix_out)(r, c) = ok ? row[static_cast<size_t>(c)].get<double>() : 0.0;
      if (!ok) {
        co.Error("matrix", "expected a square array of numbers matching 'names'");
        return;
      }
    }
  }
}

// The "fitted" block the fit writes: only its covariance is read back (the rest is for people).
void ReadFitted(JsonObject& root, FittedCovariance* covariance) {
  const json* fitted = root.Get("fitted", false);
  if (!fitted) return;
  JsonObject o(*fitted, "fitted", root.file(), root.diagnostics());
  if (!o.ok()) return;
  for (const char* record : {"measurement", "objective", "tool", "date", "parameters"}) o.Get(record, false);
  if (const json* cov = o.Get("covariance", false))
    ReadCovarianceMatrix(*cov, root.file(), root.diagnostics(), &covariance->names, &covariance->matrix);
  o.Finish();
}

// --- what a valid model tells the user --------------------------------------------------------
// A measurement point on the ground, and bodies no compliant DOF moves.
void NoteWhatNoDofMoves(const ChainModel& m, const std::string& file, Diagnostics* d) {
  if (m.measurement_point >= 0 && m.point(m.measurement_point).body < 0)
    d->Warning(file, 0, "measurement_point", "the measurement point is on the ground: every receptance is zero");
  for (int b = 0; b < m.num_bodies(); ++b) {
    bool moved = false;
    for (int i = 0; i < m.num_dofs(); ++i) moved = moved || m.Carries(i, b);
    if (!moved)
      d->Note(file, 0, "bodies",
              "body \"" + m.bodies[static_cast<size_t>(b)].name +
                  "\" is moved by no compliant DOF: it is rigidly fixed to the ground");
  }
}

}  // namespace

std::optional<ChainModel> ParseChainModel(const std::string& text, const std::string& file, Diagnostics* d,
                                          FitRecord* record) {
  const int errors_before = d->num_errors();
  auto root_json = ParseJson(text, file, d);
  if (!root_json) return std::nullopt;
  JsonObject root(*root_json, "", file, d);
  if (!root.ok()) return std::nullopt;

  ChainModel m;
  m.source_file = file;
  FitRecord read;
  // In this order: a section refers to names the sections before it define.
  ReadIdentity(root, &m);
  ReadBodies(root, &m);
  ReadPoints(root, &m);
  ReadGravity(root, &m.gravity);
  ReadDofs(root, &m);
  ReadCouplings(root, &m);
  ReadObservation(root, &m.observation);
  ReadFitSettings(root, &read.settings);
  ReadFitted(root, &read.covariance);
  root.Finish();

  if (d->num_errors() > errors_before) return std::nullopt;
  NoteWhatNoDofMoves(m, file, d);
  if (record) *record = std::move(read);
  return m;
}

std::optional<ChainModel> LoadChainModel(const std::string& path, Diagnostics* diagnostics, FitRecord* record) {
  const std::optional<std::string> text = ReadInputFile(path, diagnostics);
  if (!text) return std::nullopt;
  return ParseChainModel(*text, path, diagnostics, record);
}

ChainModel LoadChainModelOrThrow(const std::string& path, FitRecord* record) {
  Diagnostics d;
  return ValueOrThrow(LoadChainModel(path, &d, record), d);
}

namespace {

json GravityToJson(const Gravity& g) {
  json j{{"g", g.g}, {"direction", VecToJson(g.direction)}, {"include_stiffness", g.include_stiffness}};
  if (!(g.stiffness_scale.fixed && g.stiffness_scale.start == 1.0))
    j["stiffness_scale"] = ParameterToJson(g.stiffness_scale);
  return j;
}

json PointsToJson(const ChainModel& m) {
  json points = json::array();
  for (const auto& p : m.points) {
    json jp{{"name", p.name},
            {"body", p.body >= 0 ? m.bodies[static_cast<size_t>(p.body)].name : "ground"},
            {"position", VecToJson(p.position)}};
    if (!p.description.empty()) jp["description"] = p.description;
    points.push_back(jp);
  }
  return points;
}

// A fixed mass or coordinate as a number, a fitted one as its parameter.
json ValueOrParameter(double value, const ParameterSpec& spec) {
  return spec.fixed ? json(value) : ParameterToJson(spec);
}

json BodiesToJson(const ChainModel& m) {
  json bodies = json::array();
  for (const auto& b : m.bodies) {
    json jb{{"name", b.name},
            {"carried_by", b.parent >= 0 ? m.bodies[static_cast<size_t>(b.parent)].name : "ground"},
            {"mass", ValueOrParameter(b.mass, b.mass_spec)},
            {"cog", json::array({ValueOrParameter(b.cog.x(), b.cog_spec[0]), ValueOrParameter(b.cog.y(), b.cog_spec[1]),
                                 ValueOrParameter(b.cog.z(), b.cog_spec[2])})},
            {"inertia", InertiaToJson(b.inertia)}};
    if (!b.description.empty()) jb["description"] = b.description;
    bodies.push_back(jb);
  }
  return bodies;
}

json DofToJson(const ChainModel& m, const CompliantDof& dof) {
  json jd{{"name", dof.name},
          {"kind", ToString(dof.kind)},
          {"axis", VecToJson(dof.axis_turn.start == 0.0 ? dof.axis : TurnedAxis(dof, -dof.axis_turn.start))},
          {"moves", m.bodies[static_cast<size_t>(dof.body)].name},
          {"stiffness", ParameterToJson(dof.stiffness)}};
  if (!dof.description.empty()) jd["description"] = dof.description;
  if (!(dof.axis_turn.fixed && dof.axis_turn.start == 0.0)) {
    jd["axis_turn"] = ParameterToJson(dof.axis_turn);
    jd["axis_turn_about"] = VecToJson(dof.turn_about);
  }
  if (dof.kind == DofKind::kRotation)
    jd["pivot"] = dof.pivot_spec[0].fixed && dof.pivot_spec[1].fixed && dof.pivot_spec[2].fixed
                      ? VecToJson(dof.pivot)
                      : json::array({ValueOrParameter(dof.pivot.x(), dof.pivot_spec[0]),
                                     ValueOrParameter(dof.pivot.y(), dof.pivot_spec[1]),
                                     ValueOrParameter(dof.pivot.z(), dof.pivot_spec[2])});
  if (dof.damping_model == DampingModel::kHysteretic) {
    jd["damping_model"] = "hysteretic";
    jd["loss_factor"] = ParameterToJson(dof.loss_factor);
    if (dof.reference_hz > 0) jd["reference_frequency_hz"] = dof.reference_hz;
    if (!(dof.damping.fixed && dof.damping.start == 0.0)) jd["damping"] = ParameterToJson(dof.damping);
  } else {
    jd["damping"] = ParameterToJson(dof.damping);
  }
  return jd;
}

json CouplingsToJson(const ChainModel& m) {
  json cs = json::array();
  for (const auto& c : m.couplings)
    cs.push_back({{"dofs", {m.dofs[static_cast<size_t>(c.dof_i)].name, m.dofs[static_cast<size_t>(c.dof_j)].name}},
                  {"coefficient", ParameterToJson(c.coefficient)}});
  return cs;
}

// The sensor angles and the window decay always; a blow tilt only when it is fitted or not 0.
json ObservationToJson(const Observation& o) {
  json j{{"sensor_angle_x", ParameterToJson(o.sensor_angle_x)},
         {"sensor_angle_y", ParameterToJson(o.sensor_angle_y)},
         {"sensor_angle_z", ParameterToJson(o.sensor_angle_z)},
         {"window_decay", ParameterToJson(o.window_decay)}};
  for (int b = 0; b < 3; ++b)
    for (int c = 0; c < 3; ++c) {
      const ParameterSpec& spec = o.blow[static_cast<size_t>(b)][static_cast<size_t>(c)];
      if (b != c && !(spec.fixed && spec.start == 0.0)) j[BlowParameterName(b, c)] = ParameterToJson(spec);
    }
  return j;
}

json FitSettingsToJson(const FitSettings& settings) {
  json fit;
  fit["weights"] = {{"frequency", settings.weight_frequency},
                    {"damping", settings.weight_damping},
                    {"receptance", settings.weight_receptance},
                    {"residue", settings.weight_residue}};
  if (!settings.channel_weights.empty()) {
    json cw = json::object();
    for (const auto& [k, v] : settings.channel_weights) cw[k] = v;
    fit["channel_weights"] = cw;
  }
  if (settings.band_hi_hz > 0) fit["band_hz"] = {settings.band_lo_hz, settings.band_hi_hz};
  return fit;
}

json CovarianceToJson(const FittedCovariance& covariance) {
  json mat = json::array();
  for (Eigen::Index r = 0; r < covariance.matrix.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < covariance.matrix.cols(); ++c) row.push_back(covariance.matrix(r, c));
    mat.push_back(row);
  }
  return {{"names", covariance.names}, {"matrix", mat}};
}

}  // namespace

json ChainModelToJson(const ChainModel& m, const FitRecord& record) {
  json j;
  j["format"] = kModelFormat;
  j["name"] = m.name;
  if (!m.description.empty()) j["description"] = m.description;
  j["gravity"] = GravityToJson(m.gravity);
  j["measurement_point"] = m.measurement_point >= 0 ? m.point(m.measurement_point).name : "";
  j["points"] = PointsToJson(m);
  j["bodies"] = BodiesToJson(m);
  json dofs = json::array();
  for (const auto& dof : m.dofs) dofs.push_back(DofToJson(m, dof));
  j["dofs"] = dofs;
  if (!m.couplings.empty()) j["couplings"] = CouplingsToJson(m);
  if (m.observation.active) j["observation"] = ObservationToJson(m.observation);
  j["fit"] = FitSettingsToJson(record.settings);
  if (!record.covariance.empty()) j["fitted"] = {{"covariance", CovarianceToJson(record.covariance)}};
  return j;
}

}  // namespace identify
