#include "identify/export/uff_export.hpp"

#include <fmt/format.h>

#include <cmath>

#include "identify/measurement/uff58.hpp"
#include "identify/modal/receptance.hpp"
#include "identify/model/kinematics.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

std::string Delimiter() { return "    -1\n"; }

// An 80-column ID record.
std::string IdLine(const std::string& text) {
  std::string s = text.substr(0, 80);
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s + "\n";
}

// Fortran 1PE13.5 / E13.5: "  1.23456E+00" (13 columns, 5 decimals).
std::string E13(double v) { return fmt::format("{:13.5E}", v); }

}  // namespace

PointModeShapes ModeShapesAtPoints(const ChainModel& model, const ModalSolution& sol) {
  PointModeShapes out;
  const int np = static_cast<int>(model.points.size());
  std::vector<Eigen::MatrixXd> L;
  for (const auto& p : model.points)
    L.push_back(p.body >= 0 ? LinearDisplacementMap(model, p.body, p.position)
                            : Eigen::MatrixXd::Zero(3, model.num_dofs()));
  for (int j : sol.modes) {
    if (!(sol.s[j].imag() > 0)) continue;
    const Eigen::VectorXcd u = sol.U.col(j) / std::sqrt(sol.a[j]);
    Eigen::MatrixX3cd shape(np, 3);
    for (int p = 0; p < np; ++p) shape.row(p) = (L[static_cast<size_t>(p)].cast<cd>() * u).transpose();
    out.s.push_back(sol.s[j]);
    out.shapes.push_back(shape);
  }
  return out;
}

std::string FormatUff15(const ChainModel& model) {
  std::string s = Delimiter() + "    15\n";
  for (size_t i = 0; i < model.points.size(); ++i) {
    const Eigen::Vector3d& x = model.points[i].position;
    s += fmt::format("{:10d}{:10d}{:10d}{:10d}{}{}{}\n", i + 1, 0, 0, 8, E13(x.x()), E13(x.y()), E13(x.z()));
  }
  return s + Delimiter();
}

std::string FormatUff82(const ChainModel& model) {
  std::string s = Delimiter() + "    82\n";
  const size_t n = model.points.size();
  s += fmt::format("{:10d}{:10d}{:10d}\n", 1, n, 2);
  s += IdLine("points of " + model.name + " in file order");
  for (size_t i = 0; i < n; ++i) {
    s += fmt::format("{:10d}", i + 1);
    if (i % 8 == 7 || i + 1 == n) s += "\n";
  }
  return s + Delimiter();
}

std::string FormatUff55(const ChainModel& model, const PointModeShapes& modes) {
  // The parameters, in two 80-column lines ("..." if they do not fit).
  std::vector<std::string> parameters(1, "parameters:");
  for (const auto& p : ListParameters(model)) {
    const std::string item = fmt::format(" {}={:.6g}", p.name, p.spec.start);
    if (parameters.back().size() + item.size() > 80) {
      if (parameters.size() == 2) {
        parameters.back() = parameters.back().substr(0, 76) + " ...";
        break;
      }
      parameters.emplace_back(" ");
    }
    parameters.back() += item;
  }
  std::string s;
  for (size_t m = 0; m < modes.s.size(); ++m) {
    const cd sj = modes.s[m];
    s += Delimiter() + "    55\n";
    s += IdLine("complex mode " + std::to_string(m + 1) + " of " + model.name);
    s += IdLine(fmt::format("f = {:.6g} Hz, zeta = {:.6g}, pole s = {:.9g} {:+.9g} i rad/s", NaturalFrequencyHz(sj),
                            DampingRatio(sj), sj.real(), sj.imag()));
    s += IdLine("displacement per unit modal A (u = L U / sqrt(a)); m, N, s; machine frame");
    s += IdLine(parameters.size() > 0 ? parameters[0] : "model file: " + model.source_file);
    s += IdLine(parameters.size() > 1 ? parameters[1] : "identify export --format uff");
    s += fmt::format("{:10d}{:10d}{:10d}{:10d}{:10d}{:10d}\n", 1, 3, 2, 8, 5, 3);
    s += fmt::format("{:10d}{:10d}{:10d}{:10d}\n", 2, 6, 1, m + 1);
    s += E13(sj.real()) + E13(sj.imag()) + E13(1.0) + E13(0.0) + E13(-sj.real()) + E13(-sj.imag()) + "\n";
    const auto& shape = modes.shapes[m];
    for (Eigen::Index p = 0; p < shape.rows(); ++p) {
      s += fmt::format("{:10d}\n", p + 1);
      for (int a = 0; a < 3; ++a) s += E13(shape(p, a).real()) + E13(shape(p, a).imag());
      s += "\n";
    }
    s += Delimiter();
  }
  return s;
}

std::string FormatUff151(const ChainModel& model) {
  std::string s = Delimiter() + "   151\n";
  s += IdLine(model.source_file.empty() ? model.name : model.source_file);
  s += IdLine(model.name + ": lumped multibody model, receptance at " + model.point(model.measurement_point).name);
  s += IdLine("identify export --format uff");
  s += IdLine("");
  s += IdLine("");
  s += IdLine("identify export");
  s += IdLine("");
  return s + Delimiter();
}

std::string FormatUff164() {
  // Units code 1: SI (meter, newton); factors to SI are 1; temperature offset 273.15.
  return Delimiter() + "   164\n" + fmt::format("{:10d}{:<20}{:10d}\n", 1, "SI: m, N, s", 2) +
         fmt::format("{:25.16E}{:25.16E}{:25.16E}\n", 1.0, 1.0, 1.0) + fmt::format("{:25.16E}\n", 273.15) + Delimiter();
}

std::string FormatModelUff(const ChainModel& model, const Mbk& mbk, const ModalSolution& solution,
                           const Eigen::VectorXd& freq_hz) {
  std::string s = FormatUff151(model) + FormatUff164() + FormatUff15(model) + FormatUff82(model) +
                  FormatUff55(model, ModeShapesAtPoints(model, solution));
  FrfData frf;
  frf.quantity = FrfQuantity::kReceptance;
  frf.units = "m/N";
  frf.freq_hz = freq_hz;
  const ReceptanceMatrix H = DirectReceptance(mbk, AngularFrequencies(freq_hz));
  const int node = model.measurement_point + 1;
  const char* dirs[3] = {"+X", "+Y", "+Z"};
  for (int b = 0; b < 3; ++b)
    for (int a = 0; a < 3; ++a) {
      FrfChannel ch;
      ch.name = std::string("H") + "xyz"[a] + "xyz"[b];
      ch.response = "xyz"[a];
      ch.excitation = "xyz"[b];
      ch.description = "receptance of model " + model.name + " (m/N)";
      ch.response_dof = std::to_string(node) + ":" + dirs[a];
      ch.excitation_dof = std::to_string(node) + ":" + dirs[b];
      ch.values = H.col(3 * a + b).matrix();
      frf.channels.push_back(ch);
    }
  s += FormatUff58(frf, Uff58Encoding::kAscii);
  return s;
}

}  // namespace identify
