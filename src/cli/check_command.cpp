// identify check MODEL.json: the machine description as the tool understood it.
#include <fmt/format.h>

#include "cli/command.hpp"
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

class CheckCommand : public Command {
 public:
  std::string name() const override { return "check"; }
  std::string summary() const override { return "print the model as understood: bodies, DOFs, M, B, K, Kp, G, modes"; }
  void AddOptions(CLI::App& app) override {
    app.add_option("MODEL", model_path_, "Model file (identify-model/1 JSON)")->required();
  }
  int Run(CliIo& io) override {
    Diagnostics diagnostics;
    auto loaded = LoadChainModel(model_path_, &diagnostics);
    const ChainModel model = ValueOrThrow(std::move(loaded), diagnostics);
    if (!io.json)
      for (const auto& d : diagnostics.items()) io.err << d.ToString() << "\n";
    const auto params = ListParameters(model);
    const Mbk mbk = AssembleMbk(model, params, StartValues(params));
    const std::string problem = CheckMbk(model, mbk);
    if (!problem.empty()) throw InputError(model_path_, 0, "", problem);
    const std::string mass_warning = MassMatrixWarning(model, mbk);
    const ModalSolution sol = ComputePoles(mbk);
    const auto table = ModalTable(sol);
    // The poles at 0 (a DOF without stiffness: rigid-body motion) and on the imaginary axis (a
    // mode no damper acts on: infinite receptance at resonance) are named as such.
    const double smax = sol.s.size() ? sol.s.cwiseAbs().maxCoeff() : 0.0;
    auto rigid = [&](const ModeSummary& m) { return std::abs(sol.s[m.pole]) <= 1e-10 * smax; };
    auto undamped = [&](const ModeSummary& m) { return !rigid(m) && std::abs(m.zeta) <= 1e-9; };
    std::vector<std::string> warnings = WarningTexts(diagnostics);
    if (!mass_warning.empty()) warnings.push_back(mass_warning);
    for (const auto& m : table)
      if (undamped(m))
        warnings.push_back(fmt::format("the mode at {:.6g} Hz is undamped (no damper or loss factor acts on it): its "
                                       "receptance is infinite at that frequency, and the fit cannot use this model",
                                       m.f_hz));

    std::vector<std::string> dofs;
    for (const auto& d : model.dofs) dofs.push_back(d.name);
    if (io.json) {
      nlohmann::json j;
      j["model"] = model.name;
      j["dofs"] = dofs;
      j["parameters"] = nlohmann::json::array();
      for (const auto& p : params)
        j["parameters"].push_back({{"name", p.name}, {"value", p.spec.start}, {"lower", p.spec.lower},
                                   {"upper", p.spec.upper}, {"fixed", p.spec.fixed}, {"unit", p.unit}});
      j["G"] = JsonMatrix(mbk.G);
      j["M"] = JsonMatrix(mbk.M);
      j["B"] = JsonMatrix(mbk.B);
      j["K"] = JsonMatrix(mbk.K);
      j["Kp"] = JsonMatrix(mbk.Kp);
      j["Kp_included"] = model.gravity.include_stiffness;
      j["modal_status"] = ToString(sol.status);
      j["modal_message"] = sol.message;
      j["warnings"] = warnings;
      j["modes"] = nlohmann::json::array();
      for (const auto& m : table)
        j["modes"].push_back({{"f_hz", m.f_hz},
                              {"zeta", undamped(m) ? 0.0 : m.zeta},
                              {"dominant_direction", std::string(1, m.dominant_direction)},
                              {"overdamped", m.overdamped},
                              {"rigid_body", rigid(m)},
                              {"undamped", undamped(m)},
                              {"pole", {{"re", sol.s[m.pole].real()}, {"im", sol.s[m.pole].imag()}}}});
      io.PrintJson(j);
      return kExitCodeFor(sol);
    }
    auto& o = io.out;
    o << fmt::format("model: {}  ({})\n\n", model.name, model_path_);
    o << "bodies (mass kg, COG m, carried by):\n";
    for (const auto& b : model.bodies)
      o << fmt::format("  {:<14} {:>10.6g}  ({:.4g}, {:.4g}, {:.4g})  {}\n", b.name, b.mass, b.cog.x(), b.cog.y(),
                       b.cog.z(), b.parent >= 0 ? model.bodies[static_cast<size_t>(b.parent)].name : "ground");
    o << "\ncompliant DOFs (kind, axis, pivot, moves):\n";
    for (const auto& d : model.dofs) {
      o << fmt::format("  {:<8} {:<11} axis ({:.3g}, {:.3g}, {:.3g})", d.name, ToString(d.kind), d.axis.x(),
                       d.axis.y(), d.axis.z());
      if (d.kind == DofKind::kRotation)
        o << fmt::format("  pivot ({:.4g}, {:.4g}, {:.4g})", d.pivot.x(), d.pivot.y(), d.pivot.z());
      o << fmt::format("  moves {}\n", model.bodies[static_cast<size_t>(d.body)].name);
    }
    o << "\nparameters (start value, bounds):\n";
    for (const auto& p : params)
      o << fmt::format("  {:<10} {:>10.4g} {:<10} {}\n", p.name, p.spec.start, p.unit,
                       p.spec.fixed ? "fixed" : fmt::format("[{:.3g}, {:.3g}]", p.spec.lower, p.spec.upper));
    const std::vector<std::string> xyz = {"u_x", "u_y", "u_z"};
    o << "\nG: tip map at " << model.point(model.measurement_point).name << " (u = G X) [m/rad]\n"
      << MatrixText(mbk.G, xyz, dofs);
    o << "\nM: mass matrix [kg m^2]\n" << MatrixText(mbk.M, dofs, dofs);
    o << "\nB: damping matrix [N m s/rad]\n" << MatrixText(mbk.B, dofs, dofs);
    o << "\nK: stiffness matrix [N m/rad]" << (model.gravity.include_stiffness ? " (includes Kp)" : "") << "\n"
      << MatrixText(mbk.K, dofs, dofs);
    o << "\nKp: gravity stiffness [N m/rad] (" << (model.gravity.include_stiffness ? "included in K" : "not included in K")
      << ")\n"
      << MatrixText(mbk.Kp, dofs, dofs);
    o << fmt::format("\nmodes at the start values ({}):\n", ToString(sol.status));
    o << "  mode     f [Hz]     zeta   moves P most along   (share x / y / z)\n";
    int i = 1;
    for (const auto& m : table)
      o << fmt::format("  {:>4} {:>10.3f} {:>8.4f}   {:<18} ({:.2f} / {:.2f} / {:.2f}){}\n", i++, m.f_hz,
                       undamped(m) ? 0.0 : m.zeta, std::string(1, m.dominant_direction), m.direction_share.x(),
                       m.direction_share.y(), m.direction_share.z(),
                       rigid(m)        ? "  rigid-body motion (a DOF without stiffness)"
                       : m.overdamped ? "  overdamped (real pole)"
                       : undamped(m)  ? "  undamped"
                                      : "");
    if (!sol.ok()) o << "note: " << sol.message << "\n";
    for (size_t w = WarningTexts(diagnostics).size(); w < warnings.size(); ++w)  // the reader's went out above
      io.err << model_path_ << ": warning: " << warnings[w] << "\n";
    return kExitCodeFor(sol);
  }

 private:
  static int kExitCodeFor(const ModalSolution& sol) {
    return sol.ok() || sol.status == ModalStatus::kDefective ? 0 : 1;
  }
  std::string model_path_;
};

}  // namespace

std::unique_ptr<Command> MakeCheckCommand() { return std::make_unique<CheckCommand>(); }

}  // namespace identify::cli
