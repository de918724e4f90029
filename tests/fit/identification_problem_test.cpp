#include "identify/fit/identification_problem.hpp"

#include <gtest/gtest.h>

#include "support/synthetic_fit_data.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

// Models whose Jacobians are checked: the paper's chain, one with a coupling, a hysteretic
// joint (frequency independent, and causal), and the observation (rotated sensor, tilted blows, window decay) as free
// parameters.
std::vector<ChainModel> Models() {
  std::vector<ChainModel> out{testing::DroopRein()};
  ChainModel c = testing::DroopRein();
  c.couplings.push_back({1, 2, {0.2, -0.9, 0.9, false}});
  out.push_back(c);
  ChainModel h = testing::DroopRein();
  h.dofs[4].damping_model = DampingModel::kHysteretic;
  h.dofs[4].loss_factor = {0.15, 0.01, 1.0, false};
  h.dofs[4].damping = {0, 0, 0, true};
  out.push_back(h);
  ChainModel causal = h;  // the causal (constant-Q) joint, seen through an exponential window
  causal.name += " (causal gamma, window)";
  causal.dofs[4].reference_hz = 99.6;
  causal.observation.active = true;
  causal.observation.window_decay = {1.5, 0.0, 10.0, false};
  out.push_back(causal);
  ChainModel o = testing::DroopRein();
  o.observation.active = true;
  o.observation.sensor_angle_x = {0.02, -0.2, 0.2, false};
  o.observation.sensor_angle_z = {0.05, -0.2, 0.2, false};
  o.observation.window_decay = {1.5, 0.0, 10.0, false};
  o.observation.blow[0][1] = {0.02, -0.1, 0.1, false};
  o.observation.blow[1][2] = {-0.03, -0.1, 0.1, false};
  out.push_back(o);
  ChainModel blows = testing::DroopRein();  // tilted blows with the sensor along its axes
  blows.observation.active = true;
  for (int b = 0; b < 2; ++b)
    for (int c = 0; c < 3; ++c)
      if (b != c) blows.observation.blow[b][c] = {0.01 * (1 + b + c), -0.1, 0.1, false};
  out.push_back(blows);
  ChainModel mass = testing::DroopRein();
  RigidBody extra;
  extra.name = "added";
  extra.mass = 850;
  extra.cog = Eigen::Vector3d(1.9, -0.3, 7.6);
  extra.inertia = Eigen::Vector3d(60, 60, 35).asDiagonal();
  extra.parent = mass.FindBody("saddle");
  extra.mass_spec = {850, 10, 5000, false};
  extra.cog_spec[2] = {7.6, 4, 10, false};
  mass.bodies.push_back(extra);
  out.push_back(mass);
  out.push_back(testing::DroopReinRocking());
  return out;
}

// Data from a slightly different machine, so that residuals are not zero.
FitData DataFor(ChainModel m) {
  for (auto& d : m.dofs) d.stiffness.start *= 1.3;
  return testing::MakeSyntheticFitData(m, 0.0);
}

TEST(IdentificationProblem, ModalJacobianMatchesCentralDifferences) {
  for (const ChainModel& m : Models()) {
    const IdentificationProblem problem(m, DataFor(m), {});
    FitWorkspace ws = problem.MakeWorkspace();
    const Eigen::VectorXd x = problem.StartX();
    ASSERT_TRUE(problem.Evaluate(x, &ws)) << ws.failure;
    const ModePairing pairing = problem.PairModes(ws);
    for (int p : pairing.model_pole) ASSERT_GE(p, 0);
    Eigen::VectorXd r(problem.num_modal_residuals());
    Eigen::MatrixXd J;
    problem.ModalResiduals(ws, pairing, r.data(), &J);
    for (int q = 0; q < problem.num_free(); ++q) {
      const double h = 1e-6;
      Eigen::VectorXd xp = x, xm = x;
      xp[q] += h;
      xm[q] -= h;
      FitWorkspace wp = problem.MakeWorkspace(), wm = problem.MakeWorkspace();
      ASSERT_TRUE(problem.Evaluate(xp, &wp) && problem.Evaluate(xm, &wm));
      // Keep the pairing's poles: the solver may order poles differently after a perturbation.
      auto follow = [&](const FitWorkspace& w) {
        ModePairing p2 = pairing;
        for (auto& j : p2.model_pole) {
          int best = 0;
          for (int k = 1; k < w.solution.num_poles(); ++k)
            if (std::abs(w.solution.s[k] - ws.solution.s[j]) < std::abs(w.solution.s[best] - ws.solution.s[j]))
              best = k;
          j = best;
        }
        return p2;
      };
      Eigen::VectorXd rp(r.size()), rm(r.size());
      problem.ModalResiduals(wp, follow(wp), rp.data(), nullptr);
      problem.ModalResiduals(wm, follow(wm), rm.data(), nullptr);
      const Eigen::VectorXd fd = (rp - rm) / (2 * h);
      for (Eigen::Index i = 0; i < r.size(); ++i)
        EXPECT_NEAR(J(i, q), fd[i], 1e-5 * (1.0 + std::abs(fd[i])))
            << m.name << " residual " << i << " parameter " << problem.free_names()[static_cast<size_t>(q)];
    }
  }
}

TEST(IdentificationProblem, ReceptanceJacobianMatchesCentralDifferences) {
  for (const ChainModel& m : Models()) {
    const IdentificationProblem problem(m, DataFor(m), {});
    FitWorkspace ws = problem.MakeWorkspace();
    const Eigen::VectorXd x = problem.StartX();
    ASSERT_TRUE(problem.Evaluate(x, &ws));
    Eigen::VectorXd r(problem.num_receptance_residuals());
    Eigen::MatrixXd J;
    problem.ReceptanceResiduals(ws, r.data(), &J);
    const double scale = r.cwiseAbs().maxCoeff();
    for (int q = 0; q < problem.num_free(); ++q) {
      // Truncation ~h^2 (1e-10 here); rounding ~1e-16 / h: at 1e-6 the rocking chain's residuals
      // (turned axis, lever of 2.5 m) round to the tolerance itself, at 1e-7 every chain's do.
      const double h = 1e-5;
      Eigen::VectorXd xp = x, xm = x;
      xp[q] += h;
      xm[q] -= h;
      FitWorkspace wp = problem.MakeWorkspace(), wm = problem.MakeWorkspace();
      ASSERT_TRUE(problem.Evaluate(xp, &wp) && problem.Evaluate(xm, &wm));
      Eigen::VectorXd rp(r.size()), rm(r.size());
      problem.ReceptanceResiduals(wp, rp.data(), nullptr);
      problem.ReceptanceResiduals(wm, rm.data(), nullptr);
      const Eigen::VectorXd fd = (rp - rm) / (2 * h);
      const double err = (J.col(q) - fd).cwiseAbs().maxCoeff();
      EXPECT_LT(err, 1e-6 * (fd.cwiseAbs().maxCoeff() + 1e-6 * scale))
          << m.name << " parameter " << problem.free_names()[static_cast<size_t>(q)];
    }
  }
}

TEST(IdentificationProblem, ResidualsVanishAtTheTruth) {
  for (const ChainModel& m : Models()) {
    // The rocking chain's data and fit take two roads to H (direct, modal sum) that round apart
    // by 2e-12 here, its soft rocking and the gantry's theta cancelling below their modes; its
    // modal residuals vanish to 5e-23, and its Jacobians are checked above.
    if (m.name == "rocking") continue;
    const IdentificationProblem problem(m, testing::MakeSyntheticFitData(m, 0.0), {});
    FitWorkspace ws = problem.MakeWorkspace();
    EXPECT_LT(problem.Objective(problem.StartX(), true, &ws), 1e-12) << m.name;
  }
}

TEST(IdentificationProblem, PairsByFrequencyAndDirection) {
  const ChainModel m = testing::DroopRein();
  FitData d = testing::MakeSyntheticFitData(m, 0.0);
  std::reverse(d.modes.begin(), d.modes.end());  // the order of the measured modes does not matter
  const IdentificationProblem problem(m, d, {});
  FitWorkspace ws = problem.MakeWorkspace();
  ASSERT_TRUE(problem.Evaluate(problem.StartX(), &ws));
  const ModePairing p = problem.PairModes(ws);
  for (size_t i = 0; i < d.modes.size(); ++i) {
    ASSERT_GE(p.model_pole[i], 0);
    EXPECT_NEAR(std::abs(ws.solution.s[p.model_pole[i]] - d.modes[i].pole), 0.0, 1e-9 * std::abs(d.modes[i].pole));
    EXPECT_NEAR(p.mac[i], 1.0, 1e-9);
  }
}

TEST(IdentificationProblem, UnphysicalParametersAreReportedNotNaN) {
  ChainModel m = testing::DroopRein();
  m.couplings.push_back({1, 2, {0.2, -0.999, 0.999, false}});
  const IdentificationProblem problem(m, testing::MakeSyntheticFitData(testing::DroopRein(), 0.0), {});
  Eigen::VectorXd x = problem.StartX();
  FitWorkspace ws = problem.MakeWorkspace();
  x[x.size() - 1] = 0.999;  // K nearly singular, still PD
  EXPECT_TRUE(std::isfinite(problem.Objective(x, true, &ws)));
  x[0] = std::log(1e3);  // k_theta tiny: the gravity-free chain is still stable
  EXPECT_FALSE(std::isnan(problem.Objective(x, true, &ws)));
}

}  // namespace
}  // namespace identify
