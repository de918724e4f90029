#include "identify/estimation/plscf.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include "identify/common/dense_decompositions.hpp"
#include "identify/common/parallel.hpp"

#include "estimation/real_eigenvalues.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

// x^d is formed in polar form directly every this many powers, which keeps the recursion's
// rounding from growing.
constexpr int kPolarEvery = 8;
// Keeps the Jacobi scaling finite for a zero diagonal entry.
constexpr double kDiagonalFloor = 1e-300;

// The Toeplitz sums of one matrix element (o, j) for lags d = -N..N:
//   r(d)        = sum_k w^2 x^d,                     R(r, s)       = Re r(s - r)
//   g_i(d)      = sum_k w^2 H_oi x^d,                S(r, s m + i) = -Re g_i(s - r)
//   t_ii'(d)    = sum_k w^2 conj(H_oi) H_oi' x^d,    T(r m + i, s m + i') = Re t_ii'(s - r)
// with x = exp(i w dt) and w the weight of element (o, j). Only their real parts enter the normal
// equations, and only those are kept.
struct ElementSums {
  int N = 0, m = 0;
  // Series 0 is r, 1 + i is g_i, 1 + m + i m + i' is t_ii'; each holds Re at the lags 0..N, then at
  // -0..-N (x^-d = conj(x^d), and Re r(-d) = Re r(d)).
  std::vector<double> re;
  size_t Width() const { return static_cast<size_t>(N + 1); }
  double At(int series, int d) const {
    const size_t base = static_cast<size_t>(series) * 2 * Width();
    return d >= 0 ? re[base + static_cast<size_t>(d)] : re[base + Width() + static_cast<size_t>(-d)];
  }
  double R(int d) const { return At(0, d < 0 ? -d : d); }
  double G(int i, int d) const { return At(1 + i, d); }
  double T(int i, int ip, int d) const { return At(1 + m + i * m + ip, d); }
};

// Adds Re(c x^d) = a xr - b xi and Re(c x^-d) = a xr + b xi for d = 0..count-1 to the two halves
// of a series, with c = a + i b and x^d = xr + i xi: the operations by which the complex product
// forms its real part (so the sums are those of complex accumulation, bit for bit), on real
// arrays, so that the loop vectorises.
inline void Accumulate(cd c, const double* xr, const double* xi, int count, double* positive, double* negative) {
  const double a = c.real(), b = c.imag();
  for (int d = 0; d < count; ++d) {
    const double p = a * xr[d], q = b * xi[d];
    positive[d] += p - q;
    negative[d] += p + q;
  }
}

// x^d = exp(i w dt d) for d = 0..N, as real and imaginary parts.
void Powers(double w_dt, int N, std::vector<double>* xr, std::vector<double>* xi) {
  const cd step = std::polar(1.0, w_dt);
  cd x = 1.0;
  (*xr)[0] = 1.0;
  (*xi)[0] = 0.0;
  for (int d = 1; d <= N; ++d) {
    x = d % kPolarEvery == 0 ? std::polar(1.0, w_dt * d) : x * step;
    (*xr)[static_cast<size_t>(d)] = x.real();
    (*xi)[static_cast<size_t>(d)] = x.imag();
  }
}

// All elements' sums in one pass over the lines (x^d computed once per line).
std::vector<ElementSums> ComputeSums(const FrfMatrix& H, int N) {
  const int m = H.num_references();
  const int l = H.num_outputs();
  const double dt = PlscfSamplingTime(H);
  const int width = N + 1;
  const int series = 1 + m + m * m;
  std::vector<ElementSums> sums(static_cast<size_t>(l * m));
  for (auto& e : sums) {
    e.N = N;
    e.m = m;
    e.re.assign(static_cast<size_t>(series * 2 * width), 0.0);
  }
  std::vector<double> xr(static_cast<size_t>(width)), xi(static_cast<size_t>(width));
  std::vector<cd> h(static_cast<size_t>(m)), hw(static_cast<size_t>(m));
  for (int k = 0; k < H.num_lines(); ++k) {
    Powers(H.omega[k] * dt, N, &xr, &xi);
    for (int o = 0; o < l; ++o) {
      for (int i = 0; i < m; ++i) h[static_cast<size_t>(i)] = H.H[static_cast<size_t>(H.channel(o, i))][k];
      for (int j = 0; j < m; ++j) {
        ElementSums& e = sums[static_cast<size_t>(o * m + j)];
        const double w = H.weight[static_cast<size_t>(H.channel(o, j))][k];
        const double w2 = w * w;
        double* r = e.re.data();
        for (int d = 0; d < width; ++d) r[d] += w2 * xr[static_cast<size_t>(d)];
        for (int i = 0; i < m; ++i) hw[static_cast<size_t>(i)] = w2 * h[static_cast<size_t>(i)];
        for (int i = 0; i < m; ++i) {
          double* g = e.re.data() + static_cast<size_t>((1 + i) * 2 * width);
          Accumulate(hw[static_cast<size_t>(i)], xr.data(), xi.data(), width, g, g + width);
        }
        for (int i = 0; i < m; ++i)
          for (int ip = 0; ip < m; ++ip) {
            double* t = e.re.data() + static_cast<size_t>((1 + m + i * m + ip) * 2 * width);
            const cd hh = std::conj(h[static_cast<size_t>(i)]) * hw[static_cast<size_t>(ip)];
            Accumulate(hh, xr.data(), xi.data(), width, t, t + width);
          }
      }
    }
  }
  return sums;
}

// R (p square), S (p x pm) and T (pm square) of one element at the highest order N, p = N + 1:
// those of order n are their leading blocks (n + 1 rows of R; they are Toeplitz in the order), so
// they are built once.
struct ElementBlocks {
  Eigen::MatrixXd R, S, T;
};

ElementBlocks BlocksOf(const ElementSums& e) {
  const int m = e.m;
  const int p = e.N + 1;
  ElementBlocks b{Eigen::MatrixXd(p, p), Eigen::MatrixXd(p, p * m), Eigen::MatrixXd(p * m, p * m)};
  for (int r = 0; r < p; ++r)
    for (int s = 0; s < p; ++s) b.R(r, s) = e.R(s - r);
  for (int r = 0; r < p; ++r)
    for (int s = 0; s < p; ++s)
      for (int i = 0; i < m; ++i) b.S(r, s * m + i) = -e.G(i, s - r);
  for (int r = 0; r < p; ++r)
    for (int s = 0; s < p; ++s)
      for (int i = 0; i < m; ++i)
        for (int ip = 0; ip < m; ++ip) b.T(r * m + i, s * m + ip) = e.T(i, ip, s - r);
  return b;
}

// Adds T - S^T R^-1 S of one element at order n to M ((n+1)m square). R and S are copied out of
// the highest order's blocks, so that the factorisation and the products see matrices of their
// own (their operations, and so their rounding, do not depend on where the blocks lie).
void AddReduced(const ElementBlocks& b, int n, int m, Eigen::MatrixXd* M) {
  const int p = n + 1;
  const Eigen::MatrixXd R = b.R.topLeftCorner(p, p);
  const Eigen::MatrixXd S = b.S.topLeftCorner(p, p * m);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(R);
  *M += b.T.topLeftCorner(p * m, p * m) - S.transpose() * ldlt.solve(S);
}

// The reduced normal equations M_j = sum_o T_oj - S_oj^T R_oj^-1 S_oj of reference column j at
// order n ((n+1)m square).
Eigen::MatrixXd ReducedNormalEquations(const std::vector<ElementBlocks>& blocks, int outputs, int m, int j, int n) {
  const int size = (n + 1) * m;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(size, size);
  for (int o = 0; o < outputs; ++o) AddReduced(blocks[static_cast<size_t>(o * m + j)], n, m, &M);
  return M;
}

// The denominator coefficients alpha ((n+1)m x m; alpha_n = I) of order n, column by column;
// false if some column's normal equations are singular.
bool SolveDenominator(const std::vector<ElementBlocks>& blocks, int outputs, int m, int n, Eigen::MatrixXd* alpha) {
  const int size = (n + 1) * m;
  const int free = n * m;
  alpha->resize(size, m);
  for (int j = 0; j < m; ++j) {
    const Eigen::MatrixXd M = ReducedNormalEquations(blocks, outputs, m, j, n);
    // Jacobi scaling keeps the solve well conditioned whatever the units of H.
    Eigen::VectorXd d = M.diagonal().cwiseAbs().cwiseMax(kDiagonalFloor).cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd Ms = d.asDiagonal() * M * d.asDiagonal();
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(Ms.topLeftCorner(free, free));
    if (ldlt.info() != Eigen::Success) return false;
    Eigen::VectorXd a = Eigen::VectorXd::Zero(size);
    a[free + j] = 1.0;
    // Constraint a_fixed = e_j / d (unscaled alpha_n = I); the free part minimises a^T M a.
    const Eigen::VectorXd fixed_scaled = a.tail(m).cwiseQuotient(d.tail(m));
    const Eigen::VectorXd rhs = -Ms.topRightCorner(free, m) * fixed_scaled;
    const Eigen::VectorXd af = ldlt.solve(rhs);
    if (!af.allFinite()) return false;
    alpha->col(j).head(free) = d.head(free).cwiseProduct(af);
    alpha->col(j).tail(m) = a.tail(m);
  }
  return true;
}

// The block companion matrix of D(z)^T = sum_r alpha_r^T z^r (alpha_r = rows r m .. r m + m - 1),
// transposed and with row and column r m + i moved to i n + r: a similarity, so its eigenvalues,
// and upper Hessenberg but for the last column of each reference's chain of ones, so the
// eigensolver's Hessenberg reduction (which passes over the columns already reduced) works on the
// last (m - 1) n columns only.
Eigen::MatrixXd Companion(const Eigen::MatrixXd& alpha, int n, int m) {
  const int free = n * m;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(free, free);
  for (int i = 0; i < m; ++i)
    for (int r = 0; r + 1 < n; ++r) A(i * n + r + 1, i * n + r) = 1.0;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      for (int r = 0; r < n; ++r) A(b * n + r, a * n + n - 1) = -alpha(r * m + b, a);
  return A;
}

// The participation vector of the pole z: the null vector of D(z)^T = sum_r alpha_r^T z^r (m x m),
// of unit norm.
Eigen::VectorXcd Participation(const Eigen::MatrixXd& alpha, int n, int m, cd z) {
  Eigen::VectorXcd u = Eigen::VectorXcd::Ones(m);
  if (m > 1) {
    Eigen::MatrixXcd Dt = Eigen::MatrixXcd::Identity(m, m);  // alpha_n = I
    for (int r = n - 1; r >= 0; --r) Dt = (Dt * z).eval() + alpha.block(r * m, 0, m, m).transpose().cast<cd>();
    const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(Dt, Eigen::ComputeFullV);
    u = svd.matrixV().col(m - 1).conjugate();
  }
  return u / u.norm();
}

// The poles s = ln(z) / dt with Im s > 0 of the denominator of order n, by increasing Im s, with
// their participation vectors, into `result`; none if the eigensolver fails.
void PolesOf(const Eigen::MatrixXd& alpha, int n, int m, double dt, PlscfOrder* result) {
  Eigen::VectorXcd eigenvalues;
  if (!internal::RealEigenvalues(Companion(alpha, n, m), &eigenvalues)) return;
  std::vector<std::pair<cd, Eigen::VectorXcd>> poles;
  for (const cd z : eigenvalues) {
    if (!(z.imag() > 0.0) || std::abs(z) == 0.0) continue;
    poles.emplace_back(std::log(z) / dt, Participation(alpha, n, m, z));
  }
  std::sort(poles.begin(), poles.end(), [](const auto& a, const auto& b) { return a.first.imag() < b.first.imag(); });
  result->s.resize(static_cast<Eigen::Index>(poles.size()));
  result->participation.resize(m, static_cast<Eigen::Index>(poles.size()));
  for (size_t p = 0; p < poles.size(); ++p) {
    result->s[static_cast<Eigen::Index>(p)] = poles[p].first;
    result->participation.col(static_cast<Eigen::Index>(p)) = poles[p].second;
  }
}

}  // namespace

double PlscfSamplingTime(const FrfMatrix& H) { return std::numbers::pi / H.omega.maxCoeff(); }

std::vector<PlscfOrder> EstimatePolesPlscf(const FrfMatrix& H, int max_order, const std::function<void()>& after_order,
                                           int threads) {
  const int m = H.num_references();
  const double dt = PlscfSamplingTime(H);
  std::vector<ElementBlocks> blocks;  // (o, j) -> index o * m + j
  for (const ElementSums& e : ComputeSums(H, max_order)) blocks.push_back(BlocksOf(e));
  // Each order solves its own normal equations from the shared sums: independent pieces of work,
  // the highest (costliest) first, so that no core is left with a large one at the end.
  std::vector<PlscfOrder> orders(static_cast<size_t>(std::max(0, max_order)));
  ParallelFor(max_order, threads, [&](int i) {
    const int k = max_order - 1 - i;
    PlscfOrder& result = orders[static_cast<size_t>(k)];
    result.order = k + 1;
    Eigen::MatrixXd alpha;
    if (SolveDenominator(blocks, H.num_outputs(), m, k + 1, &alpha)) PolesOf(alpha, k + 1, m, dt, &result);
  });
  if (after_order)
    for (int n = 0; n < max_order; ++n) after_order();
  return orders;
}

}  // namespace identify
