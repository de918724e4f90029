#include "identify/estimation/cmif.hpp"

#include <algorithm>
#include <cmath>
#include <vector>
#include "identify/common/dense_decompositions.hpp"

namespace identify {
namespace {

// Topographic prominence of the local maximum at k: value / the higher of the lowest values
// between k and the nearest higher point on each side (the curve's end if there is none).
double Prominence(const Eigen::VectorXd& y, int k, double* valley) {
  const int n = static_cast<int>(y.size());
  double left = y[k], right = y[k];
  for (int i = k - 1; i >= 0 && y[i] <= y[k]; --i) left = std::min(left, y[i]);
  for (int i = k + 1; i < n && y[i] <= y[k]; ++i) right = std::min(right, y[i]);
  *valley = std::max(left, right);
  return *valley > 0.0 ? y[k] / *valley : 0.0;
}

// Line-to-line jitter of the curve around k: the median of |y_i - (y_i-1 + y_i+1) / 2| over
// kJitterLines lines on each side. The median ignores the few lines of a resonance.
double Jitter(const Eigen::VectorXd& y, int k) {
  constexpr int kJitterLines = 25;
  const int n = static_cast<int>(y.size());
  std::vector<double> d;
  for (int i = std::max(1, k - kJitterLines); i <= std::min(n - 2, k + kJitterLines); ++i)
    d.push_back(std::abs(y[i] - 0.5 * (y[i - 1] + y[i + 1])));
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

}  // namespace

Cmif ComputeCmif(const FrfMatrix& H, double min_prominence) {
  constexpr double kJitterFactor = 10.0;
  Cmif cmif;
  const int L = H.num_lines();
  const int l = H.num_outputs(), m = H.num_references();
  const int r = std::min(l, m) == 1 ? 1 : std::min(l, m);
  cmif.freq_hz = H.freq_hz;
  cmif.singular_values.resize(L, r);
  Eigen::MatrixXcd A(l, m);
  for (int k = 0; k < L; ++k) {
    for (int o = 0; o < l; ++o)
      for (int j = 0; j < m; ++j) {
        const int c = H.channel(o, j);
        A(o, j) = c >= 0 ? H.H[static_cast<size_t>(c)][k] : std::complex<double>(0.0);
      }
    if (r == 1) {
      cmif.singular_values(k, 0) = A.norm();
    } else {
      const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(A);
      cmif.singular_values.row(k) = svd.singularValues().head(r).transpose();
    }
  }
  for (int curve = 0; curve < r; ++curve) {
    const Eigen::VectorXd y = cmif.singular_values.col(curve);
    for (int k = 1; k + 1 < L; ++k) {
      if (!(y[k] > y[k - 1] && y[k] >= y[k + 1])) continue;
      double valley = 0.0;
      const double p = Prominence(y, k, &valley);
      // A resonance rises above its valleys by much more than the curve's jitter; a noise peak
      // does not.
      if (p >= min_prominence && y[k] - valley >= kJitterFactor * Jitter(y, k))
        cmif.peaks.push_back({H.freq_hz[k], y[k], curve, p});
    }
  }
  std::sort(cmif.peaks.begin(), cmif.peaks.end(), [](const CmifPeak& a, const CmifPeak& b) { return a.f_hz < b.f_hz; });
  return cmif;
}

}  // namespace identify
