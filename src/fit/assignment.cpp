#include "fit/assignment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace identify::internal {

std::vector<int> MinimumCostAssignment(const Eigen::MatrixXd& cost_in) {
  const int rows = static_cast<int>(cost_in.rows()), cols = static_cast<int>(cost_in.cols());
  if (rows == 0 || cols == 0) return std::vector<int>(static_cast<size_t>(rows), -1);
  // Square it up with zero-cost dummy rows or columns.
  const int n = std::max(rows, cols);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  a.topLeftCorner(rows, cols) = cost_in;
  // A pair whose cost is not finite (an overflowed residue, NaN) is never made: it costs more than
  // any assignment of finite pairs can (2 S + 1, S the sum of their magnitudes), and a row left
  // with one gets -1. (Left as inf or NaN, the potentials never settle and the loop never ends.)
  double finite_sum = 0;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      if (std::isfinite(cost_in(i, j))) finite_sum += std::abs(cost_in(i, j));
  const double forbidden = std::min(2 * finite_sum + 1, std::numeric_limits<double>::max() / (4.0 * (n + 1)));
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      if (!std::isfinite(a(i, j))) a(i, j) = forbidden;
  const double inf = std::numeric_limits<double>::infinity();
  // 1-based arrays of the classical e-maxx formulation.
  std::vector<double> u(static_cast<size_t>(n + 1)), v(static_cast<size_t>(n + 1));
  std::vector<int> p(static_cast<size_t>(n + 1)), way(static_cast<size_t>(n + 1));
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(static_cast<size_t>(n + 1), inf);
    std::vector<bool> used(static_cast<size_t>(n + 1), false);
    do {
      used[static_cast<size_t>(j0)] = true;
      const int i0 = p[static_cast<size_t>(j0)];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[static_cast<size_t>(j)]) continue;
        const double cur = a(i0 - 1, j - 1) - u[static_cast<size_t>(i0)] - v[static_cast<size_t>(j)];
        if (cur < minv[static_cast<size_t>(j)]) minv[static_cast<size_t>(j)] = cur, way[static_cast<size_t>(j)] = j0;
        if (minv[static_cast<size_t>(j)] < delta) delta = minv[static_cast<size_t>(j)], j1 = j;
      }
      for (int j = 0; j <= n; ++j) {
        if (used[static_cast<size_t>(j)]) {
          u[static_cast<size_t>(p[static_cast<size_t>(j)])] += delta;
          v[static_cast<size_t>(j)] -= delta;
        } else {
          minv[static_cast<size_t>(j)] -= delta;
        }
      }
      j0 = j1;
    } while (p[static_cast<size_t>(j0)] != 0);
    do {
      const int j1 = way[static_cast<size_t>(j0)];
      p[static_cast<size_t>(j0)] = p[static_cast<size_t>(j1)];
      j0 = j1;
    } while (j0);
  }
  std::vector<int> out(static_cast<size_t>(rows), -1);
  for (int j = 1; j <= n; ++j) {
    const int i = p[static_cast<size_t>(j)];
    if (i >= 1 && i <= rows && j <= cols && std::isfinite(cost_in(i - 1, j - 1)))
      out[static_cast<size_t>(i - 1)] = j - 1;
  }
  return out;
}

}  // namespace identify::internal
