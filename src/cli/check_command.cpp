// identify check MODEL.json: the machine description as the tool understood it.
#include <fmt/format.h>

#include "cli/command.hpp"
#include "cli/command_inputs.hpp"
#include "identify/common/json_reader.hpp"
#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"

namespace identify::cli {
namespace {

std::string MatrixText(const Eigen::MatrixXd& A, const std::vector<std::string>& rows,
                       const std::vector<std::string>& cols) {
  std::string s = fmt::format("{:>10}", "");
  for (const auto& c : cols) s += fmt::format(" {:>12}", c);
  s += "\n";
  for (Eigen::Index r = 0; r < A.rows(); ++r) {
    s += fmt::format("{:>10}", rows[static_cast<size_t>(r)]);
    for (Eigen::Index c = 0; c < A.cols(); ++c) s += fmt::format(" {:>12.6g}", A(r, c));
    s += "\n";
  }
  return s;
}

/// A pole within this share of the largest |s| is at 0: rigid-body motion.
constexpr double kRigidPole = 1e-10;
/// A mode of damping ratio within this is undamped.
constexpr double kUndamped = 1e-9;

// The model as understood: its parameters, M, B, K, Kp and G at the start values, its modes.
struct UnderstoodModel {
  std::vector<ParameterInfo> params;
  std::vector<std::string> dofs;  ///< the DOFs' names
  Mbk mbk;
  ModalSolution sol;
  std::vector<ModeSummary> table;
  double smax = 0.0;  ///< the largest |s|

  // The poles at 0 (a DOF without stiffness: rigid-body motion) and on the imaginary axis (a
  // mode no damper acts on: infinite receptance at resonance) are named as such.
  bool Rigid(const ModeSummary& m) const { return std::abs(sol.s[m.pole]) <= kRigidPole * smax; }
  bool Undamped(const ModeSummary& m) const { return !Rigid(m) && std::abs(m.zeta) <= kUndamped; }
};

UnderstoodModel Understand(const ChainModel& model, const std::string& model_path) {
  UnderstoodModel u;
  u.params = ListParameters(model);
  for (const auto& d : model.dofs) u.dofs.push_back(d.name);
  u.mbk = CheckedStartMbk(model, model_path);
  u.sol = ComputePoles(u.mbk);
  u.table = ModalTable(u.sol);
  u.smax = u.sol.s.size() ? u.sol.s.cwiseAbs().maxCoeff() : 0.0;
  return u;
}

nlohmann::json CheckJson(const ChainModel& model, const UnderstoodModel& u, const std::vector<std::string>& warnings) {
  nlohmann::json j;
  j["model"] = model.name;
  j["dofs"] = u.dofs;
  j["parameters"] = nlohmann::json::array();
  for (const auto& p : u.params)
    j["parameters"].push_back({{"name", p.name},
                               {"value", p.spec.start},
                               {"lower", p.spec.lower},
                               {"upper", p.spec.upper},
                               {"fixed", p.spec.fixed},
                               {"unit", p.unit}});
  j["G"] = JsonMatrix(u.mbk.G);
  j["M"] = JsonMatrix(u.mbk.M);
  j["B"] = JsonMatrix(u.mbk.B);
  j["K"] = JsonMatrix(u.mbk.K);
  j["Kp"] = JsonMatrix(u.mbk.Kp);
  j["Kp_included"] = model.gravity.include_stiffness;
  j["modal_status"] = ToString(u.sol.status);
  j["modal_message"] = u.sol.message;
  j["warnings"] = warnings;
  j["modes"] = nlohmann::json::array();
  for (const auto& m : u.table)
    j["modes"].push_back({{"f_hz", m.f_hz},
                          {"zeta", u.Undamped(m) ? 0.0 : m.zeta},
                          {"dominant_direction", std::string(1, m.dominant_direction)},
                          {"overdamped", m.overdamped},
                          {"rigid_body", u.Rigid(m)},
                          {"undamped", u.Undamped(m)},
                          {"pole", {{"re", u.sol.s[m.pole].real()}, {"im", u.sol.s[m.pole].imag()}}}});
  return j;
}

// Bodies, DOFs and parameters as read.
std::string ChainText(const ChainModel& model, const UnderstoodModel& u) {
  std::string o = "bodies (mass kg, COG m, carried by):\n";
  for (const auto& b : model.bodies)
    o += fmt::format("  {:<14} {:>10.6g}  ({:.4g}, {:.4g}, {:.4g})  {}\n", b.name, b.mass, b.cog.x(), b.cog.y(),
                     b.cog.z(), b.parent >= 0 ? model.bodies[static_cast<size_t>(b.parent)].name : "ground");
  o += "\ncompliant DOFs (kind, axis, pivot, moves):\n";
  for (const auto& d : model.dofs) {
    o += fmt::format("  {:<8} {:<11} axis ({:.3g}, {:.3g}, {:.3g})", d.name, ToString(d.kind), d.axis.x(), d.axis.y(),
                     d.axis.z());
    if (d.kind == DofKind::kRotation)
      o += fmt::format("  pivot ({:.4g}, {:.4g}, {:.4g})", d.pivot.x(), d.pivot.y(), d.pivot.z());
    o += fmt::format("  moves {}\n", model.bodies[static_cast<size_t>(d.body)].name);
  }
  o += "\nparameters (start value, bounds):\n";
  for (const auto& p : u.params)
    o += fmt::format("  {:<10} {:>10.4g} {:<10} {}\n", p.name, p.spec.start, p.unit,
                     p.spec.fixed ? "fixed" : fmt::format("[{:.3g}, {:.3g}]", p.spec.lower, p.spec.upper));
  return o;
}

// G, M, B, K and Kp at the start values.
std::string MatricesText(const ChainModel& model, const UnderstoodModel& u) {
  const std::vector<std::string> xyz = {"u_x", "u_y", "u_z"};
  std::string o = "\nG: tip map at " + model.point(model.measurement_point).name + " (u = G X) [m/rad]\n" +
                  MatrixText(u.mbk.G, xyz, u.dofs);
  o += "\nM: mass matrix [kg m^2]\n" + MatrixText(u.mbk.M, u.dofs, u.dofs);
  o += "\nB: damping matrix [N m s/rad]\n" + MatrixText(u.mbk.B, u.dofs, u.dofs);
  o += std::string("\nK: stiffness matrix [N m/rad]") + (model.gravity.include_stiffness ? " (includes Kp)" : "") +
       "\n" + MatrixText(u.mbk.K, u.dofs, u.dofs);
  o += std::string("\nKp: gravity stiffness [N m/rad] (") +
       (model.gravity.include_stiffness ? "included in K" : "not included in K") + ")\n" +
       MatrixText(u.mbk.Kp, u.dofs, u.dofs);
  return o;
}

// The modal table at the start values.
std::string ModesText(const UnderstoodModel& u) {
  std::string o = fmt::format("\nmodes at the start values ({}):\n", ToString(u.sol.status));
  o += "  mode     f [Hz]     zeta   moves P most along   (share x / y / z)\n";
  int i = 1;
  for (const auto& m : u.table)
    o += fmt::format("  {:>4} {:>10.3f} {:>8.4f}   {:<18} ({:.2f} / {:.2f} / {:.2f}){}\n", i++, m.f_hz,
                     u.Undamped(m) ? 0.0 : m.zeta, std::string(1, m.dominant_direction), m.direction_share.x(),
                     m.direction_share.y(), m.direction_share.z(),
                     u.Rigid(m)      ? "  rigid-body motion (a DOF without stiffness)"
                     : m.overdamped  ? "  overdamped (real pole)"
                     : u.Undamped(m) ? "  undamped"
                                     : "");
  if (!u.sol.ok()) o += "note: " + u.sol.message + "\n";
  return o;
}

class CheckCommand : public Command {
 public:
  void AddOptions(CLI::App& app) override { AddModelArgument(app, &model_path_); }

  int Run(CliIo& io) override {
    Diagnostics diagnostics;
    const ChainModel model = LoadModel(model_path_, &diagnostics);
    PrintFindings(io, diagnostics);
    const UnderstoodModel u = Understand(model, model_path_);
    // The reader's warnings (printed above without --json), then the model's.
    std::vector<std::string> warnings = WarningTexts(diagnostics);
    const size_t readers = warnings.size();
    if (std::string w = MassMatrixWarning(model, u.mbk); !w.empty()) warnings.push_back(w);
    for (const auto& m : u.table)
      if (u.Undamped(m))
        warnings.push_back(
            fmt::format("the mode at {:.6g} Hz is undamped (no damper or loss factor acts on it): its "
                        "receptance is infinite at that frequency, and the fit cannot use this model",
                        m.f_hz));
    if (io.json) {
      io.PrintJson(CheckJson(model, u, warnings));
      return ExitStatus(u.sol);
    }
    io.out << fmt::format("model: {}  ({})\n\n", model.name, model_path_) << ChainText(model, u)
           << MatricesText(model, u) << ModesText(u);
    for (size_t w = readers; w < warnings.size(); ++w) io.err << model_path_ << ": warning: " << warnings[w] << "\n";
    return ExitStatus(u.sol);
  }

 private:
  // A defective solution (a repeated pole without independent shapes) still lists the model.
  static int ExitStatus(const ModalSolution& sol) { return sol.ok() || sol.status == ModalStatus::kDefective ? 0 : 1; }
  std::string model_path_;
};

}  // namespace

std::unique_ptr<Command> MakeCheckCommand() { return std::make_unique<CheckCommand>(); }

}  // namespace identify::cli
