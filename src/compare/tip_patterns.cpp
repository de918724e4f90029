#include "identify/compare/tip_patterns.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include "identify/common/dense_decompositions.hpp"

#include "identify/compare/data_splits.hpp"
#include "identify/model/kinematics.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

constexpr double kRankTolerance = 1e-9;  // relative to the largest singular value of G

}  // namespace

std::vector<MeasuredTipPattern> MeasuredTipPatterns(const FitData& data) {
  // Excitation directions present, and the responses measured for every one of them.
  const std::vector<int> excitations = ExcitationDirections(data);
  auto channel_of = [&](int a, int b) {
    for (int c = 0; c < data.num_channels(); ++c)
      if (data.channels[static_cast<size_t>(c)].response == a && data.channels[static_cast<size_t>(c)].excitation == b)
        return c;
    return -1;
  };
  std::vector<int> responses;
  for (int a = 0; a < 3; ++a) {
    bool complete = !excitations.empty();
    for (int b : excitations) complete = complete && channel_of(a, b) >= 0;
    if (complete) responses.push_back(a);
  }

  std::vector<MeasuredTipPattern> out;
  for (size_t i = 0; i < data.modes.size(); ++i) {
    const MeasuredMode& m = data.modes[i];
    MeasuredTipPattern p;
    p.mode = static_cast<int>(i);
    p.f_hz = m.f_hz;
    p.zeta = m.zeta;
    p.responses = responses;
    p.excitations = static_cast<int>(excitations.size());
    const int rows = static_cast<int>(responses.size()), cols = p.excitations;
    if (rows > 0 && cols > 0 && m.residues.size() == data.num_channels()) {
      Eigen::MatrixXcd block(rows, cols);
      for (int r = 0; r < rows; ++r)
        for (int e = 0; e < cols; ++e)
          block(r, e) = m.residues[channel_of(responses[static_cast<size_t>(r)], excitations[static_cast<size_t>(e)])];
      Eigen::JacobiSVD<Eigen::MatrixXcd> svd(block, Eigen::ComputeThinU);
      const Eigen::VectorXd& sv = svd.singularValues();
      if (sv.size() > 0 && sv[0] > 0 && std::isfinite(sv[0])) {
        Eigen::VectorXcd psi = svd.matrixU().col(0);
        Eigen::Index big = 0;
        psi.cwiseAbs().maxCoeff(&big);
        psi *= std::polar(1.0, -std::arg(psi[big]));
        p.psi = psi / psi.norm();
        p.rank_one_ratio = sv.size() > 1 ? sv[1] / sv[0] : 0.0;
      }
    }
    out.push_back(p);
  }
  return out;
}

TipReproduction ReproduceTipPatterns(const Eigen::MatrixXd& G, const std::vector<MeasuredTipPattern>& patterns) {
  assert(G.rows() == 3);
  TipReproduction t;
  t.G = G;
  // The rows of the measured responses (the same for every pattern of one data set; taken from
  // the first pattern that has them).
  std::vector<int> responses = {0, 1, 2};
  for (const auto& p : patterns)
    if (p.psi.size() > 0) {
      responses = p.responses;
      break;
    }
  t.num_responses = static_cast<int>(responses.size());
  Eigen::MatrixXd Gr(t.num_responses, G.cols());
  for (int r = 0; r < t.num_responses; ++r) Gr.row(r) = G.row(responses[static_cast<size_t>(r)]);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Gr, Eigen::ComputeThinU | Eigen::ComputeThinV);
  t.singular_values = svd.singularValues();
  const double smax = t.singular_values.size() ? t.singular_values[0] : 0.0;
  for (Eigen::Index k = 0; k < t.singular_values.size(); ++k) t.rank += t.singular_values[k] > kRankTolerance * smax;
  t.spans_all = smax > 0 && t.rank == t.num_responses;
  // G^+ = V S^+ U^T on the numerical rank (the minimum-norm solution when n > rank, eq. 3).
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(t.singular_values.size());
  for (int k = 0; k < t.rank; ++k) inv[k] = 1.0 / t.singular_values[k];
  const Eigen::MatrixXcd pinv = (svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose()).cast<cd>();
  const Eigen::MatrixXcd Gc = Gr.cast<cd>();
  for (const auto& p : patterns) {
    if (p.psi.size() != t.num_responses) {
      t.residual.push_back(std::numeric_limits<double>::quiet_NaN());
      t.X.emplace_back();
      continue;
    }
    const Eigen::VectorXcd X = pinv * p.psi;
    const double res = (p.psi - Gc * X).norm() / p.psi.norm();
    t.residual.push_back(res);
    t.X.push_back(X);
    t.worst_residual = std::max(t.worst_residual, res);
  }
  return t;
}

TipReproduction ReproduceTipPatterns(const ChainModel& model, const std::vector<MeasuredTipPattern>& patterns) {
  assert(model.measurement_point >= 0);
  return ReproduceTipPatterns(TipMap(model, model.measurement_point), patterns);
}

}  // namespace identify
