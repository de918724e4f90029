#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"

#include "identify/common/dense_decompositions.hpp"
#include <cmath>
#include <filesystem>
#include <map>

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
        o.Error("start", "start value " + Num(*s) + " is outside the bounds [" + Num(*lo) + ", " +
                             Num(*hi) + "]");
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

std::optional<ParameterSpec> ReadParameter(JsonObject& parent, const std::string& key, bool required,
                                           bool positive, const char* unit) {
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
  const Eigen::Vector3d e = es.eigenvalues();
  if (e.minCoeff() < -1e-12 * scale) {
    o.Error("", "inertia tensor is not positive definite (principal moments " + Num(e[0]) + ", " +
                    Num(e[1]) + ", " + Num(e[2]) +
                    " kg m^2); expected the tensor about the COG, I_xy = -integral of x y dm");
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

}  // namespace

std::optional<ChainModel> ParseChainModel(const std::string& text, const std::string& file, Diagnostics* d) {
  const int errors_before = d->num_errors();
  auto root_json = ParseJson(text, file, d);
  if (!root_json) return std::nullopt;
  JsonObject root(*root_json, "", file, d);
  if (!root.ok()) return std::nullopt;

  ChainModel m;
  m.source_file = file;
  if (auto f = root.GetString("format", true); f && *f != kModelFormat)
    root.Error("format", "expected \"" + std::string(kModelFormat) + "\", found \"" + *f + "\"");
  m.name = root.GetString("name", true).value_or("");
  m.description = root.GetString("description", false).value_or("");
  root.GetString("frame", false);

  // --- bodies: read all, then order parents first -------------------------------------------
  struct RawBody {
    RigidBody body;
    std::string carried_by;
    bool carrier_read = false;  // false: missing or not a string, already reported
    size_t index;
  };
  std::vector<RawBody> raw;
  if (const json* bodies = root.Get("bodies", true)) {
    if (!bodies->is_array() || bodies->empty()) {
      root.Error("bodies", "expected a non-empty array of bodies");
    } else {
      for (size_t i = 0; i < bodies->size(); ++i) {
        JsonObject o((*bodies)[i], Index("bodies", i), file, d);
        if (!o.ok()) continue;
        RawBody rb;
        rb.index = i;
        rb.body.name = o.GetString("name", true).value_or("");
        rb.body.description = o.GetString("description", false).value_or("");
        const auto carried_by = o.GetString("carried_by", true);
        rb.carried_by = carried_by.value_or("");
        rb.carrier_read = carried_by.has_value();
        // mass: a number, or a parameter to fit ({"start", "lower", "upper"}).
        if (o.Has("mass") && o.Get("mass", true)->is_object()) {
          if (auto spec = ReadParameter(o, "mass", true, true, "in kg")) {
            if (spec->start <= 0.0) o.Error("mass", "expected a mass > 0 kg, found " + Num(spec->start));
            rb.body.mass = spec->start;
            rb.body.mass_spec = *spec;
          }
        } else if (auto mass = o.GetNumber("mass", true, "a mass in kg")) {
          if (*mass <= 0.0) o.Error("mass", "expected a mass > 0 kg, found " + Num(*mass));
          rb.body.mass = *mass;
        }
        // cog: [x, y, z], each a number or a parameter to fit.
        if (const json* c = o.Get("cog", true)) {
          if (!c->is_array() || c->size() != 3) {
            o.Error("cog", "expected three numbers [x, y, z] of the centre of gravity in m");
          } else {
            for (size_t a = 0; a < 3; ++a) {
              const std::string path = o.PathOf("cog") + "[" + std::to_string(a) + "]";
              if ((*c)[a].is_object()) {
                if (auto spec = ReadParameterValue(&(*c)[a], path, file, d, false, "in m")) {
                  rb.body.cog[static_cast<Eigen::Index>(a)] = spec->start;
                  rb.body.cog_spec[a] = *spec;
                }
              } else if (auto x = JsonToFinite((*c)[a], path, file, d, "a coordinate in m")) {
                rb.body.cog[static_cast<Eigen::Index>(a)] = *x;
              }
            }
          }
        }
        if (auto I = ReadInertia(o, d)) rb.body.inertia = *I;
        o.Finish();
        if (rb.body.name.empty()) {
          o.Error("name", "expected a non-empty body name");
          continue;
        }
        if (rb.body.name == "ground") o.Error("name", "'ground' is reserved for the rigid base");
        for (const auto& other : raw)
          if (other.body.name == rb.body.name) o.Error("name", "duplicate body name \"" + rb.body.name + "\"");
        raw.push_back(rb);
      }
    }
  }
  // Resolve carried_by and sort parents first; detect unknown parents and cycles.
  {
    std::map<std::string, size_t> by_name;
    for (size_t i = 0; i < raw.size(); ++i) by_name[raw[i].body.name] = i;
    std::vector<int> parent(raw.size(), -1);
    bool chain_ok = true;
    for (size_t i = 0; i < raw.size(); ++i) {
      const std::string path = Index("bodies", raw[i].index) + ".carried_by";
      if (raw[i].carried_by == "ground") continue;
      if (!raw[i].carrier_read) {  // one error per defect
        chain_ok = false;
        continue;
      }
      auto it = by_name.find(raw[i].carried_by);
      if (it == by_name.end()) {
        d->Error(file, 0, path,
                 "no body named \"" + raw[i].carried_by + "\" carries this body; expected \"ground\" or a body name");
        chain_ok = false;
      } else if (it->second == i) {
        d->Error(file, 0, path, "a body cannot carry itself");
        chain_ok = false;
      } else {
        parent[i] = static_cast<int>(it->second);
      }
    }
    if (chain_ok) {
      for (size_t i = 0; i < raw.size(); ++i) {  // walk up; more steps than bodies means a cycle
        size_t steps = 0;
        std::string trail = raw[i].body.name;
        for (int b = parent[i]; b >= 0; b = parent[static_cast<size_t>(b)]) {
          trail += " -> " + raw[static_cast<size_t>(b)].body.name;
          if (++steps > raw.size()) {
            d->Error(file, 0, Index("bodies", raw[i].index) + ".carried_by",
                     "cycle in the kinematic chain (" + trail.substr(0, 200) +
                         " ...): every chain must end at \"ground\"");
            chain_ok = false;
            break;
          }
        }
        if (!chain_ok) break;
      }
    }
    if (chain_ok) {
      // Stable topological order: keep the file's order where it already has parents first.
      std::vector<int> new_index(raw.size(), -1);
      while (static_cast<int>(m.bodies.size()) < static_cast<int>(raw.size())) {
        for (size_t i = 0; i < raw.size(); ++i) {
          if (new_index[i] >= 0) continue;
          if (parent[i] >= 0 && new_index[static_cast<size_t>(parent[i])] < 0) continue;
          new_index[i] = static_cast<int>(m.bodies.size());
          RigidBody b = raw[i].body;
          b.parent = parent[i] >= 0 ? new_index[static_cast<size_t>(parent[i])] : -1;
          m.bodies.push_back(b);
        }
      }
    }
  }

  // --- points ---------------------------------------------------------------------------------
  if (const json* points = root.Get("points", true)) {
    if (!points->is_array()) {
      root.Error("points", "expected an array of points [{\"name\": \"P\", \"body\": ..., \"position\": [...]}]");
    } else {
      for (size_t i = 0; i < points->size(); ++i) {
        JsonObject o((*points)[i], Index("points", i), file, d);
        if (!o.ok()) continue;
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
        m.points.push_back(p);
      }
    }
  }
  if (auto mp = root.GetString("measurement_point", true)) {
    m.measurement_point = m.FindPoint(*mp);
    if (m.measurement_point < 0)
      root.Error("measurement_point", "no point named \"" + *mp + "\" in 'points'");
  }

  // --- gravity --------------------------------------------------------------------------------
  if (const json* g = root.Get("gravity", true)) {
    JsonObject o(*g, "gravity", file, d);
    if (o.ok()) {
      if (auto x = o.GetNumber("g", true, "g in m/s^2")) {
        if (*x < 0.0) o.Error("g", "expected g >= 0 m/s^2");
        m.gravity.g = *x;
      }
      if (auto dir = o.GetVector3("direction", false, "[x, y, z], the direction gravity acts in")) {
        if (dir->norm() < 1e-12)
          o.Error("direction", "direction has zero length");
        else
          m.gravity.direction = dir->normalized();
      }
      m.gravity.include_stiffness = o.GetBool("include_stiffness", true).value_or(false);
      if (o.Has("stiffness_scale"))
        if (auto sc = ReadParameter(o, "stiffness_scale", false, false, "(factor on Kp)")) m.gravity.stiffness_scale = *sc;
      o.Finish();
    }
  }

  // --- compliant DOFs -------------------------------------------------------------------------
  if (const json* dofs = root.Get("dofs", true)) {
    if (!dofs->is_array() || dofs->empty()) {
      root.Error("dofs", "expected a non-empty array of compliant DOFs");
    } else {
      for (size_t i = 0; i < dofs->size(); ++i) {
        JsonObject o((*dofs)[i], Index("dofs", i), file, d);
        if (!o.ok()) continue;
        CompliantDof dof;
        dof.name = o.GetString("name", true).value_or("");
        dof.description = o.GetString("description", false).value_or("");
        if (auto k = o.GetString("kind", true)) {
          if (*k == "rotation")
            dof.kind = DofKind::kRotation;
          else if (*k == "translation")
            dof.kind = DofKind::kTranslation;
          else
            o.Error("kind", "expected \"rotation\" or \"translation\", found \"" + *k + "\"");
        }
        if (auto a = ReadAxis(o, "axis")) dof.axis = *a;
        if (dof.kind == DofKind::kRotation) {
          if (auto p = ReadPointRef(o, "pivot", m)) dof.pivot = *p;
        } else if (o.Has("pivot")) {
          o.Error("pivot", "a translation has no pivot; remove it or make the DOF a rotation");
        }
        if (auto b = o.GetString("moves", true)) {
          dof.body = m.FindBody(*b);
          if (dof.body < 0 && !m.bodies.empty())
            o.Error("moves", "no body named \"" + *b + "\"; expected the body this DOF moves");
        }
        const bool rot = dof.kind == DofKind::kRotation;
        if (auto k = ReadParameter(o, "stiffness", true, true, rot ? "in N m/rad" : "in N/m")) dof.stiffness = *k;
        std::string model = o.GetString("damping_model", false).value_or("viscous");
        if (model == "viscous") {
          if (auto b = ReadParameter(o, "damping", true, true, rot ? "in N m s/rad" : "in N s/m")) dof.damping = *b;
        } else if (model == "hysteretic") {
          dof.damping_model = DampingModel::kHysteretic;
          if (auto eta = ReadParameter(o, "loss_factor", true, true, "(loss factor, dimensionless)"))
            dof.loss_factor = *eta;
          if (o.Has("reference_frequency_hz")) {
            const auto f = o.GetNumber("reference_frequency_hz", true,
                                       "the frequency [Hz] at which a causal hysteretic joint's storage stiffness is k");
            if (f && !(*f > 0.0 && std::isfinite(*f)))
              o.Error("reference_frequency_hz", "expected a frequency > 0 Hz (omit it for the frequency-independent k (1 + i eta))");
            else if (f)
              dof.reference_hz = *f;
          }
          if (o.Has("damping")) {
            if (auto b = ReadParameter(o, "damping", false, false, rot ? "in N m s/rad" : "in N s/m")) dof.damping = *b;
          } else {
            dof.damping = {0.0, 0.0, 0.0, true};
          }
        } else {
          o.Error("damping_model", "expected \"viscous\" or \"hysteretic\", found \"" + model + "\"");
        }
        o.Finish();
        if (dof.name.empty()) o.Error("name", "expected a non-empty DOF name");
        if (m.FindDof(dof.name) >= 0) o.Error("name", "duplicate DOF name \"" + dof.name + "\"");
        m.dofs.push_back(dof);
      }
    }
  }

  // --- couplings ------------------------------------------------------------------------------
  if (const json* cs = root.Get("couplings", false)) {
    if (!cs->is_array()) root.Error("couplings", "expected an array");
    for (size_t i = 0; cs->is_array() && i < cs->size(); ++i) {
      JsonObject o((*cs)[i], Index("couplings", i), file, d);
      if (!o.ok()) continue;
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
      m.couplings.push_back(c);
    }
  }

  // --- observation (how the test sees the machine) --------------------------------------------
  if (const json* ob = root.Get("observation", false)) {
    JsonObject o(*ob, "observation", file, d);
    if (o.ok()) {
      m.observation.active = true;
      auto zero = ParameterSpec{0, 0, 0, true};
      m.observation.sensor_angle_x = ReadParameter(o, "sensor_angle_x", false, false, "in rad").value_or(zero);
      m.observation.sensor_angle_y = ReadParameter(o, "sensor_angle_y", false, false, "in rad").value_or(zero);
      m.observation.sensor_angle_z = ReadParameter(o, "sensor_angle_z", false, false, "in rad").value_or(zero);
      m.observation.window_decay = ReadParameter(o, "window_decay", false, false, "in 1/s").value_or(zero);
      for (int b = 0; b < 3; ++b)
        for (int c = 0; c < 3; ++c)
          if (b != c)
            m.observation.blow[static_cast<size_t>(b)][static_cast<size_t>(c)] =
                ReadParameter(o, BlowParameterName(b, c), false, false, "in rad").value_or(zero);
      o.Finish();
    }
  }

  // --- fit settings ---------------------------------------------------------------------------
  if (const json* f = root.Get("fit", false)) {
    JsonObject o(*f, "fit", file, d);
    if (o.ok()) {
      if (const json* w = o.Get("weights", false)) {
        JsonObject wo(*w, "fit.weights", file, d);
        auto read = [&](const char* key, double* out) {
          if (auto x = wo.GetNumber(key, false, "a weight >= 0")) {
            if (*x < 0) wo.Error(key, "expected a weight >= 0");
            *out = *x;
          }
        };
        read("frequency", &m.fit.weight_frequency);
        read("damping", &m.fit.weight_damping);
        read("receptance", &m.fit.weight_receptance);
        read("residue", &m.fit.weight_residue);
        wo.Finish();
      }
      if (const json* cw = o.Get("channel_weights", false)) {
        if (!cw->is_object()) o.Error("channel_weights", "expected an object {\"Hxx\": 1, ...}");
        for (auto it = cw->begin(); cw->is_object() && it != cw->end(); ++it) {
          auto x = JsonToFinite(it.value(), "fit.channel_weights." + it.key(), file, d, "a weight >= 0");
          if (x && *x < 0) d->Error(file, 0, "fit.channel_weights." + it.key(), "expected a weight >= 0");
          if (x) m.fit.channel_weights.emplace_back(it.key(), *x);
        }
      }
      if (const json* band = o.Get("band_hz", false)) {
        if (!band->is_array() || band->size() != 2 || !(*band)[0].is_number() || !(*band)[1].is_number()) {
          o.Error("band_hz", "expected [lo, hi] in Hz");
        } else {
          m.fit.band_lo_hz = (*band)[0].get<double>();
          m.fit.band_hi_hz = (*band)[1].get<double>();
          if (!(m.fit.band_lo_hz >= 0) || !(m.fit.band_hi_hz > m.fit.band_lo_hz))
            o.Error("band_hz", "expected 0 <= lo < hi");
        }
      }
      o.Finish();
    }
  }

  // --- a fitted model's covariance ------------------------------------------------------------
  if (const json* fitted = root.Get("fitted", false)) {
    JsonObject o(*fitted, "fitted", file, d);
    if (o.ok()) {
      o.Get("measurement", false);
      o.Get("objective", false);
      o.Get("tool", false);
      o.Get("date", false);
      o.Get("parameters", false);
      if (const json* cov = o.Get("covariance", false)) {
        JsonObject co(*cov, "fitted.covariance", file, d);
        const json* names = co.Get("names", true);
        const json* matrix = co.Get("matrix", true);
        co.Finish();
        if (names && matrix && names->is_array() && matrix->is_array() && matrix->size() == names->size()) {
          const Eigen::Index n = static_cast<Eigen::Index>(names->size());
          m.covariance.resize(n, n);
          for (Eigen::Index r = 0; r < n; ++r) {
            const json& row = (*matrix)[static_cast<size_t>(r)];
            m.covariance_names.push_back((*names)[static_cast<size_t>(r)].is_string()
                                             ? (*names)[static_cast<size_t>(r)].get<std::string>()
                                             : "");
            for (Eigen::Index c = 0; c < n; ++c) {
              const bool ok = row.is_array() && row.size() == names->size() && row[static_cast<size_t>(c)].is_number();
              m.covariance(r, c) = ok ? row[static_cast<size_t>(c)].get<double>() : 0.0;
              if (!ok) {
                co.Error("matrix", "expected a square array of numbers matching 'names'");
                r = n;
                break;
              }
            }
          }
        } else if (names && matrix) {
          co.Error("matrix", "expected a square array of numbers matching 'names'");
        }
      }
      o.Finish();
    }
  }
  root.Finish();

  if (d->num_errors() > errors_before) return std::nullopt;
  if (m.measurement_point >= 0 && m.point(m.measurement_point).body < 0)
    d->Warning(file, 0, "measurement_point", "the measurement point is on the ground: every receptance is zero");
  for (int b = 0; b < m.num_bodies(); ++b) {
    bool moved = false;
    for (int i = 0; i < m.num_dofs(); ++i) moved = moved || m.Carries(i, b);
    if (!moved)
      d->Note(file, 0, "bodies", "body \"" + m.bodies[static_cast<size_t>(b)].name +
                                     "\" is moved by no compliant DOF: it is rigidly fixed to the ground");
  }
  return m;
}

std::optional<ChainModel> LoadChainModel(const std::string& path, Diagnostics* diagnostics) {
  const std::optional<std::string> text = ReadInputFile(path, diagnostics);
  if (!text) return std::nullopt;
  return ParseChainModel(*text, path, diagnostics);
}

ChainModel LoadChainModelOrThrow(const std::string& path) {
  Diagnostics d;
  return ValueOrThrow(LoadChainModel(path, &d), d);
}

json ChainModelToJson(const ChainModel& m) {
  json j;
  j["format"] = kModelFormat;
  j["name"] = m.name;
  if (!m.description.empty()) j["description"] = m.description;
  j["gravity"] = {{"g", m.gravity.g}, {"direction", VecToJson(m.gravity.direction)},
                  {"include_stiffness", m.gravity.include_stiffness}};
  if (!(m.gravity.stiffness_scale.fixed && m.gravity.stiffness_scale.start == 1.0))
    j["gravity"]["stiffness_scale"] = ParameterToJson(m.gravity.stiffness_scale);
  j["measurement_point"] = m.measurement_point >= 0 ? m.point(m.measurement_point).name : "";
  json points = json::array();
  for (const auto& p : m.points) {
    json jp{{"name", p.name}, {"body", p.body >= 0 ? m.bodies[static_cast<size_t>(p.body)].name : "ground"},
            {"position", VecToJson(p.position)}};
    if (!p.description.empty()) jp["description"] = p.description;
    points.push_back(jp);
  }
  j["points"] = points;
  json bodies = json::array();
  for (const auto& b : m.bodies) {
    json jb{{"name", b.name},
            {"carried_by", b.parent >= 0 ? m.bodies[static_cast<size_t>(b.parent)].name : "ground"},
            {"mass", b.mass_spec.fixed ? json(b.mass) : ParameterToJson(b.mass_spec)},
            {"cog", json::array({b.cog_spec[0].fixed ? json(b.cog.x()) : ParameterToJson(b.cog_spec[0]),
                                 b.cog_spec[1].fixed ? json(b.cog.y()) : ParameterToJson(b.cog_spec[1]),
                                 b.cog_spec[2].fixed ? json(b.cog.z()) : ParameterToJson(b.cog_spec[2])})},
            {"inertia", InertiaToJson(b.inertia)}};
    if (!b.description.empty()) jb["description"] = b.description;
    bodies.push_back(jb);
  }
  j["bodies"] = bodies;
  json dofs = json::array();
  for (const auto& dof : m.dofs) {
    json jd{{"name", dof.name}, {"kind", ToString(dof.kind)}, {"axis", VecToJson(dof.axis)},
            {"moves", m.bodies[static_cast<size_t>(dof.body)].name}, {"stiffness", ParameterToJson(dof.stiffness)}};
    if (!dof.description.empty()) jd["description"] = dof.description;
    if (dof.kind == DofKind::kRotation) jd["pivot"] = VecToJson(dof.pivot);
    if (dof.damping_model == DampingModel::kHysteretic) {
      jd["damping_model"] = "hysteretic";
      jd["loss_factor"] = ParameterToJson(dof.loss_factor);
      if (dof.reference_hz > 0) jd["reference_frequency_hz"] = dof.reference_hz;
      if (!(dof.damping.fixed && dof.damping.start == 0.0)) jd["damping"] = ParameterToJson(dof.damping);
    } else {
      jd["damping"] = ParameterToJson(dof.damping);
    }
    dofs.push_back(jd);
  }
  j["dofs"] = dofs;
  if (!m.couplings.empty()) {
    json cs = json::array();
    for (const auto& c : m.couplings)
      cs.push_back({{"dofs", {m.dofs[static_cast<size_t>(c.dof_i)].name, m.dofs[static_cast<size_t>(c.dof_j)].name}},
                    {"coefficient", ParameterToJson(c.coefficient)}});
    j["couplings"] = cs;
  }
  if (m.observation.active) {
    j["observation"] = {{"sensor_angle_x", ParameterToJson(m.observation.sensor_angle_x)},
                        {"sensor_angle_y", ParameterToJson(m.observation.sensor_angle_y)},
                        {"sensor_angle_z", ParameterToJson(m.observation.sensor_angle_z)},
                        {"window_decay", ParameterToJson(m.observation.window_decay)}};
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c) {
        const ParameterSpec& spec = m.observation.blow[static_cast<size_t>(b)][static_cast<size_t>(c)];
        if (b != c && !(spec.fixed && spec.start == 0.0)) j["observation"][BlowParameterName(b, c)] = ParameterToJson(spec);
      }
  }
  json fit;
  fit["weights"] = {{"frequency", m.fit.weight_frequency},
                    {"damping", m.fit.weight_damping},
                    {"receptance", m.fit.weight_receptance},
                    {"residue", m.fit.weight_residue}};
  if (!m.fit.channel_weights.empty()) {
    json cw = json::object();
    for (const auto& [k, v] : m.fit.channel_weights) cw[k] = v;
    fit["channel_weights"] = cw;
  }
  if (m.fit.band_hi_hz > 0) fit["band_hz"] = {m.fit.band_lo_hz, m.fit.band_hi_hz};
  j["fit"] = fit;
  if (!m.covariance_names.empty()) {
    json mat = json::array();
    for (Eigen::Index r = 0; r < m.covariance.rows(); ++r) {
      json row = json::array();
      for (Eigen::Index c = 0; c < m.covariance.cols(); ++c) row.push_back(m.covariance(r, c));
      mat.push_back(row);
    }
    j["fitted"] = {{"covariance", {{"names", m.covariance_names}, {"matrix", mat}}}};
  }
  return j;
}

}  // namespace identify
