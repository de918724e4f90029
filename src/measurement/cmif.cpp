#include "identify/measurement/cmif.hpp"

#include <Eigen/SVD>
#include <algorithm>

namespace identify {
namespace {

// Topographic prominence of the local maximum at k: value / the higher of the lowest values
// between k and the nearest higher point on each side (the curve's end if there is none).
double Prominence(const Eigen::VectorXd& y, int k) {
  const int n = static_cast<int>(y.size());
  double left = y[k], right = y[k];
  bool left_higher = false, right_higher = false;
  for (int i = k - 1; i >= 0; --i) {
    if (y[i] > y[k]) {
      left_higher = true;
      break;
    }
    left = std::min(left, y[i]);
  }
  for (int i = k + 1; i < n; ++i) {
    if (y[i] > y[k]) {
      right_higher = true;
      break;
    }
    right = std::min(right, y[i]);
  }
  // A side without a higher point still bounds the peak by its lowest value.
  (void)left_higher;
  (void)right_higher;
  const double valley = std::max(left, right);
  return valley > 0.0 ? y[k] / valley : 0.0;
}

}  // namespace

Cmif ComputeCmif(const FrfMatrix& H, double min_prominence) {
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
      const double p = Prominence(y, k);
      if (p >= min_prominence) cmif.peaks.push_back({H.freq_hz[k], y[k], curve, p});
    }
  }
  std::sort(cmif.peaks.begin(), cmif.peaks.end(), [](const CmifPeak& a, const CmifPeak& b) { return a.f_hz < b.f_hz; });
  return cmif;
}

}  // namespace identify
