// The withheld effects as edits of the model's JSON (model_edits.hpp). Sizes are log-uniform over
// two decades; a new joint's stiffness is set by its joint-alone frequency f_j from the inertia it
// moves (k = J (2 pi f_j)^2), the size being r = (f_g / f_j)^2, f_g = 68.35 Hz the start values'
// mean frequency (models/README.md): r is the added compliance over that of the moved parts at f_g.
#include "blind/model_edits.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <cmath>
#include <set>
#include <stdexcept>

namespace identify::blind {
namespace {

using Eigen::Vector3d;
using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;
constexpr double kMeanFrequencyHz = 68.35;   ///< f_g of models/README.md
constexpr double kMeanDampingRatio = 0.054;  ///< zeta_m of models/README.md
constexpr double kMaxObliqueDeg = 30.0;
constexpr double kForceWindowOpenS = 0.010;   ///< `identify simulate`'s default: 10 ms before the trigger
constexpr double kForceWindowTaperS = 0.004;  ///< and its taper beyond each edge

double Uniform(std::mt19937_64* rng, double lo, double hi) { return std::uniform_real_distribution<>(lo, hi)(*rng); }
double LogUniform(std::mt19937_64* rng, double lo, double hi) {
  return std::exp(Uniform(rng, std::log(lo), std::log(hi)));
}
int Pick(std::mt19937_64* rng, size_t n) {
  return std::uniform_int_distribution<int>(0, static_cast<int>(n) - 1)(*rng);
}

Vector3d ToVec(const json& a) { return {a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>()}; }
json ToJson(const Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

const json& Body(const json& model, const std::string& name) {
  for (const auto& b : model.at("bodies"))
    if (b.at("name") == name) return b;
  throw std::invalid_argument("no body " + name);
}

Vector3d PointPosition(const json& model, const std::string& name) {
  for (const auto& p : model.at("points"))
    if (p.at("name") == name) return ToVec(p.at("position"));
  throw std::invalid_argument("no point " + name);
}

Vector3d MeasurementPoint(const json& model) {
  return PointPosition(model, model.at("measurement_point").get<std::string>());
}

/// The bodies a DOF on `body` moves: it and everything it carries, transitively.
std::vector<std::string> Carried(const json& model, const std::string& body) {
  std::vector<std::string> out = {body};
  for (size_t i = 0; i < out.size(); ++i)
    for (const auto& b : model.at("bodies"))
      if (b.at("carried_by") == out[i]) out.push_back(b.at("name").get<std::string>());
  return out;
}

/// The bodies moved by some DOF (the ones a new joint or mass may sit on).
std::vector<std::string> MovingBodies(const json& model) {
  std::set<std::string> moved;
  for (const auto& d : model.at("dofs"))
    for (const auto& b : Carried(model, d.at("moves").get<std::string>())) moved.insert(b);
  std::vector<std::string> out;
  for (const auto& b : model.at("bodies"))
    if (moved.count(b.at("name").get<std::string>())) out.push_back(b.at("name").get<std::string>());
  return out;
}

Eigen::Matrix3d Inertia(const json& body) {
  if (!body.contains("inertia")) return Eigen::Matrix3d::Zero();
  const json& I = body.at("inertia");
  auto v = [&](const char* k) { return I.value(k, 0.0); };
  Eigen::Matrix3d m;
  m << v("xx"), v("xy"), v("xz"), v("xy"), v("yy"), v("yz"), v("xz"), v("yz"), v("zz");
  return m;
}

/// The inertia a rotation about n through c (or, pivotless, the mass a translation) moves.
double MovedInertia(const json& model, const std::string& body, const Vector3d& n, const Vector3d* c) {
  double j = 0;
  for (const auto& name : Carried(model, body)) {
    const json& b = Body(model, name);
    const double m = b.at("mass").get<double>();
    if (!c) {
      j += m;
      continue;
    }
    j += m * n.cross(ToVec(b.at("cog")) - *c).squaredNorm() + n.dot(Inertia(b) * n);
  }
  return j;
}

/// A point drawn in the body's extent: the uniform box of its mass and inertia about its COG
/// (side_x^2 = 6 (I_yy + I_zz - I_xx) / m, ...), at least 0.1 m a side.
Vector3d PointInBody(const json& body, std::mt19937_64* rng) {
  const Eigen::Matrix3d I = Inertia(body);
  const double m = body.at("mass").get<double>(), tr = I.trace();
  Vector3d p = ToVec(body.at("cog"));
  for (int a = 0; a < 3; ++a) {
    const double side = std::sqrt(std::max(6.0 * (tr - 2.0 * I(a, a)) / m, 0.01));
    p[a] += Uniform(rng, -0.5 * side, 0.5 * side);
  }
  return p;
}

/// A principal axis tilted by up to 30 degrees in a random direction.
Vector3d ObliqueAxis(std::mt19937_64* rng, int principal = -1) {
  const int a = principal >= 0 ? principal : Pick(rng, 3);
  const Vector3d e = Vector3d::Unit(a), u = Vector3d::Unit((a + 1) % 3), v = Vector3d::Unit((a + 2) % 3);
  const double tilt = Uniform(rng, 0, kMaxObliqueDeg) * kPi / 180, phi = Uniform(rng, 0, 2 * kPi);
  return (std::cos(tilt) * e + std::sin(tilt) * (std::cos(phi) * u + std::sin(phi) * v)).normalized();
}

json Fitted(double start) { return {{"start", start}, {"lower", start / 100}, {"upper", start * 100}}; }

std::string NewDofName(const json& model) {
  for (int i = 1;; ++i) {
    const std::string name = fmt::format("w{}", i);
    bool used = false;
    for (const auto& d : model.at("dofs")) used = used || d.at("name") == name;
    if (!used) return name;
  }
}

/// A compliant joint of the size r (see the file comment) on `body`; pivot null for a translation.
json CompliantJoint(json* model, const std::string& body, const Vector3d& axis, const Vector3d* pivot, double r,
                    std::mt19937_64* rng, bool first) {
  const double inertia = MovedInertia(*model, body, axis, pivot);
  const double fj = kMeanFrequencyHz / std::sqrt(r), w = 2 * kPi * fj;
  const double k = inertia * w * w;
  const double zeta = kMeanDampingRatio * std::pow(10.0, Uniform(rng, -0.3, 0.3));
  const double b = 2 * zeta * std::sqrt(k * inertia);
  json d = {{"name", NewDofName(*model)},
            {"description", "withheld joint"},
            {"kind", pivot ? "rotation" : "translation"},
            {"axis", ToJson(axis)},
            {"moves", body},
            {"stiffness", Fitted(k)},
            {"damping", Fitted(b)}};
  if (pivot) d["pivot"] = ToJson(*pivot);
  json& dofs = (*model)["dofs"];
  dofs.insert(first ? dofs.begin() : dofs.end(), d);
  return {{"body", body},
          {"axis", ToJson(axis)},
          {"size_r", r},
          {"joint_hz", fj},
          {"k", k},
          {"b", b},
          {"dof", d.at("name")},
          {"pivot", pivot ? ToJson(*pivot) : json()}};
}

json ExtraRotation(json* model, std::mt19937_64* rng) {
  const auto bodies = MovingBodies(*model);
  const std::string& body = bodies[static_cast<size_t>(Pick(rng, bodies.size()))];
  const Vector3d pivot = PointInBody(Body(*model, body), rng), axis = ObliqueAxis(rng);
  json t = CompliantJoint(model, body, axis, &pivot, LogUniform(rng, 0.003, 0.3), rng, false);
  t["lever_m"] = axis.cross(MeasurementPoint(*model) - pivot).norm();
  return t;
}

json ExtraTranslation(json* model, std::mt19937_64* rng) {
  const auto bodies = MovingBodies(*model);
  const std::string& body = bodies[static_cast<size_t>(Pick(rng, bodies.size()))];
  return CompliantJoint(model, body, ObliqueAxis(rng), nullptr, LogUniform(rng, 0.003, 0.3), rng, false);
}

/// Foundation mounts: the root body rocks about a horizontal (oblique) axis through a mount at the
/// foot of its extent, not at its own joint's pivot; listed first (outside every other DOF).
json Foundation(json* model, std::mt19937_64* rng) {
  std::string root;
  for (const auto& b : model->at("bodies"))
    if (b.at("carried_by") == "ground" && root.empty()) root = b.at("name").get<std::string>();
  Vector3d pivot;
  do {
    pivot = PointInBody(Body(*model, root), rng);
    pivot.z() = 0.0;  // guideway level
  } while (pivot.head<2>().norm() < 0.5);
  Vector3d axis = ObliqueAxis(rng, Pick(rng, 2));
  axis.z() = 0.0;
  axis.normalize();
  // Two decades a hundred times softer than a joint's: the whole moving part rocks on its mounts
  // (with r = 0.003..0.3 as the other joints, the 57 t it moves would hardly show at P).
  return CompliantJoint(model, root, axis, &pivot, LogUniform(rng, 0.03, 3.0), rng, true);
}

json MissingMass(json* model, std::mt19937_64* rng) {
  const auto bodies = MovingBodies(*model);
  const std::string& body = bodies[static_cast<size_t>(Pick(rng, bodies.size()))];
  const json& carrier = Body(*model, body);
  const double r = LogUniform(rng, 0.003, 0.3), mass = r * carrier.at("mass").get<double>();
  const Vector3d at = PointInBody(carrier, rng);
  (*model)["bodies"].push_back({{"name", fmt::format("mass_{}", model->at("bodies").size())},
                                {"description", "withheld point mass"},
                                {"carried_by", body},
                                {"mass", mass},
                                {"cog", ToJson(at)},
                                {"inertia", {{"xx", 0}, {"yy", 0}, {"zz", 0}, {"xy", 0}, {"xz", 0}, {"yz", 0}}}});
  return {{"body", body}, {"mass_kg", mass}, {"size_r", r}, {"position", ToJson(at)}};
}

/// A tool/holder mode: a point mass at the measurement point, on a lateral spring (any azimuth) to
/// the body carrying that point. The accelerometer stays on that body (the tool hangs from it).
json ToolMode(json* model, std::mt19937_64* rng) {
  std::string body;
  for (const auto& p : model->at("points"))
    if (p.at("name") == model->at("measurement_point")) body = p.at("body").get<std::string>();
  const double r = LogUniform(rng, 0.001, 0.1), mass = r * Body(*model, body).at("mass").get<double>();
  const double f = LogUniform(rng, 40, 400), w = 2 * kPi * f, zeta = Uniform(rng, 0.02, 0.06);
  const double phi = Uniform(rng, 0, 2 * kPi);
  const Vector3d axis(std::cos(phi), std::sin(phi), 0.0);
  const std::string tool = fmt::format("tool_{}", model->at("bodies").size());
  (*model)["bodies"].push_back({{"name", tool},
                                {"description", "withheld tool mass"},
                                {"carried_by", body},
                                {"mass", mass},
                                {"cog", ToJson(MeasurementPoint(*model))},
                                {"inertia", {{"xx", 0}, {"yy", 0}, {"zz", 0}, {"xy", 0}, {"xz", 0}, {"yz", 0}}}});
  const double k = mass * w * w, b = 2 * zeta * std::sqrt(k * mass);
  (*model)["dofs"].push_back({{"name", NewDofName(*model)},
                              {"kind", "translation"},
                              {"axis", ToJson(axis)},
                              {"moves", tool},
                              {"stiffness", Fitted(k)},
                              {"damping", Fitted(b)}});
  return {{"mass_kg", mass}, {"size_r", r}, {"tool_hz", f}, {"zeta", zeta}, {"azimuth_deg", phi * 180 / kPi}};
}

json SensorMisalignment(json* model, std::mt19937_64* rng) {
  const double angle = LogUniform(rng, 0.003, 0.3);
  Vector3d n(std::normal_distribution<>()(*rng), std::normal_distribution<>()(*rng),
             std::normal_distribution<>()(*rng));
  n.normalize();
  json& obs = (*model)["observation"];
  obs["sensor_angle_x"] = {{"value", angle * n.x()}};
  obs["sensor_angle_y"] = {{"value", angle * n.y()}};
  obs["sensor_angle_z"] = {{"value", angle * n.z()}};
  return {{"angle_rad", angle}, {"axis", ToJson(n)}, {"size_r", angle}};
}

/// A fraction s of an original joint's damping turned hysteretic: eta = s b (2 pi f_ref) / k at a
/// reference frequency f_ref within the machine's modes, the rest left viscous.
json HystereticDamping(json* model, std::mt19937_64* rng, int original_dofs) {
  json& d = (*model)["dofs"][static_cast<size_t>(Pick(rng, static_cast<size_t>(original_dofs)))];
  const double s = LogUniform(rng, 0.01, 0.99), fref = Uniform(rng, 36, 115);
  const double k = d.at("stiffness").at("start").get<double>(), b = d.at("damping").at("start").get<double>();
  const double eta = s * b * 2 * kPi * fref / k;
  d["damping_model"] = "hysteretic";
  d["loss_factor"] = {{"value", eta}};
  d["reference_frequency_hz"] = fref;
  d["damping"] = {{"value", b * (1 - s)}};
  return {{"dof", d.at("name")}, {"loss_factor", eta}, {"reference_hz", fref}, {"size_r", s}};
}

json JointCoupling(json* model, std::mt19937_64* rng, int original_dofs) {
  const int i = Pick(rng, static_cast<size_t>(original_dofs));
  int j = Pick(rng, static_cast<size_t>(original_dofs - 1));
  if (j >= i) ++j;
  const double c = LogUniform(rng, 0.003, 0.3) * (Uniform(rng, 0, 1) < 0.5 ? -1 : 1);
  const json& dofs = model->at("dofs");
  const std::string a = dofs.at(static_cast<size_t>(i)).at("name"), b = dofs.at(static_cast<size_t>(j)).at("name");
  (*model)["couplings"].push_back({{"dofs", {a, b}}, {"coefficient", {{"value", c}}}});
  return {{"dofs", {a, b}}, {"coefficient", c}, {"size_r", std::abs(c)}};
}

}  // namespace

const std::vector<std::string>& StructuralClasses() {
  static const std::vector<std::string> k = {"extra_rotation",     "extra_translation", "missing_mass",
                                             "tool_mode",          "foundation",        "sensor_misalignment",
                                             "hysteretic_damping", "joint_coupling"};
  return k;
}

const std::vector<std::string>& AllClasses() {
  static const std::vector<std::string> k = [] {
    std::vector<std::string> v = StructuralClasses();
    for (const char* c :
         {"window_bias", "pair", "forced_line", "double_hit", "clipping", "none", "amplitude_dependent_joint"})
      v.push_back(c);
    return v;
  }();
  return k;
}

bool IsDisturbance(const std::string& cls) {
  return cls == "forced_line" || cls == "double_hit" || cls == "clipping" || cls == "amplitude_dependent_joint";
}

nlohmann::json AmplitudeDependentJoint(const nlohmann::json& model, std::mt19937_64* rng,
                                       std::vector<std::string>* sim) {
  const json& dofs = model.at("dofs");
  const json& d = dofs.at(static_cast<size_t>(Pick(rng, dofs.size())));
  const double exponent = LogUniform(rng, 0.03, 3.0);
  *sim = {"--amplitude-dependent", d.at("name").get<std::string>() + "," + fmt::format("{:.6g}", exponent)};
  return {{"kind", "amplitude_dependent_joint"}, {"dof", d.at("name")}, {"exponent", exponent}};
}

void PerturbBase(nlohmann::json* model, std::mt19937_64* rng) {
  for (auto& d : (*model)["dofs"])
    for (const char* p : {"stiffness", "damping"})
      if (d.contains(p) && d[p].is_object() && d[p].contains("start"))
        d[p]["start"] = d[p]["start"].get<double>() * std::pow(10.0, Uniform(rng, -0.3, 0.3));
}

nlohmann::json AddStructuralEffect(const std::string& cls, nlohmann::json* model, std::mt19937_64* rng) {
  if (!model->contains("couplings")) (*model)["couplings"] = json::array();
  // The original joints: those there before any withheld one (new joints are named w<i>).
  int original = 0;
  for (const auto& d : model->at("dofs")) original += d.at("name").get<std::string>().rfind('w', 0) != 0;
  json t;
  if (cls == "extra_rotation")
    t = ExtraRotation(model, rng);
  else if (cls == "extra_translation")
    t = ExtraTranslation(model, rng);
  else if (cls == "missing_mass")
    t = MissingMass(model, rng);
  else if (cls == "tool_mode")
    t = ToolMode(model, rng);
  else if (cls == "foundation")
    t = Foundation(model, rng);
  else if (cls == "sensor_misalignment")
    t = SensorMisalignment(model, rng);
  else if (cls == "hysteretic_damping")
    t = HystereticDamping(model, rng, original);
  else if (cls == "joint_coupling")
    t = JointCoupling(model, rng, original);
  else
    throw std::invalid_argument("not a structural class: " + cls);
  t["kind"] = cls;
  return t;
}

std::vector<std::string> SimulateOptions(const std::string& cls, std::mt19937_64* rng, nlohmann::json* truth) {
  auto num = [](double v) { return fmt::format("{:.6g}", v); };
  if (cls == "window_bias") {
    const double tau = LogUniform(rng, 0.1, 10.0);
    *truth = {{"kind", cls}, {"exp_tau_s", tau}, {"size_r", 1 / tau}};
    return {"--no-exp-correction", "--exp-tau", num(tau)};
  }
  if (cls == "forced_line") {
    const double f = Uniform(rng, 20, 230), h = Uniform(rng, 0.2, 1.0);
    const double ax = LogUniform(rng, 0.005, 0.5), ay = LogUniform(rng, 0.005, 0.5), az = LogUniform(rng, 0.005, 0.5);
    *truth = {{"kind", cls}, {"f_hz", f}, {"amplitude_m_s2", {ax, ay, az}}, {"harmonic_ratio", h}};
    return {"--forced-line", fmt::format("{},{},{},{}", num(f), num(ax), num(ay), num(az)), "--forced-harmonic",
            num(h)};
  }
  if (cls == "double_hit") {
    const int avg = Pick(rng, 5);
    const double delay = Uniform(rng, 0.004, 0.03), ratio = LogUniform(rng, 0.05, 0.5);
    // The analyser's force window closes where its user set it, before or after the rebound: a
    // second blow it keeps leaves H1 unbiased, one it cuts off ripples the FRFs.
    const double close = Uniform(rng, 0.004, 0.04);
    *truth = {{"kind", cls},
              {"average", avg},
              {"delay_s", delay},
              {"ratio", ratio},
              {"force_window_close_s", close},
              {"second_blow_cut", delay > close + kForceWindowTaperS}};
    return {"--double-hit", fmt::format("{},{},{}", avg, num(delay), num(ratio)), "--force-window",
            fmt::format("{},{}", num(kForceWindowOpenS), num(close))};
  }
  if (cls == "clipping") {
    const std::string axis(1, "xyz"[Pick(rng, 3)]);
    const double level = Uniform(rng, 0.2, 0.9);
    *truth = {{"kind", cls}, {"axis", axis}, {"level", level}};
    return {"--clip", axis + "," + num(level)};
  }
  return {};
}

}  // namespace identify::blind
