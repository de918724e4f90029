#include "identify/estimation/plscf.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include "identify/common/dense_decompositions.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

// The Toeplitz sums of one matrix element (o, j) for lags d = -N..N:
//   r(d)        = sum_k w^2 x^d,                     R(r, s)       = Re r(s - r)
//   g_i(d)      = sum_k w^2 H_oi x^d,                S(r, s m + i) = -Re g_i(s - r)
//   t_ii'(d)    = sum_k w^2 conj(H_oi) H_oi' x^d,    T(r m + i, s m + i') = Re t_ii'(s - r)
// with x = exp(i w dt) and w the weight of element (o, j).
struct ElementSums {
  int N = 0, m = 0;
  std::vector<cd> r;  // 2N+1, index d + N
  std::vector<cd> g;  // m x (2N+1)
  std::vector<cd> t;  // m x m x (2N+1)
  cd R(int d) const { return r[static_cast<size_t>(d + N)]; }
  cd G(int i, int d) const { return g[static_cast<size_t>(i * (2 * N + 1) + d + N)]; }
  cd T(int i, int ip, int d) const { return t[static_cast<size_t>((i * m + ip) * (2 * N + 1) + d + N)]; }
};

// All elements' sums in one pass over the lines (x^d computed once per line).
std::vector<ElementSums> ComputeSums(const FrfMatrix& H, int N) {
  const int m = H.num_references();
  const int l = H.num_outputs();
  const int L = H.num_lines();
  const double dt = PlscfSamplingTime(H);
  const size_t width = static_cast<size_t>(2 * N + 1);
  std::vector<ElementSums> sums(static_cast<size_t>(l * m));
  for (auto& e : sums) {
    e.N = N;
    e.m = m;
    e.r.assign(width, 0.0);
    e.g.assign(static_cast<size_t>(m) * width, 0.0);
    e.t.assign(static_cast<size_t>(m * m) * width, 0.0);
  }
  std::vector<cd> x(width), h(static_cast<size_t>(m)), hw(static_cast<size_t>(m)), hh(static_cast<size_t>(m * m));
  for (int k = 0; k < L; ++k) {
    const cd step = std::polar(1.0, H.omega[k] * dt);
    x[static_cast<size_t>(N)] = 1.0;
    for (int d = 1; d <= N; ++d) {
      // Direct polar form every 8 steps keeps the recursion's rounding from growing.
      x[static_cast<size_t>(N + d)] =
          d % 8 == 0 ? std::polar(1.0, H.omega[k] * dt * d) : x[static_cast<size_t>(N + d - 1)] * step;
      x[static_cast<size_t>(N - d)] = std::conj(x[static_cast<size_t>(N + d)]);
    }
    for (int o = 0; o < l; ++o) {
      for (int i = 0; i < m; ++i) h[static_cast<size_t>(i)] = H.H[static_cast<size_t>(H.channel(o, i))][k];
      for (int j = 0; j < m; ++j) {
        ElementSums& e = sums[static_cast<size_t>(o * m + j)];
        const double w = H.weight[static_cast<size_t>(H.channel(o, j))][k];
        const double w2 = w * w;
        for (int i = 0; i < m; ++i) hw[static_cast<size_t>(i)] = w2 * h[static_cast<size_t>(i)];
        for (int i = 0; i < m; ++i)
          for (int ip = 0; ip < m; ++ip)
            hh[static_cast<size_t>(i * m + ip)] = std::conj(h[static_cast<size_t>(i)]) * hw[static_cast<size_t>(ip)];
        for (size_t d = 0; d < width; ++d) {
          const cd xd = x[d];
          e.r[d] += w2 * xd;
          for (int i = 0; i < m; ++i) e.g[static_cast<size_t>(i) * width + d] += hw[static_cast<size_t>(i)] * xd;
          for (int q = 0; q < m * m; ++q) e.t[static_cast<size_t>(q) * width + d] += hh[static_cast<size_t>(q)] * xd;
        }
      }
    }
  }
  return sums;
}

// Adds T - S^T R^-1 S of element `e` at order n to M ((n+1)m square).
void AddReduced(const ElementSums& e, int n, Eigen::MatrixXd* M) {
  const int m = e.m;
  const int p = n + 1;
  Eigen::MatrixXd R(p, p), S(p, p * m), T(p * m, p * m);
  for (int r = 0; r < p; ++r)
    for (int s = 0; s < p; ++s) R(r, s) = e.R(s - r).real();
  for (int r = 0; r < p; ++r)
    for (int s = 0; s < p; ++s)
      for (int i = 0; i < m; ++i) S(r, s * m + i) = -e.G(i, s - r).real();
  for (int r = 0; r < p; ++r)
    for (int s = 0; s < p; ++s)
      for (int i = 0; i < m; ++i)
        for (int ip = 0; ip < m; ++ip) T(r * m + i, s * m + ip) = e.T(i, ip, s - r).real();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(R);
  *M += T - S.transpose() * ldlt.solve(S);
}

}  // namespace

double PlscfSamplingTime(const FrfMatrix& H) { return std::numbers::pi / H.omega.maxCoeff(); }

// NOLINTNEXTLINE(readability-function-size): over the 80 lines of the house rule; to be split along its steps
std::vector<PlscfOrder> EstimatePolesPlscf(const FrfMatrix& H, int max_order,
                                           const std::function<void()>& after_order) {
  const int m = H.num_references();
  const int l = H.num_outputs();
  const int N = max_order;
  const double dt = PlscfSamplingTime(H);
  const std::vector<ElementSums> sums = ComputeSums(H, N);  // (o, j) -> index o * m + j

  std::vector<PlscfOrder> orders;
  for (int n = 1; n <= N; ++n) {
    if (n > 1 && after_order) after_order();
    PlscfOrder result;
    result.order = n;
    const int size = (n + 1) * m;
    const int free = n * m;
    // alpha: free coefficients of each column j; alpha_n = I.
    Eigen::MatrixXd alpha(size, m);
    bool ok = true;
    for (int j = 0; j < m && ok; ++j) {
      Eigen::MatrixXd M = Eigen::MatrixXd::Zero(size, size);
      for (int o = 0; o < l; ++o) AddReduced(sums[static_cast<size_t>(o * m + j)], n, &M);
      // Jacobi scaling keeps the solve well conditioned whatever the units of H.
      Eigen::VectorXd d = M.diagonal().cwiseAbs().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
      const Eigen::MatrixXd Ms = d.asDiagonal() * M * d.asDiagonal();
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(Ms.topLeftCorner(free, free));
      if (ldlt.info() != Eigen::Success) {
        ok = false;
        break;
      }
      Eigen::VectorXd a = Eigen::VectorXd::Zero(size);
      a[free + j] = 1.0;
      // Constraint a_fixed = e_j / d (unscaled alpha_n = I); the free part minimises a^T M a.
      const Eigen::VectorXd fixed_scaled = a.tail(m).cwiseQuotient(d.tail(m));
      const Eigen::VectorXd rhs = -Ms.topRightCorner(free, m) * fixed_scaled;
      const Eigen::VectorXd af = ldlt.solve(rhs);
      if (!af.allFinite()) {
        ok = false;
        break;
      }
      alpha.col(j).head(free) = d.head(free).cwiseProduct(af);
      alpha.col(j).tail(m) = a.tail(m);
    }
    if (!ok) {
      orders.push_back(result);
      continue;
    }
    // Companion matrix of D(z)^T = sum_r alpha_r^T z^r (alpha_r = rows r m .. r m + m - 1).
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(free, free);
    for (int r = 0; r + 1 < n; ++r) C.block(r * m, (r + 1) * m, m, m).setIdentity();
    for (int r = 0; r < n; ++r) C.block((n - 1) * m, r * m, m, m) = -alpha.block(r * m, 0, m, m).transpose();
    const Eigen::EigenSolver<Eigen::MatrixXd> es(C, false);
    if (es.info() != Eigen::Success) {
      orders.push_back(result);
      continue;
    }
    std::vector<std::pair<cd, Eigen::VectorXcd>> poles;
    for (int p = 0; p < free; ++p) {
      const cd z = es.eigenvalues()[p];
      if (!(z.imag() > 0.0) || std::abs(z) == 0.0) continue;
      const cd s = std::log(z) / dt;
      // Participation: the null vector of D(z)^T = sum_r alpha_r^T z^r (m x m).
      Eigen::VectorXcd u = Eigen::VectorXcd::Ones(m);
      if (m > 1) {
        Eigen::MatrixXcd Dt = Eigen::MatrixXcd::Identity(m, m);  // alpha_n = I
        for (int r = n - 1; r >= 0; --r) Dt = (Dt * z).eval() + alpha.block(r * m, 0, m, m).transpose().cast<cd>();
        const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(Dt, Eigen::ComputeFullV);
        u = svd.matrixV().col(m - 1).conjugate();
      }
      u /= u.norm();
      poles.emplace_back(s, u);
    }
    std::sort(poles.begin(), poles.end(), [](const auto& a, const auto& b) { return a.first.imag() < b.first.imag(); });
    result.s.resize(static_cast<Eigen::Index>(poles.size()));
    result.participation.resize(m, static_cast<Eigen::Index>(poles.size()));
    for (size_t p = 0; p < poles.size(); ++p) {
      result.s[static_cast<Eigen::Index>(p)] = poles[p].first;
      result.participation.col(static_cast<Eigen::Index>(p)) = poles[p].second;
    }
    orders.push_back(std::move(result));
  }
  if (after_order) after_order();
  return orders;
}

}  // namespace identify
