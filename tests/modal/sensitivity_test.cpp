#include "identify/modal/sensitivity.hpp"

#include <gtest/gtest.h>

#include "support/test_models.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

// The models whose derivatives are checked: the paper's chain, the same with a stiffness
// coupling, and with a hysteretic joint.
std::vector<ChainModel> Models() {
  std::vector<ChainModel> out;
  out.push_back(testing::DroopRein());
  ChainModel c = testing::DroopRein();
  c.couplings.push_back({1, 2, {0.3, -0.9, 0.9, false}});
  out.push_back(c);
  ChainModel h = testing::DroopRein();
  h.dofs[4].damping_model = DampingModel::kHysteretic;
  h.dofs[4].loss_factor = {0.15, 0.01, 1.0, false};
  h.dofs[4].damping = {0, 0, 0, true};
  out.push_back(h);
  // A mass of unknown size and place on the saddle (and gravity stiffness on): M and Kp depend
  // on the parameters.
  ChainModel mass = testing::DroopRein();
  RigidBody extra;
  extra.name = "added";
  extra.mass = 850;
  extra.cog = Eigen::Vector3d(1.9, -0.3, 7.6);
  extra.inertia = Eigen::Vector3d(60, 60, 35).asDiagonal();
  extra.parent = mass.FindBody("saddle");
  extra.mass_spec = {850, 10, 5000, false};
  for (int a = 0; a < 3; ++a) extra.cog_spec[a] = {extra.cog[a], extra.cog[a] - 3, extra.cog[a] + 3, false};
  mass.bodies.push_back(extra);
  mass.gravity.include_stiffness = true;
  out.push_back(mass);
  out.push_back(testing::DroopReinRocking());
  return out;
}

// Central differences with a step relative to each parameter (Ceres' GradientChecker style).
struct Perturbed {
  ModalSolution plus, minus;
  Mbk mbk_plus, mbk_minus;
  double h;  ///< step
  double p;  ///< |parameter|: p * d/dp is of the size of the quantity itself
};
Perturbed Perturb(const ChainModel& m, const std::vector<ParameterInfo>& params, const Eigen::VectorXd& v, size_t p) {
  Perturbed out;
  out.p = std::max(std::abs(v[static_cast<Eigen::Index>(p)]), 1.0);  // a COG coordinate may be ~0
  out.h = 1e-5 * out.p;
  Eigen::VectorXd vp = v, vm = v;
  vp[static_cast<Eigen::Index>(p)] += out.h;
  vm[static_cast<Eigen::Index>(p)] -= out.h;
  out.mbk_plus = AssembleMbk(m, params, vp);
  out.mbk_minus = AssembleMbk(m, params, vm);
  out.plus = ComputePoles(out.mbk_plus);
  out.minus = ComputePoles(out.mbk_minus);
  return out;
}

// The pole of `b` nearest to pole j of `a` (the order of an eigen-solver's output is arbitrary).
int Nearest(const ModalSolution& b, cd s) {
  int best = 0;
  for (int k = 1; k < b.num_poles(); ++k)
    if (std::abs(b.s[k] - s) < std::abs(b.s[best] - s)) best = k;
  return best;
}

TEST(Sensitivity, PoleDerivativesMatchCentralDifferences) {
  for (const ChainModel& m : Models()) {
    const auto params = ListParameters(m);
    const Eigen::VectorXd v = StartValues(params);
    const Mbk mbk = AssembleMbk(m, params, v);
    const ModalSolution sol = ComputePoles(mbk);
    ASSERT_TRUE(sol.ok());
    const Eigen::MatrixXcd ds = PoleDerivatives(mbk, sol, MbkDerivatives(m, params, v));
    for (size_t p = 0; p < params.size(); ++p) {
      if (params[p].spec.fixed) continue;
      const Perturbed d = Perturb(m, params, v, p);
      for (int j : sol.modes) {
        const cd fd = (d.plus.s[Nearest(d.plus, sol.s[j])] - d.minus.s[Nearest(d.minus, sol.s[j])]) / (2 * d.h);
        // p ds/dp is of the size of s. Tolerance: 1e-6 of the derivative (truncation O(h^2) is
        // 1e-10) plus the eigen-solver's rounding, ~1e-14 |s| / 1e-5 = 1e-9 |s|.
        const double scaled_error = std::abs(fd - ds(j, static_cast<Eigen::Index>(p))) * d.p;
        EXPECT_LT(scaled_error, 1e-6 * std::abs(ds(j, static_cast<Eigen::Index>(p))) * d.p + 1e-8 * std::abs(sol.s[j]))
            << m.name << " " << params[p].name << " pole " << j << ": fd " << fd << " analytic "
            << ds(j, static_cast<Eigen::Index>(p));
      }
    }
  }
}

TEST(Sensitivity, ResidueDerivativesMatchCentralDifferences) {
  for (const ChainModel& m : Models()) {
    const auto params = ListParameters(m);
    const Eigen::VectorXd v = StartValues(params);
    const Mbk mbk = AssembleMbk(m, params, v);
    const ModalSolution sol = ComputePoles(mbk);
    const auto dZ = MbkDerivatives(m, params, v);
    for (int j : sol.modes) {
      const auto dR = ResidueDerivatives(mbk, sol, dZ, j);
      const double scale = Residue(sol, j).norm();
      for (size_t p = 0; p < params.size(); ++p) {
        if (params[p].spec.fixed) continue;
        const Perturbed d = Perturb(m, params, v, p);
        const Eigen::Matrix3cd fd =
            (Residue(d.plus, Nearest(d.plus, sol.s[j])) - Residue(d.minus, Nearest(d.minus, sol.s[j]))) / (2 * d.h);
        EXPECT_LT((fd - dR[p]).norm() * d.p, 1e-6 * dR[p].norm() * d.p + 1e-8 * scale)
            << m.name << " " << params[p].name << " pole " << j;
      }
    }
  }
}

TEST(Sensitivity, ReceptanceDerivativesMatchCentralDifferences) {
  for (const ChainModel& m : Models()) {
    const auto params = ListParameters(m);
    const Eigen::VectorXd v = StartValues(params);
    const Mbk mbk = AssembleMbk(m, params, v);
    const ModalSolution sol = ComputePoles(mbk);
    const Eigen::VectorXd w = AngularFrequencies(Eigen::VectorXd::LinSpaced(60, 5.0, 300.0));
    const Eigen::VectorXcd s = cd(0, 1) * w.cast<cd>();
    const auto dH = ReceptanceDerivatives(mbk, sol, MbkDerivatives(m, params, v), s);
    for (size_t p = 0; p < params.size(); ++p) {
      if (params[p].spec.fixed) continue;
      const Perturbed d = Perturb(m, params, v, p);
      const ReceptanceMatrix fd = (DirectTransfer(d.mbk_plus, s) - DirectTransfer(d.mbk_minus, s)) / (2 * d.h);
      const ReceptanceMatrix H = DirectTransfer(mbk, s);
      for (Eigen::Index l = 0; l < s.size(); ++l) {
        const double scale = H.row(l).abs().maxCoeff();
        EXPECT_LT((fd.row(l) - dH[p].row(l)).abs().maxCoeff() * d.p,
                  1e-6 * dH[p].row(l).abs().maxCoeff() * d.p + 1e-9 * scale)
            << m.name << " " << params[p].name << " line " << l;
      }
    }
  }
}

}  // namespace
}  // namespace identify
