#include "identify/simulate/state_space.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <numbers>

#include "identify/modal/receptance.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"
#include "reference/single_dof_time_response.hpp"
#include "support/synthetic_chain.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

using testing::DroopRein;

Eigen::VectorXcd Lines() {
  const Eigen::VectorXd w = AngularFrequencies(Eigen::VectorXd::LinSpaced(800, 0.625, 500.0));
  return (cd(0, 1) * w.cast<cd>()).eval();
}

// Largest over lines of |H1 - H2| / |H2| (Frobenius over the 3 x 3 at each line).
double MaxRelativeLineError(const Eigen::ArrayXXcd& H1, const Eigen::ArrayXXcd& H2) {
  double e = 0;
  for (Eigen::Index l = 0; l < H1.rows(); ++l)
    e = std::max(e, (H1.row(l) - H2.row(l)).matrix().norm() / H2.row(l).matrix().norm());
  return e;
}

Eigen::ArrayXXcd Rows(const std::vector<Eigen::MatrixXcd>& T, int first_row) {
  Eigen::ArrayXXcd H(static_cast<Eigen::Index>(T.size()), 9);
  for (size_t l = 0; l < T.size(); ++l)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) H(static_cast<Eigen::Index>(l), 3 * a + b) = T[l](first_row + a, b);
  return H;
}

TEST(StateSpace, DroopReinReproducesReceptanceVelocityAndAcceleration) {
  const ChainModel model = DroopRein();
  const Mbk mbk = testing::StartMbk(model);
  const StateSpaceModel ss = RealiseStateSpace(model, mbk);
  ASSERT_TRUE(ss.exact());
  EXPECT_EQ(ss.num_states(), 10);
  const Eigen::VectorXcd s = Lines();
  const auto T = StateSpaceTransfer(ss, s);
  const ReceptanceMatrix Hd = DirectTransfer(mbk, s);
  const ModalSolution sol = ComputePoles(mbk);
  ASSERT_TRUE(sol.ok());
  ReceptanceMatrix Hm;
  ModalTransfer(sol, s, &Hm);
  // Both routes of the tool; an LU solve of a 10 x 10 system loses ~ cond digits, 1e-9 is the
  // required agreement.
  EXPECT_LT(MaxRelativeLineError(Rows(T, kDisplacementRow), Hd), 1e-9);
  EXPECT_LT(MaxRelativeLineError(Rows(T, kDisplacementRow), Hm), 1e-9);
  Eigen::ArrayXXcd Hv = Hd, Ha = Hd;
  for (Eigen::Index l = 0; l < s.size(); ++l) Hv.row(l) *= s[l], Ha.row(l) *= s[l] * s[l];
  EXPECT_LT(MaxRelativeLineError(Rows(T, kVelocityRow), Hv), 1e-9);
  EXPECT_LT(MaxRelativeLineError(Rows(T, kAccelerationRow), Ha), 1e-9);
}

TEST(StateSpace, SerialChainWithTranslationsCouplingsAndGravity) {
  ChainModel model = testing::MakeSerialChain(8);
  model.gravity.include_stiffness = true;
  StiffnessCoupling c;
  c.dof_i = 1, c.dof_j = 2, c.coefficient = {0.3, 0.3, 0.3, true};
  model.couplings.push_back(c);
  const Mbk mbk = testing::StartMbk(model);
  ASSERT_EQ(CheckMbk(model, mbk), "");
  const StateSpaceModel ss = RealiseStateSpace(model, mbk);
  const Eigen::VectorXcd s = Lines();
  EXPECT_LT(MaxRelativeLineError(Rows(StateSpaceTransfer(ss, s), kDisplacementRow), DirectTransfer(mbk, s)), 1e-9);
}

TEST(StateSpace, SingleDofHasTheTextbookMatrices) {
  const reference::SingleDofTimeResponse osc{{2.0, 4.0, 800.0}};  // m, b, k
  const StateSpaceModel ss = RealiseStateSpace(osc.AsChainModel());
  ASSERT_EQ(ss.num_states(), 2);
  EXPECT_DOUBLE_EQ(ss.A(0, 1), 1.0);
  EXPECT_DOUBLE_EQ(ss.A(1, 0), -400.0);
  EXPECT_DOUBLE_EQ(ss.A(1, 1), -2.0);
  EXPECT_DOUBLE_EQ(ss.B(1, 0), 0.5);
  EXPECT_DOUBLE_EQ(ss.D(kAccelerationRow, 0), 0.5);
  EXPECT_EQ(ss.state_names[0], "X_x");
  EXPECT_EQ(ss.output_names[kAccelerationRow + 2], "a_z");
}

TEST(MaxwellLadder, LossFactorFlatAndStorageExactAtReference) {
  for (double eta : {0.01, 0.15, 0.5}) {
    const MaxwellLadder L = FitMaxwellLadder(6.6e8, eta, 99.6, HysteresisOptions{});
    EXPECT_LT(L.max_relative_error, 0.01) << "eta " << eta;
    EXPECT_LT(L.max_loss_factor_error, 0.01) << "eta " << eta;
    EXPECT_NEAR(L.Stiffness(cd(0, 2 * std::numbers::pi * 99.6)).real(), 6.6e8, 1e-9 * 6.6e8);
    EXPECT_GE(L.k_static, 0.0);
    for (double k : L.k) EXPECT_GT(k, 0.0);  // passive: every element dissipates
    // Independent check on a grid the fit did not use (7 per decade, offset).
    for (double f = 1.13; f < 2000; f *= 1.389) {
      const cd kr = L.Stiffness(cd(0, 2 * std::numbers::pi * f));
      EXPECT_NEAR(kr.imag() / kr.real(), eta, 0.01 * eta) << "f " << f;
    }
  }
}

ChainModel HystereticDroopRein(double eta) {
  ChainModel model = DroopRein();
  CompliantDof& gamma = model.dofs[4];
  gamma.damping_model = DampingModel::kHysteretic;
  gamma.loss_factor = {eta, eta, eta, true};
  gamma.damping = {0.0, 0.0, 0.0, true};
  return model;
}

TEST(MaxwellLadder, RealisationIsExactForTheLadderAndNearTheHystereticModel) {
  const ChainModel model = HystereticDroopRein(0.15);
  const Mbk mbk = testing::StartMbk(model);
  ASSERT_TRUE(mbk.hysteretic);
  HysteresisOptions options;
  const StateSpaceModel ss = RealiseStateSpace(model, mbk, options);
  ASSERT_EQ(ss.ladders.size(), 1u);
  const MaxwellLadder& L = ss.ladders[0];
  EXPECT_EQ(L.dof, 4);
  // The automatic reference is the natural frequency of one of the frequency-domain model's modes.
  const ModalSolution sol = ComputePoles(mbk);
  double nearest = 1e9;
  for (int j : sol.modes) nearest = std::min(nearest, std::abs(NaturalFrequencyHz(sol.s[j]) - L.reference_hz));
  EXPECT_LT(nearest, 1e-9 * L.reference_hz);
  EXPECT_EQ(ss.num_states(), 10 + static_cast<int>(L.k.size()));
  const Eigen::VectorXcd s = Lines();
  // 1. The state space is the ladder exactly.
  const Eigen::ArrayXXcd Hl = LadderReceptance(mbk, ss, s);
  EXPECT_LT(MaxRelativeLineError(Rows(StateSpaceTransfer(ss, s), kDisplacementRow), Hl), 1e-9);
  // 2. The ladder is the constant-Q joint k(1 + i eta)(w/w_ref)^gamma within its stated error:
  //    the receptance with that stiffness, by a direct solve, agrees to a few times the stiffness
  //    error (amplified near resonance by ~1/(2 zeta)).
  ReceptanceMatrix Hq(s.size(), 9);
  for (Eigen::Index l = 0; l < s.size(); ++l) {
    Eigen::MatrixXcd Z = s[l] * s[l] * mbk.M.cast<cd>() + s[l] * mbk.B.cast<cd>() + mbk.K.cast<cd>();
    Z(4, 4) += ConstantQStiffness(L.stiffness, L.loss_factor, L.reference_hz, s[l].imag()) - L.stiffness;
    const Eigen::Matrix3cd H = mbk.G.cast<cd>() * Z.partialPivLu().solve(mbk.G.transpose().cast<cd>());
    for (int i = 0; i < 9; ++i) Hq(l, i) = H(i / 3, i % 3);
  }
  EXPECT_LT(MaxRelativeLineError(Hl, Hq), 20 * L.max_relative_error);
  // 3. And the frequency-domain model k(1 + i eta) near the reference frequency (where the two
  //    joint stiffnesses agree), within the storage drift (2 eta/pi) |ln(f/f_ref)| elsewhere.
  const ReceptanceMatrix Hh = DirectTransfer(mbk, s);
  for (Eigen::Index l = 0; l < s.size(); ++l) {
    const double f = s[l].imag() / (2 * std::numbers::pi);
    if (f < 10) continue;
    const double drift = std::abs(std::pow(f / L.reference_hz, 2 / std::numbers::pi * std::atan(0.15)) - 1);
    const double err = (Hl.row(l) - Hh.row(l)).matrix().norm() / Hh.row(l).matrix().norm();
    EXPECT_LT(err, 10 * (drift + L.max_relative_error)) << "f " << f;
  }
}

TEST(HysteresisOptions, ValidateNamesFieldAndRule) {
  HysteresisOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.band_hi_hz = 0.5;
  EXPECT_EQ(o.Validate(), "hysteresis band_hi_hz = 0.5 violates band_hi_hz > band_lo_hz = 1");
}

}  // namespace
}  // namespace identify
